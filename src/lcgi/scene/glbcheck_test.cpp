#include "lcgi/scene/glbcheck.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "lcgi/scene/meshes.h"
#include "lcgi/util/error.h"

namespace lcgi {
namespace {

void Put32(std::string& s, size_t at, uint32_t v) {
  for (int b = 0; b < 4; ++b) s[at + b] = static_cast<char>(v >> (8 * b));
}
std::string Le32(uint32_t v) {
  std::string s(4, '\0');
  Put32(s, 0, v);
  return s;
}

/// A GLB holding one quad (two triangles): header, JSON chunk, BIN chunk (indices, positions).
std::string QuadGlb() {
  std::string bin;
  for (uint16_t i : {0, 1, 2, 0, 2, 3}) bin += std::string{static_cast<char>(i), '\0'};
  for (float f : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 1.f, 1.f, 0.f, 0.f, 1.f, 0.f}) {
    char raw[4];
    std::memcpy(raw, &f, 4);
    bin.append(raw, 4);
  }
  std::string json = R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
    "nodes": [{"mesh": 0}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 1}, "indices": 0}]}],
    "buffers": [{"byteLength": 60}],
    "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 12},
                    {"buffer": 0, "byteOffset": 12, "byteLength": 48}],
    "accessors": [{"bufferView": 0, "componentType": 5123, "count": 6, "type": "SCALAR"},
                  {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3",
                   "min": [0, 0, 0], "max": [1, 1, 0]}]})";
  while (json.size() % 4) json += ' ';
  const uint32_t length = static_cast<uint32_t>(12 + 8 + json.size() + 8 + bin.size());
  return "glTF" + Le32(2) + Le32(length) + Le32(static_cast<uint32_t>(json.size())) + "JSON" +
         json + Le32(static_cast<uint32_t>(bin.size())) + std::string("BIN\0", 4) + bin;
}

/// The message CheckGlbStructure throws for bytes, or "" when it accepts them.
std::string Refusal(const std::string& bytes) {
  std::istringstream in(bytes);
  try {
    CheckGlbStructure(in, bytes.size(), "m.glb");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(GlbCheck, AcceptsAWellFormedFileThatAssimpReads) {
  const std::string glb = QuadGlb();
  EXPECT_TRUE(LooksLikeGlb(glb));
  EXPECT_EQ(Refusal(glb), "");
  EXPECT_EQ(Refusal(glb + "trailing"), "");  // bytes past the header's length are not read
  const std::filesystem::path path = std::filesystem::temp_directory_path() /
                                     ("lcgi_glbcheck_" + std::to_string(::getpid()) + ".glb");
  std::ofstream(path, std::ios::binary) << glb;
  const MeshFile m = LoadMeshFile(path.string());
  std::filesystem::remove(path);
  EXPECT_EQ(m.mesh.triangles.size(), 2u);
}

TEST(GlbCheck, RefusesHeadersThatDoNotHoldTogether) {
  const std::string ok = QuadGlb();
  auto with = [&ok](size_t at, uint32_t v) {
    std::string s = ok;
    Put32(s, at, v);
    return s;
  };
  const auto refused = [](const std::string& bytes, const std::string& needle) {
    const std::string why = Refusal(bytes);
    EXPECT_NE(why.find("m.glb: not a valid GLB file: "), std::string::npos) << why;
    EXPECT_NE(why.find(needle), std::string::npos) << why;
  };
  refused(ok.substr(0, 10), "12-byte header");
  refused(with(4, 1), "version 1");
  refused(with(8, static_cast<uint32_t>(ok.size() + 1)), "length of");
  refused(with(12, 0xffffffffu), "4294967295 bytes");  // the JSON chunk: assimp took 4 GB
  refused(with(16, 0x004E4942u), "first chunk is not of type JSON");
  const size_t bin = 20 + (ok[12] & 0xff) + ((ok[13] & 0xff) << 8);  // the BIN chunk's header
  refused(with(bin, 1000), "chunk 1");
  refused(with(8, 22), "chunk 0");  // the JSON chunk runs past the header's length
}

}  // namespace
}  // namespace lcgi
