#include "lcgi/scene/sceneloader.h"

#include <algorithm>
#include <filesystem>

#include "lcgi/scene/builtinscenes.h"
#include "lcgi/scene/scenefile.h"
#include "lcgi/util/error.h"

namespace lcgi {

namespace {
/// The order the built-ins are listed in; any other scenes/*.json follow alphabetically.
constexpr std::string_view kPreferredOrder[] = {"cornell",      "sphere",    "maze",
                                                "maze-rotated", "colourful", "buddha"};
}  // namespace

const BuiltinSceneText* FindBuiltinScene(std::string_view name) {
  for (const BuiltinSceneText& s : BuiltinSceneTexts())
    if (s.name == name && !name.empty()) return &s;
  return nullptr;
}

std::vector<std::string> BuiltinSceneNames() {
  std::vector<std::string> names;
  for (std::string_view n : kPreferredOrder)
    if (FindBuiltinScene(n)) names.emplace_back(n);
  for (const BuiltinSceneText& s : BuiltinSceneTexts())
    if (!s.name.empty() && std::find(names.begin(), names.end(), s.name) == names.end())
      names.emplace_back(s.name);
  return names;
}

Scene LoadScene(const std::string& nameOrPath, const SceneLoadOptions& options) {
  if (FindBuiltinScene(nameOrPath)) return LoadBuiltinScene(nameOrPath, options);
  std::error_code ec;
  if (std::filesystem::exists(nameOrPath, ec)) return LoadSceneFile(nameOrPath, options);
  std::string names;
  for (const std::string& n : BuiltinSceneNames()) names += (names.empty() ? "" : ", ") + n;
  if (nameOrPath.find('/') != std::string::npos || nameOrPath.find('.') != std::string::npos)
    throw Error(nameOrPath + ": scene file not found (built-in scenes: " + names + ")");
  std::string hint;
  for (const std::string& n : BuiltinSceneNames())
    if (EditDistance(nameOrPath, n) <= 2) hint = " (did you mean '" + n + "'?)";
  throw Error(nameOrPath + ": unknown scene" + hint + ": neither a built-in scene (" + names +
              ") nor a JSON scene file");
}

}  // namespace lcgi
