// Helpers of the scene tests: a fresh temporary folder and file writing.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "lcgi/scene/scenefile.h"
#include "scratch.h"

namespace lcgi::test {

/// Writes `text` to `path` (binary, as is) and returns the path as a string.
inline std::string WriteFile(const std::filesystem::path& path, const std::string& text) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  out << text;
  return path.string();
}

/// The folder holding the Stanford meshes where scenes look for them (MeshFolder: $LCGI_MESH_DIR,
/// else ../shared/meshes next to the project), or "" when the dragon and the Buddha are not there.
inline std::string StanfordMeshDir() {
  const std::filesystem::path dir = MeshFolder(SceneLoadOptions{});
  return std::filesystem::exists(dir / "dragon_20k.ply") &&
                 std::filesystem::exists(dir / "buddha_100k.ply")
             ? dir.lexically_normal().string()
             : std::string();
}

}  // namespace lcgi::test
