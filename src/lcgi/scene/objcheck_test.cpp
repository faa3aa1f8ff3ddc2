// The check of an OBJ file's material libraries: every texture statement assimp 5.2 crashes on
// when it comes before the first newmtl is refused in one line naming the MTL file (against
// assimp itself: a statement the check missed would crash this test), and what assimp reads
// safely still loads.
#include "lcgi/scene/objcheck.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "lcgi/render/image.h"
#include "lcgi/scene/meshes.h"
#include "lcgi/util/error.h"
#include "scratch.h"

namespace lcgi {
namespace {

namespace fs = std::filesystem;

const char kTriangle[] = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

void Write(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

/// The message LoadMeshFile throws for the OBJ file `obj`, or "" if it loads.
std::string LoadError(const fs::path& obj) {
  try {
    (void)LoadMeshFile(obj.string());
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(ObjCheck, TexturesBeforeTheFirstMaterialAreRefusedNamingTheLibrary) {
  const fs::path dir = test::ScratchFolder();
  const fs::path obj = dir / "m.obj", mtl = dir / "m.mtl";
  Write(obj, std::string("mtllib m.mtl\n") + kTriangle);
  // Each of these, before any newmtl, crashed assimp 5.2's MTL reader (SIGSEGV in `lcgi render`).
  for (const char* statement :
       {"map_Kd x.png", "map_Ka x.png", "map_Ks x.png", "map_Ke x.png", "map_d x.png",
        "map_Ns x.png", "map_bump x.png", "map_Bump x.png", "map_bump", "bump x.png", "norm x.png",
        "disp x.png", "map_disp", "map_Pr x.png", "map_Pm x.png", "map_Ps x.png", "map_Kn x.png",
        "map_Kd -bm 1 x.png", "bumpy x"}) {
    for (const std::string& before : std::vector<std::string>{
             "", "# a comment\n", "Kd 1 1 1\n", "x\r", "x\r\n", "x\f", std::string("x\0", 2)}) {
      Write(mtl, before + statement + "\nnewmtl a\nKd 0.5 0.5 0.5\n");
      const std::string e = LoadError(obj);
      // Lines as an editor counts them: NUL and form feed end assimp's lines, not the editor's.
      const std::string line = before.ends_with('\n') || before == "x\r" ? "2" : "1";
      const std::string word = std::string(statement).substr(0, std::string(statement).find(' '));
      EXPECT_EQ(e, obj.string() + ": material library " + mtl.string() + ", line " + line +
                       ": texture statement '" + word + "' before the first newmtl")
          << statement;
    }
  }
  // After a newmtl the same statements are a material's textures (lcgi reads map_Kd only).
  Write(obj, std::string("mtllib m.mtl\nusemtl a\n") + kTriangle);
  Write(mtl, "newmtl a\nmap_Kd x.png\nbump x.png\nKd 0.5 0.25 0.5\n");
  WriteImage((dir / "x.png").string(), Image(2, 2));
  const MeshFile mesh = LoadMeshFile(obj.string());
  ASSERT_EQ(mesh.mesh.slots.size(), 1u);
  const Material& a = mesh.materials.at(mesh.mesh.slots[0]);
  EXPECT_EQ(a.name, "a");
  EXPECT_FLOAT_EQ(a.albedo.g, 0.25f);
  ASSERT_TRUE(a.albedoTexture);
  EXPECT_EQ(a.albedoTexture->width, 2);
}

TEST(ObjCheck, EveryLibraryAssimpWouldReadIsChecked) {
  const fs::path dir = test::ScratchFolder();
  fs::create_directories(dir / "sub");
  const std::string bad = "map_Kd x.png\n";
  Write(dir / "bad.mtl", bad);
  Write(dir / "sub" / "bad.mtl", bad);
  const fs::path obj = dir / "m.obj";
  const auto refused = [&](const std::string& mtllib, const fs::path& named) {
    Write(obj, mtllib + kTriangle);
    const std::string e = LoadError(obj);
    EXPECT_NE(e.find(obj.string() + ": material library " + named.string() + ", line 1:"),
              std::string::npos)
        << mtllib << ": " << e;
  };
  refused("mtllib bad.mtl\n", dir / "bad.mtl");
  refused("mtllib sub/bad.mtl\n", dir / "sub" / "bad.mtl");
  refused("mtllib " + (dir / "bad.mtl").string() + "\n", dir / "bad.mtl");
  refused("mtllib good.mtl bad.mtl\n", dir / "bad.mtl");
  refused("mtllib\tbad.mtl  \r", dir / "bad.mtl");
  // A library that is not there: assimp falls back to the OBJ's name with ".mtl".
  Write(dir / "m.mtl", bad);
  refused("mtllib missing.mtl\n", dir / "m.mtl");
  // Without a mtllib line assimp reads no library, and neither does the check.
  Write(obj, kTriangle);
  EXPECT_EQ(LoadError(obj), "");
  // A library that is not a file is not checked (assimp fails to read it, with its own error).
  fs::remove(dir / "m.mtl");
  Write(obj, std::string("mtllib sub\n") + kTriangle);
  EXPECT_EQ(LoadError(obj).find("material library"), std::string::npos);
}

// A mesh fuzzer seed (tests/fuzz/seeds/mesh: first byte = the format, the MTL after a line
// "#MTL") as dir/fuzz.obj and dir/fuzz.mtl, the files lcgi_fuzz_mesh makes; false when the seed
// has no MTL part.
bool WriteFuzzSeed(const std::string& name, const fs::path& dir) {
  std::ifstream in(LCGI_SOURCE_DIR "/tests/fuzz/seeds/mesh/" + name, std::ios::binary);
  const std::string bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  const size_t at = bytes.find("\n#MTL\n");
  if (at == std::string::npos) return false;
  Write(dir / "fuzz.obj", bytes.substr(1, at));
  Write(dir / "fuzz.mtl", bytes.substr(at + 6));
  return true;
}

TEST(ObjCheck, TheFuzzersCrashIsRefusedByTheMeshLoader) {
  // Found by lcgi_fuzz_mesh (tests/fuzz/seeds/mesh, first byte = the format, the MTL after a
  // line "#MTL"): an OBJ naming "fu'z.mtl", which is not there, so assimp read its fallback
  // fuzz.mtl, whose first statement after NUL bytes was "map_bumptl red" (SIGSEGV).
  const fs::path dir = test::ScratchFolder();
  ASSERT_TRUE(WriteFuzzSeed("obj_texture_before_newmtl", dir));
  EXPECT_EQ(LoadError(dir / "fuzz.obj"),
            (dir / "fuzz.obj").string() + ": material library " + (dir / "fuzz.mtl").string() +
                ", line 1: texture statement 'map_bumptl' before the first newmtl");
}

TEST(ObjCheck, AnisotropyBeforeTheFirstMaterialIsRefused) {
  // Found by lcgi_fuzz_mesh (seed obj_anisotropy_before_newmtl): "a", then a number on a later
  // line, before any newmtl; assimp wrote the value into a material that did not exist.
  const fs::path dir = test::ScratchFolder();
  ASSERT_TRUE(WriteFuzzSeed("obj_anisotropy_before_newmtl", dir));
  const std::string e = LoadError(dir / "fuzz.obj");
  EXPECT_EQ(e, (dir / "fuzz.obj").string() + ": material library " + (dir / "fuzz.mtl").string() +
                   ", line 4: material statement 'a' before the first newmtl");
  const fs::path obj = dir / "m.obj", mtl = dir / "m.mtl";
  Write(obj, std::string("mtllib m.mtl\n") + kTriangle);
  const std::pair<const char*, const char*> statements[] = {
      {"a\n1 1 1", "a"}, {"a 0.5 0.5 0.5", "a"}, {"  aniso 1", "aniso"}, {"A 1", "A"}};
  for (const auto& [statement, word] : statements) {
    Write(mtl, std::string(statement) + "\nnewmtl a\nKd 0.5 0.5 0.5\n");
    EXPECT_EQ(LoadError(obj), obj.string() + ": material library " + mtl.string() +
                                  ", line 1: material statement '" + word +
                                  "' before the first newmtl")
        << statement;
  }
  // After a newmtl it is a material's anisotropy (lcgi ignores it).
  Write(obj, std::string("mtllib m.mtl\nusemtl a\n") + kTriangle);
  Write(mtl, "newmtl a\na 0.5\nKd 0.5 0.25 0.5\n");
  EXPECT_EQ(LoadMeshFile(obj.string()).mesh.slots.size(), 1u);
}

/// MaterialLibraryLines computed another way: the whole text split into lines at once.
std::string MtllibLinesOfTheWhole(const std::string& bytes) {
  std::string out, line;
  const auto finish = [&] {
    const size_t first = line.find_first_not_of(" \t\v");
    const std::string trimmed = first == std::string::npos ? "" : line.substr(first);
    if (trimmed.starts_with("mtllib")) out += trimmed + '\n';
    line.clear();
  };
  for (const char c : bytes) {
    if (c == '\n' || c == '\r' || c == '\f' || c == '\0')
      finish();
    else
      line += c;
  }
  finish();
  return out;
}

TEST(ObjCheck, MaterialLibraryLinesAreThoseOfTheWholeTextWhateverThePieces) {
  // Random texts of the bytes that matter (the keyword's letters, blanks, line ends), read in
  // pieces of 1 to 9 bytes and in one piece: the same lines as from the whole text.
  const std::string alphabet = std::string("mtlib \t\n\r\f", 11) + '\0' + "x";
  uint64_t state = 12345;
  for (int trial = 0; trial < 3000; ++trial) {
    std::string text;
    const int length = trial % 60;
    for (int i = 0; i < length; ++i) {
      state = state * 6364136223846793005ull + 1442695040888963407ull;
      // Half of the time the keyword itself, so that many lines are mtllib lines.
      if ((state >> 60) < 3)
        text += "mtllib";
      else
        text += alphabet[(state >> 33) % alphabet.size()];
    }
    const std::string expected = MtllibLinesOfTheWhole(text);
    for (const size_t piece :
         {size_t{1}, size_t{2}, size_t{3}, size_t{5}, size_t{9}, size_t{1000}}) {
      std::istringstream in(text);
      EXPECT_EQ(MaterialLibraryLines(in, piece), expected)
          << "piece " << piece << ", text of " << text.size() << " bytes";
    }
  }
  std::istringstream in("v 0 0 0\n  mtllib a.mtl b.mtl\r\nf 1 2 3\fmtllibc.mtl");
  EXPECT_EQ(MaterialLibraryLines(in), "mtllib a.mtl b.mtl\nmtllibc.mtl\n");
}

TEST(ObjCheck, ALibraryNamedAfterALongLineIsStillChecked) {
  // The loader reads the OBJ in pieces of 1 MiB: an mtllib line after a 3 MiB comment and one
  // that straddles a piece's end are both found.
  const fs::path dir = test::ScratchFolder();
  Write(dir / "bad.mtl", "map_Kd x.png\nnewmtl red\n");
  std::string obj = "# " + std::string(3 << 20, 'c') + "\n";
  obj += std::string((4 << 20) - obj.size() - 3, '\n') + "mtllib bad.mtl\n" + kTriangle;
  Write(dir / "long.obj", obj);
  EXPECT_EQ(LoadError(dir / "long.obj"), (dir / "long.obj").string() + ": material library " +
                                             (dir / "bad.mtl").string() +
                                             ", line 1: texture statement 'map_Kd' before the "
                                             "first newmtl");
}

}  // namespace
}  // namespace lcgi
