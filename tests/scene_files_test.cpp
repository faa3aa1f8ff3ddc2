// JSON scene files with meshes: OBJ + MTL, PLY and glTF through assimp, path resolution.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "lcgi/scene/sceneloader.h"
#include "lcgi/util/error.h"
#include "scene_testutil.h"

namespace lcgi {
namespace {

namespace fs = std::filesystem;

/// A unit quad (2 triangles, material a, Kd 0.1 0.2 0.3) and a triangle (material b).
constexpr const char* kObj =
    "mtllib two.mtl\n"
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\n"
    "usemtl a\nf 1 2 3 4\n"
    "usemtl b\nf 1 2 5\n";
constexpr const char* kMtl =
    "newmtl a\nKd 0.1 0.2 0.3\nKs 0.25 0.25 0.25\nNs 20\nKe 0 0 0\n"
    "newmtl b\nKd 0.9 0.5 0.1\nKe 1 2 3\n";

/// A scene with one mesh `file` and nothing else.
std::string MeshScene(const std::string& file, const std::string& extra = "") {
  return std::string("{\"meshes\": [{\"file\": \"") + file + "\"" + extra + "}]}";
}

TEST(SceneFiles, ObjWithMtl) {
  const fs::path dir = test::ScratchFolder();
  test::WriteFile(dir / "two.obj", kObj);
  test::WriteFile(dir / "two.mtl", kMtl);
  const Scene s = LoadScene(test::WriteFile(dir / "scene.json", MeshScene("two.obj")));
  ASSERT_EQ(s.triangles.size(), 3u);
  int quad = 0, tri = 0;
  for (const Triangle& t : s.triangles) {
    const Material& m = s.materials[t.material];
    if (m.albedo == Rgb{0.1f, 0.2f, 0.3f}) {
      EXPECT_EQ(m.specular, Rgb(0.25f));
      EXPECT_EQ(m.shininess, 20.0f);
      EXPECT_EQ(m.emission, Rgb(0.0f));
      ++quad;
    } else {
      EXPECT_EQ(m.albedo, (Rgb{0.9f, 0.5f, 0.1f}));
      EXPECT_EQ(m.emission, (Rgb{1, 2, 3}));
      ++tri;
    }
  }
  EXPECT_EQ(quad, 2);
  EXPECT_EQ(tri, 1);
}

TEST(SceneFiles, MaterialOverridesTheFile) {
  const fs::path dir = test::ScratchFolder();
  test::WriteFile(dir / "two.obj", kObj);
  test::WriteFile(dir / "two.mtl", kMtl);
  const Scene s = LoadScene(test::WriteFile(
      dir / "scene.json", MeshScene("two.obj", ", \"material\": {\"albedo\": [0.5, 0.6, 0.7]}")));
  for (const Triangle& t : s.triangles)
    EXPECT_EQ(s.materials[t.material].albedo, (Rgb{0.5f, 0.6f, 0.7f}));
}

TEST(SceneFiles, ObjNormalsAreKept) {
  const fs::path dir = test::ScratchFolder();
  test::WriteFile(dir / "n.obj",
                  "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvn 0.6 0 0.8\nvn 0 0.6 0.8\n"
                  "f 1//1 2//2 3//3\n");
  const Scene s = LoadScene(test::WriteFile(dir / "scene.json", MeshScene("n.obj")));
  ASSERT_EQ(s.triangles.size(), 1u);
  for (int k = 0; k < 3; ++k) {
    const Vec3 p = s.positions[s.triangles[0].v[k]], n = s.normals[s.triangles[0].v[k]];
    const Vec3 expected =
        p.x > 0.5f ? Vec3{0.6f, 0, 0.8f} : (p.y > 0.5f ? Vec3{0, 0.6f, 0.8f} : Vec3{0, 0, 1});
    EXPECT_NEAR(Length(n - expected), 0, 1e-6f);
  }
}

TEST(SceneFiles, ObjTransform) {
  // scale 2, then 90 degrees about z ((1,0,0) -> (0,1,0)), then translate.
  const fs::path dir = test::ScratchFolder();
  test::WriteFile(dir / "t.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  const Scene s = LoadScene(test::WriteFile(
      dir / "scene.json", MeshScene("t.obj",
                                    ", \"transform\": {\"scale\": 2, \"rotate_deg\": [0, 0, 90], "
                                    "\"translate\": [10, 0, 0]}")));
  ASSERT_EQ(s.positions.size(), 3u);
  std::vector<Vec3> expected = {{10, 0, 0}, {10, 2, 0}, {8, 0, 0}};
  for (const Vec3& e : expected) {
    float best = kInfinity;
    for (const Vec3& p : s.positions) best = std::min(best, Length(p - e));
    EXPECT_LT(best, 1e-5f) << e.x << " " << e.y << " " << e.z;
  }
  EXPECT_NEAR(s.GeometricNormal(0).z, 1.0f, 1e-6f);  // the winding is kept
}

TEST(SceneFiles, MirroringScaleKeepsTrianglesFacingTheirNormals) {
  const fs::path dir = test::ScratchFolder();
  test::WriteFile(dir / "t.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\n");
  const Scene s = LoadScene(test::WriteFile(
      dir / "scene.json", MeshScene("t.obj", ", \"transform\": {\"scale\": [-1, 1, 1]}")));
  const Vec3 ng = s.GeometricNormal(0);
  EXPECT_NEAR(ng.z, 1.0f, 1e-6f);
  EXPECT_GT(Dot(ng, s.normals[s.triangles[0].v[0]]), 0.999f);
}

TEST(SceneFiles, PlyGetsSmoothNormals) {
  // A closed pyramid: a quad base (split into 2 triangles) and 4 sides -> 6 triangles.
  const fs::path dir = test::ScratchFolder();
  test::WriteFile(dir / "p.ply",
                  "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\n"
                  "property float z\nelement face 5\nproperty list uchar int vertex_indices\n"
                  "end_header\n"
                  "0 0 0\n1 0 0\n1 0 1\n0 0 1\n0.5 0.3 0.5\n"
                  "4 0 1 2 3\n3 1 0 4\n3 2 1 4\n3 3 2 4\n3 0 3 4\n");
  const Scene s = LoadScene(test::WriteFile(dir / "scene.json", MeshScene("p.ply")));
  ASSERT_EQ(s.triangles.size(), 6u);
  ASSERT_EQ(s.normals.size(), s.positions.size());
  int apex = 0;
  for (size_t i = 0; i < s.positions.size(); ++i) {
    EXPECT_NEAR(Length(s.normals[i]), 1.0f, 1e-5f);
    // The apex is shared by four symmetric sides: its smooth normal is straight up.
    if (s.positions[i].y > 0.2f) {
      EXPECT_GT(s.normals[i].y, 0.9999f);
      ++apex;
    }
  }
  EXPECT_EQ(apex, 1);
  // The base meets the sides at more than the smoothing angle: its normals stay flat.
  for (uint32_t t = 0; t < s.triangles.size(); ++t)
    if (s.GeometricNormal(t).y < -0.99f) {
      for (uint32_t v : s.triangles[t].v) EXPECT_LT(s.normals[v].y, -0.9999f);
    }
  EXPECT_EQ(s.materials[s.triangles[0].material].albedo, Material{}.albedo);  // no colour in file
}

TEST(SceneFiles, GltfWithEmbeddedBuffer) {
  // A quad: 6 uint16 indices (12 bytes), then 4 float positions (48 bytes).
  std::vector<uint8_t> buffer;
  for (uint16_t i : {0, 1, 2, 0, 2, 3})
    for (int b = 0; b < 2; ++b) buffer.push_back(static_cast<uint8_t>(i >> (8 * b)));
  for (float f : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 1.f, 1.f, 0.f, 0.f, 1.f, 0.f}) {
    uint8_t raw[4];
    std::memcpy(raw, &f, 4);
    buffer.insert(buffer.end(), raw, raw + 4);
  }
  const std::string gltf = R"({
    "asset": {"version": "2.0"},
    "scene": 0, "scenes": [{"nodes": [0]}],
    "nodes": [{"mesh": 0, "translation": [0, 0, 5]}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 1}, "indices": 0, "material": 0}]}],
    "materials": [{"name": "paint", "pbrMetallicRoughness": {"baseColorFactor": [0.2, 0.4, 0.6, 1]}}],
    "buffers": [{"byteLength": 60, "uri": "data:application/octet-stream;base64,)" +
                           test::Base64(buffer) + R"("}],
    "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 12, "target": 34963},
                    {"buffer": 0, "byteOffset": 12, "byteLength": 48, "target": 34962}],
    "accessors": [{"bufferView": 0, "componentType": 5123, "count": 6, "type": "SCALAR"},
                  {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3",
                   "min": [0, 0, 0], "max": [1, 1, 0]}]
  })";
  const fs::path dir = test::ScratchFolder();
  test::WriteFile(dir / "quad.gltf", gltf);
  const Scene s = LoadScene(test::WriteFile(dir / "scene.json", MeshScene("quad.gltf")));
  ASSERT_EQ(s.triangles.size(), 2u);
  for (const Triangle& t : s.triangles) {
    const Material& m = s.materials[t.material];
    EXPECT_NEAR(m.albedo.r, 0.2f, 1e-6f);
    EXPECT_NEAR(m.albedo.g, 0.4f, 1e-6f);
    EXPECT_NEAR(m.albedo.b, 0.6f, 1e-6f);
  }
  for (const Vec3& p : s.positions) EXPECT_EQ(p.z, 5.0f);  // the node's translation
  EXPECT_NEAR(s.GeometricNormal(0).z, 1.0f, 1e-6f);
}

TEST(SceneFiles, RelativePathsResolveAgainstTheSceneFolder) {
  const fs::path dir = test::ScratchFolder();
  test::WriteFile(dir / "meshes" / "t.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  const std::string scene =
      test::WriteFile(dir / "scenes" / "deep" / "scene.json", MeshScene("../../meshes/t.obj"));
  const fs::path cwd = fs::current_path();
  fs::current_path(dir / "meshes");  // anywhere but the scene's folder
  Scene s;
  EXPECT_NO_THROW(s = LoadScene(scene));
  fs::current_path(cwd);
  EXPECT_EQ(s.triangles.size(), 1u);
}

TEST(SceneFiles, MeshDirPrefix) {
  const fs::path dir = test::ScratchFolder();
  test::WriteFile(dir / "lib" / "t.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  const std::string scene = test::WriteFile(dir / "scene.json", MeshScene("$MESH_DIR/t.obj"));
  SceneLoadOptions options;
  options.meshDir = (dir / "lib").string();
  EXPECT_EQ(LoadScene(scene, options).triangles.size(), 1u);
  // Without the option: $LCGI_MESH_DIR.
  const char* old = std::getenv("LCGI_MESH_DIR");
  const std::string saved = old ? old : "";
  setenv("LCGI_MESH_DIR", (dir / "lib").c_str(), 1);
  EXPECT_EQ(LoadScene(scene).triangles.size(), 1u);
  // The option wins over the variable.
  options.meshDir = dir.string();
  EXPECT_THROW((void)LoadScene(scene, options), Error);
  if (old)
    setenv("LCGI_MESH_DIR", saved.c_str(), 1);
  else
    unsetenv("LCGI_MESH_DIR");
}

TEST(SceneFiles, ExtendsAndPalette) {
  // A file based on a built-in adds a shape using the base's material by name, and a light.
  const fs::path dir = test::ScratchFolder();
  const Scene s = LoadScene(test::WriteFile(dir / "more.json", R"({
    "extends": "cornell",
    "shapes": [{"type": "dodecahedron", "centre": [1, 1, 1], "radius": 0.2, "material": "red"}],
    "lights": [{"type": "spot", "position": [1, 1.9, 1], "direction": [0, -1, 0],
                "intensity": 2, "cutoff_deg": 60}]
  })"));
  const Scene cornell = LoadScene("cornell");
  EXPECT_EQ(s.triangles.size(), cornell.triangles.size() + 36);
  EXPECT_EQ(s.materials.size(), cornell.materials.size());  // "red" reused
  EXPECT_EQ(s.materials[s.triangles.back().material].name, "red");
  ASSERT_EQ(s.lights.size(), 2u);
  EXPECT_NEAR(s.lights[1].cosCutoff, 0.5f, 1e-6f);
  EXPECT_EQ(s.lights[1].intensity, Rgb(2.0f));
}

TEST(SceneFiles, AnimationMatchesLightAnimation) {
  const fs::path dir = test::ScratchFolder();
  const Scene s = LoadScene(test::WriteFile(dir / "a.json", R"({
    "shapes": [{"type": "box", "min": [-1, -1, -1], "max": [1, 1, 1], "inward": true}],
    "lights": [{"type": "point", "position": [0, 0, 0], "intensity": [1, 1, 1]},
               {"type": "spot", "position": [0, 0, 0], "direction": [1, 0, 0], "intensity": 1}],
    "animation": {"light": 1, "from": [-0.5, 0, 0], "to": [0.5, 0, 0], "period": 4,
                  "turn_axis": [0, 2, 0], "turn_period": 8, "direction": [0, 0, 3]}
  })"));
  const LightAnimation& a = s.animation;
  EXPECT_TRUE(a.enabled);
  EXPECT_EQ(a.light, 1);
  EXPECT_EQ(a.from, (Vec3{-0.5f, 0, 0}));
  EXPECT_EQ(a.to, (Vec3{0.5f, 0, 0}));
  EXPECT_EQ(a.period, 4.0f);
  EXPECT_EQ(a.turnAxis, (Vec3{0, 1, 0}));
  EXPECT_EQ(a.turnPeriod, 8.0f);
  EXPECT_EQ(a.baseDirection, (Vec3{0, 0, 1}));
  // A quarter of the position period: at `to`; a quarter turn about +y takes +z to +x.
  const std::vector<Light> lights = LightsAt(s, 1.0f);
  EXPECT_NEAR(Length(lights[1].position - a.to), 0, 1e-6f);
  EXPECT_NEAR(Length(LightsAt(s, 2.0f)[1].direction - Vec3{1, 0, 0}), 0, 1e-6f);
}

TEST(SceneFiles, DocumentedExampleLoads) {
  // The example of docs/scene-format.md, cut out of the page: the documentation stays true.
  if (test::StanfordMeshDir().empty()) GTEST_SKIP() << "Stanford meshes absent";
  std::ifstream in(fs::path(LCGI_SOURCE_DIR) / "docs" / "scene-format.md");
  std::stringstream page;
  page << in.rdbuf();
  const std::string text = page.str();
  const size_t section = text.find("## Example");
  ASSERT_NE(section, std::string::npos);
  const size_t begin = text.find("```json\n", section) + 8, end = text.find("```", begin);
  const fs::path dir = test::ScratchFolder();
  SceneLoadOptions options;
  options.meshDir = test::StanfordMeshDir();
  const Scene s =
      LoadScene(test::WriteFile(dir / "example.json", text.substr(begin, end - begin)), options);
  EXPECT_EQ(s.triangles.size(), 10000u + 12 + 12 + 20 * 64);
  ASSERT_EQ(s.lights.size(), 1u);
  EXPECT_TRUE(s.animation.enabled);
}

}  // namespace
}  // namespace lcgi
