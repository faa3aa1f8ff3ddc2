// libFuzzer target: the text of a JSON scene file (lcgi::ParseSceneJson). Relative mesh paths
// and "$MESH_DIR/" resolve in a scratch folder holding two tiny meshes (tri.obj with tri.mtl,
// tri.ply), so a fuzzed scene can reach the mesh loader too; "extends" may name the built-ins.
// Bad input must end in lcgi::Error; any other exception, crash or sanitizer report is a bug.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz_util.h"
#include "lcgi/scene/scenefile.h"
#include "lcgi/util/error.h"

namespace {

const std::string& MeshFolder() {
  static const std::string dir = [] {
    const std::filesystem::path& d = lcgi::fuzz::ScratchFolder("scene");
    lcgi::fuzz::WriteExactly(d / "tri.obj",
                             "mtllib tri.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    lcgi::fuzz::WriteExactly(d / "tri.mtl", "newmtl m\nKd 0.5 0.5 0.5\n");
    lcgi::fuzz::WriteExactly(
        d / "tri.ply",
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
        "property float y\nproperty float z\nelement face 1\nproperty list "
        "uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
    return d.string();
  }();
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  lcgi::SceneLoadOptions options;
  options.meshDir = MeshFolder();
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const lcgi::Scene scene = lcgi::ParseSceneJson(text, "fuzz.json", MeshFolder(), options);
    (void)scene.GeometryHash();
  } catch (const lcgi::Error&) {
  }
  return 0;
}
