// Helpers of the scene tests: a fresh temporary folder and file writing.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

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

/// Base64 (RFC 4648, with padding), for data URIs in glTF files.
inline std::string Base64(const std::vector<uint8_t>& bytes) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < bytes.size(); i += 3) {
    uint32_t v = bytes[i] << 16;
    if (i + 1 < bytes.size()) v |= bytes[i + 1] << 8;
    if (i + 2 < bytes.size()) v |= bytes[i + 2];
    out += k[(v >> 18) & 63];
    out += k[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? k[(v >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? k[v & 63] : '=';
  }
  return out;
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
