#include "lcgi/scene/plycheck.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <string>
#include <tuple>
#include <vector>

#include "lcgi/scene/meshes.h"
#include "lcgi/util/error.h"

namespace lcgi {
namespace {

const std::string kHeader =
    "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
    "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";

/// The message CheckPlyStructure throws for bytes, or "" when it accepts them.
std::string Refusal(const std::string& bytes) {
  try {
    CheckPlyStructure(bytes, "m.ply");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

std::string Bytes(std::initializer_list<int> bytes) {
  std::string s;
  for (int b : bytes) s += static_cast<char>(b);
  return s;
}

std::string BinaryHeader(const char* order) {
  return std::string("ply\nformat binary_") + order +
         "_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float "
         "z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
}

TEST(PlyCheck, AcceptsTheSeedMeshes) {
  int checked = 0;
  for (const auto& e :
       std::filesystem::directory_iterator(LCGI_SOURCE_DIR "/tests/fuzz/seeds/mesh")) {
    if (e.path().extension() != ".ply") continue;
    std::ifstream in(e.path(), std::ios::binary);
    // The fuzz seeds start with the byte that picks the format (tests/fuzz/mesh_fuzz.cpp).
    std::string bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    ASSERT_FALSE(bytes.empty());
    bytes.erase(0, 1);
    EXPECT_TRUE(LooksLikePly(bytes)) << e.path();
    EXPECT_EQ(Refusal(bytes), "") << e.path();
    ++checked;
  }
  EXPECT_GE(checked, 3);
}

TEST(PlyCheck, AcceptsWellFormedFiles) {
  EXPECT_EQ(Refusal(kHeader + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"), "");
  // Comments, obj_info, CRLF line ends, tabs, a sign, extra bytes after the body.
  EXPECT_EQ(Refusal("ply\r\nformat ascii 1.0\r\ncomment hi\r\nobj_info x\r\nelement vertex 1\r\n"
                    "property\tdouble x\r\nend_header\r\n+1.5e3\r\ntrailing"),
            "");
  // 3 floats of 4 bytes per vertex, then a uchar count and 3 ints.
  const std::string le = std::string(36, '\0') + Bytes({3, 0, 0, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0});
  EXPECT_EQ(Refusal(BinaryHeader("little") + le), "");
  EXPECT_EQ(Refusal(BinaryHeader("big") + le), "");  // the same size in either order
  EXPECT_FALSE(LooksLikePly("plyx\n"));
  EXPECT_FALSE(LooksLikePly("v 0 0 0\n"));
}

TEST(PlyCheck, RefusesEachKindOfBrokenFile) {
  const std::string le = BinaryHeader("little");
  const std::string be = BinaryHeader("big");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "does not start with a line 'ply'"},
      {"ply", "does not start with a line 'ply'"},
      {"ply\nformat ascii 1.0\nelement vertex 0\n", "no end_header line"},
      {"ply\nformat ascii 1.0\n\nend_header\n", "header line 3 is empty"},
      {"ply\nformat ascii 2.0\nend_header\n", "header line 2: expected 'format <type> 1.0'"},
      {"ply\nformat utf8 1.0\nend_header\n", "unknown format 'utf8'"},
      {"ply\nformat ascii 1.0\nformat ascii 1.0\nend_header\n", "a second format line"},
      {"ply\nelement vertex 1\nend_header\n", "an element before the format line"},
      {"ply\nend_header\n", "the header has no format line"},
      {"ply\nformat ascii 1.0\nelement vertex 4294967296\nend_header\n", "below 2^32"},
      {"ply\nformat ascii 1.0\nelement vertex -1\nend_header\n", "below 2^32"},
      {"ply\nformat ascii 1.0\nproperty float x\nend_header\n", "a property before any element"},
      {"ply\nformat ascii 1.0\nelement v 1\nproperty half x\nend_header\n",
       "expected 'property <type> <name>'"},
      {"ply\nformat ascii 1.0\nelement f 1\nproperty list float int i\nend_header\n",
       "expected 'property list <integer type> <type> <name>'"},
      {"ply\nformat ascii 1.0\nelement v 5\nend_header\n", "has instances but no properties"},
      {"ply\nformat ascii 1.0\nend_header extra\n", "expected 'end_header' alone"},
      {"ply\nformat ascii 1.0\nelem\x01nt v 1\nend_header\n", "unknown keyword 'elem?nt'"},
      {kHeader + "0 0 0\n1 0 0\n", "the body ends at vertex 2 of the 3"},
      {kHeader + "0 0 0\n1 0 0\n0 1 0\n3 0 1\n", "the body ends at face 0 of the 1"},
      {kHeader + "0 0 0\n1 x 0\n0 1 0\n3 0 1 2\n", "vertex 1: not a number"},
      {kHeader + "0 0 0\n1 0 0\n0 1 0\n3 0 1.5 2\n", "face 0: not a number"},
      {kHeader + "0 0 0\n1 0 0\n0 1 0\n3.0 0 1 2\n", "face 0: not a number"},
      {kHeader + "0 0 0\n1 0 0\n0 1 0\n256 0 1 2\n", "face 0: a bad list length"},
      {kHeader + "0 0 0\n1 0 0\n0 1 0\n2 0 1\n", "face 0: fewer than 3 vertex indices"},
      // A face without indices made assimp's triangulation abort (ai_assert, found by fuzzing).
      {le + std::string(36, '\0') + Bytes({0}), "face 0 has fewer than 3 vertex indices"},
      {le + std::string(36, '\0'), "the body ends at face 0 of the 1"},
      {le + std::string(36, '\0') + Bytes({3, 0, 0, 0, 0, 1, 0, 0, 0, 2, 0, 0}),
       "the body ends at face 0 of the 1"},
      {be + std::string(35, '\0'), "the body ends at vertex 2 of the 3"},
      {"ply\nformat binary_little_endian 1.0\nelement f 1\nproperty list char int i\n"
       "end_header\n\xff",
       "f 0: a negative list length"},
      {"ply\nformat binary_big_endian 1.0\nelement f 1\nproperty list int uchar i\n"
       "end_header\n\x7f\xff\xff\xff" +
           std::string(100, '\0'),
       "the body ends at f 0 of the 1"},
  };
  for (const auto& [bytes, needle] : cases) {
    const std::string what = Refusal(bytes);
    EXPECT_NE(what.find("m.ply: not a valid PLY file: "), std::string::npos) << what;
    EXPECT_NE(what.find(needle), std::string::npos) << "'" << needle << "' not in: " << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
}

TEST(PlyCheck, TheFileThatCrashedAssimpIsRefusedByTheMeshLoader) {
  // Found by lcgi_fuzz_mesh: a big-endian PLY whose 'element face' and 'end_header' lines are
  // broken; assimp 5.2's reader followed it out of its buffer (SIGSEGV in `lcgi render`).
  const std::string bytes =
      "ply\nformat binary_big_endian 1.0\nelement vertex 4\nproperty float x\nproperty float "
      "y\nproperty float z\nelem`nt face 2\nproperty list uchar int vertex_indices\nend_he" +
      std::string(22, '\xcf') + "ader\n" +
      Bytes({0, 0, 0,  0,   0, 0,  0,   0,   0, 0,  0,   0, 63, 128, 0, 0, 0, 0, 0,
             0, 0, 0,  0,   0, 63, 128, 0,   0, 63, 128, 0, 0,  0,   0, 0, 0, 0, 0,
             0, 0, 63, 128, 0, 0,  63,  128, 0, 0,  3,   0, 0,  0,   0, 0, 0, 0, 1,
             0, 0, 0,  2,   3, 0,  0,   0,   0, 0,  0,   0, 2,  0,   0, 0, 3});
  ASSERT_EQ(bytes.size(), 262u);
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("lcgi-plycheck-" + std::to_string(::getpid()));
  std::filesystem::create_directories(path);
  for (const char* name : {"crash.ply", "crash.obj"}) {  // by name, and by content
    const std::string file = (path / name).string();
    std::ofstream(file, std::ios::binary) << bytes;
    try {
      (void)LoadMeshFile(file);
      ADD_FAILURE() << "no Error for " << name;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(file + ": not a valid PLY file: header line 7: "
                                                  "unknown keyword 'elem`nt'"),
                std::string::npos)
          << e.what();
    }
  }
  std::filesystem::remove_all(path);
}

TEST(PlyCheck, TheFilesOfTheLongFuzzRunAreRefusedByTheMeshLoader) {
  // Found by lcgi_fuzz_mesh in the long run (the fuzz seeds, first byte = the format):
  // a binary PLY whose one face assimp's reader drops, leaving a mesh that claims polygons, on
  // which assimp's triangulation aborted (ai_assert, SIGABRT); and a one-line OBJ (reported by
  // ASan's strict string check inside assimp, suppressed in scripts/asan.supp), refused as well.
  const std::filesystem::path seeds = LCGI_SOURCE_DIR "/tests/fuzz/seeds/mesh";
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("lcgi-plycheck-fuzz-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  for (const auto& [seed, name, why] :
       {std::tuple{"ply_polygons_without_polygon", "m.ply", "mesh 0 has broken faces"},
        std::tuple{"obj_one_line_no_nul", "m.obj", "OBJ: Invalid face index."}}) {
    std::ifstream in(seeds / seed, std::ios::binary);
    std::string bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    ASSERT_FALSE(bytes.empty()) << seed;
    const std::string file = (dir / name).string();
    std::ofstream(file, std::ios::binary) << bytes.substr(1);
    try {
      (void)LoadMeshFile(file);
      ADD_FAILURE() << "no Error for " << seed;
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()), file + ": cannot read the mesh file: " + why) << seed;
    }
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace lcgi
