// The built-in scenes: the text of scenes/*.json, embedded into the library at build time by
// embedscenes.cmake (the JSON files are the one source; there is no second copy).
#pragma once

#include <span>
#include <string_view>

namespace lcgi {

/// One embedded scene file.
struct BuiltinSceneText {
  std::string_view name;  ///< file name without .json, e.g. "cornell"
  std::string_view json;  ///< the file's text
};

/// Every scenes/*.json, sorted by name (defined in the generated builtinscenes_data.cpp).
[[nodiscard]] std::span<const BuiltinSceneText> BuiltinSceneTexts();

/// The embedded scene called `name`, or nullptr.
[[nodiscard]] const BuiltinSceneText* FindBuiltinScene(std::string_view name);

}  // namespace lcgi
