// libFuzzer target: the bytes of a mesh file through lcgi::LoadMeshFile (assimp, then lcgi's
// own checks and smooth normals). The first byte picks the format: even = OBJ, odd = PLY. For
// OBJ, bytes after a line "#MTL" become fuzz.mtl beside it (the OBJ names it with
// "mtllib fuzz.mtl"). Bad input must end in lcgi::Error; anything else is a bug.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz_util.h"
#include "lcgi/scene/meshes.h"
#include "lcgi/util/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const std::filesystem::path& dir = lcgi::fuzz::ScratchFolder("mesh");
  const bool ply = data[0] & 1;
  std::string_view bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  const std::filesystem::path path = dir / (ply ? "fuzz.ply" : "fuzz.obj");
  std::string_view mtl;
  if (!ply) {
    if (const size_t at = bytes.find("\n#MTL\n"); at != std::string_view::npos) {
      mtl = bytes.substr(at + 6);
      bytes = bytes.substr(0, at + 1);
    }
    lcgi::fuzz::WriteExactly(dir / "fuzz.mtl", mtl);
  }
  lcgi::fuzz::WriteExactly(path, bytes);
  try {
    const lcgi::MeshFile mesh = lcgi::LoadMeshFile(path.string());
    // What the scene builder relies on: every index and slot inside its arrays.
    for (size_t t = 0; t < mesh.mesh.triangles.size(); ++t) {
      for (uint32_t v : mesh.mesh.triangles[t])
        if (v >= mesh.mesh.positions.size()) __builtin_trap();
      if (mesh.mesh.slots[t] >= mesh.materials.size()) __builtin_trap();
    }
  } catch (const lcgi::Error&) {
  }
  return 0;
}
