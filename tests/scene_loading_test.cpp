// The built-in scenes: they load, have the thesis' triangle counts and sensible content.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "lcgi/scene/builtinscenes.h"
#include "lcgi/scene/sceneloader.h"
#include "lcgi/util/error.h"
#include "scene_testutil.h"

namespace lcgi {
namespace {

Scene LoadWithMeshes(const std::string& name) {
  SceneLoadOptions options;
  options.meshDir = test::StanfordMeshDir();
  return LoadScene(name, options);
}

TEST(SceneLoading, BuiltinNamesAreTheThesisScenes) {
  const std::vector<std::string> names = BuiltinSceneNames();
  const std::vector<std::string> expected = {"cornell",      "sphere",    "maze",
                                             "maze-rotated", "colourful", "buddha"};
  EXPECT_EQ(names, expected);
}

TEST(SceneLoading, EmbeddedTextIsTheSceneFile) {
  // The built-ins are scenes/<name>.json, embedded at build time: no second copy.
  for (const BuiltinSceneText& s : BuiltinSceneTexts()) {
    std::ifstream in(std::filesystem::path(LCGI_SOURCE_DIR) / "scenes" /
                     (std::string(s.name) + ".json"));
    ASSERT_TRUE(in) << s.name;
    std::stringstream text;
    text << in.rdbuf();
    EXPECT_EQ(text.str(), s.json) << s.name;
  }
}

TEST(SceneLoading, Cornell) {
  const Scene s = LoadScene("cornell");
  EXPECT_EQ(s.triangles.size(), 30u);  // 5 walls x 2 + 2 blocks x 5 faces x 2
  ASSERT_EQ(s.lights.size(), 1u);
  EXPECT_TRUE(s.animation.enabled);
  const Bounds3 b = s.Bounds();
  EXPECT_TRUE(b.Contains(s.lights[0].position));
  EXPECT_FALSE(b.Contains(s.camera.position));  // looks in through the open front
  // Walls: x = 0 red facing +x, x = 2 green facing -x, the floor white facing up.
  int red = 0, green = 0, floor = 0;
  for (uint32_t t = 0; t < s.triangles.size(); ++t) {
    const Triangle& tri = s.triangles[t];
    const Vec3 c = (s.positions[tri.v[0]] + s.positions[tri.v[1]] + s.positions[tri.v[2]]) / 3;
    const Vec3 n = s.GeometricNormal(t);
    const Rgb a = s.materials[tri.material].albedo;
    if (std::abs(c.x) < 1e-5f) {
      EXPECT_GT(n.x, 0.999f);
      EXPECT_GT(a.r, 3 * a.g);
      ++red;
    } else if (std::abs(c.x - 2) < 1e-5f) {
      EXPECT_LT(n.x, -0.999f);
      EXPECT_GT(a.g, 2 * a.r);
      ++green;
    } else if (std::abs(c.y) < 1e-5f) {
      EXPECT_GT(n.y, 0.999f);
      EXPECT_EQ(a.r, a.b);
      ++floor;
    }
  }
  EXPECT_EQ(red, 2);
  EXPECT_EQ(green, 2);
  EXPECT_EQ(floor, 2);
}

TEST(SceneLoading, IsTheDefaultOfTheCommandLine) {
  EXPECT_EQ(BuiltinSceneNames()[0], "cornell");
}

TEST(SceneLoading, SphereInterior) {
  const Scene s = LoadScene("sphere");
  EXPECT_GE(s.triangles.size(), 20000u);
  for (const Vec3& p : s.positions) EXPECT_NEAR(Length(p), 1.0f, 1e-5f);
  for (uint32_t t = 0; t < s.triangles.size(); ++t) {
    const Triangle& tri = s.triangles[t];
    const Vec3 c = (s.positions[tri.v[0]] + s.positions[tri.v[1]] + s.positions[tri.v[2]]) / 3;
    ASSERT_LT(Dot(s.GeometricNormal(t), c), 0) << "triangle " << t << " faces outwards";
    ASSERT_EQ(s.materials[tri.material].albedo, Rgb(0.5f));
  }
  for (size_t i = 0; i < s.normals.size(); ++i)
    ASSERT_NEAR(Dot(s.normals[i], s.positions[i]), -1.0f, 1e-5f);  // smooth, radial, inward
  ASSERT_EQ(s.lights.size(), 1u);
  EXPECT_EQ(s.lights[0].type, LightType::kPoint);
  EXPECT_EQ(s.lights[0].position, (Vec3{0.3f, 0.2f, -0.4f}));
  EXPECT_EQ(s.lights[0].intensity, Rgb(1.0f));
  EXPECT_LT(Length(s.camera.position), 1.0f);
}

TEST(SceneLoading, MazeHas336Triangles) {
  const Scene s = LoadScene("maze");
  EXPECT_EQ(s.triangles.size(), 336u);
  ASSERT_EQ(s.lights.size(), 1u);
  EXPECT_EQ(s.lights[0].type, LightType::kSpot);
  EXPECT_EQ(s.lights[0].cosCutoff, -1.0f);  // the thesis' 180-degree cosine spot
  EXPECT_TRUE(s.animation.enabled);
  EXPECT_NE(s.animation.turnPeriod, 0.0f);
  EXPECT_GT(Length(s.animation.to - s.animation.from), 4.0f);
  // Every triangle is axis-aligned; more than two wall colours.
  for (uint32_t t = 0; t < s.triangles.size(); ++t) {
    const Vec3 n = s.GeometricNormal(t);
    ASSERT_GT(std::max({std::abs(n.x), std::abs(n.y), std::abs(n.z)}), 0.99999f);
  }
  EXPECT_GE(s.materials.size(), 4u);
}

TEST(SceneLoading, RotatedMazeHasNoAxisAlignedTriangle) {
  const Scene maze = LoadScene("maze");
  const Scene s = LoadScene("maze-rotated");
  ASSERT_EQ(s.triangles.size(), 336u);
  double area = 0, rotatedArea = 0;
  for (uint32_t t = 0; t < s.triangles.size(); ++t) {
    const Vec3 n = s.GeometricNormal(t);
    for (int k = 0; k < 3; ++k) ASSERT_LT(std::abs(n[k]), 0.99f) << "triangle " << t;
    area += maze.TriangleArea(t);
    rotatedArea += s.TriangleArea(t);
  }
  EXPECT_NEAR(rotatedArea, area, 1e-4 * area);  // a rigid motion
  // The camera and the light moved with the geometry: distances are kept.
  const Vec3 p0 = maze.positions[0], q0 = s.positions[0];
  EXPECT_NEAR(Length(s.camera.position - q0), Length(maze.camera.position - p0), 1e-4f);
  EXPECT_NEAR(Length(s.lights[0].position - q0), Length(maze.lights[0].position - p0), 1e-4f);
  EXPECT_NEAR(Length(s.animation.from - q0), Length(maze.animation.from - p0), 1e-4f);
  EXPECT_NEAR(Dot(s.animation.turnAxis, s.animation.baseDirection),
              Dot(maze.animation.turnAxis, maze.animation.baseDirection), 1e-5f);
  EXPECT_LT(std::abs(s.animation.turnAxis.y), 0.99f);  // the vertical axis rotated too
}

TEST(SceneLoading, Colourful) {
  if (test::StanfordMeshDir().empty()) GTEST_SKIP() << "Stanford meshes absent";
  const Scene s = LoadWithMeshes("colourful");
  // About 27k like the thesis': dragon 20000, spiral 6916, room 20, alcoves 20, cubes 60,
  // dodecahedron 36.
  EXPECT_EQ(s.triangles.size(), 27052u);
  ASSERT_EQ(s.lights.size(), 1u);
  EXPECT_EQ(s.lights[0].type, LightType::kSpot);
  EXPECT_TRUE(s.animation.enabled);
  EXPECT_TRUE(s.Bounds().Contains(s.animation.from) && s.Bounds().Contains(s.animation.to));
  EXPECT_TRUE(s.Bounds().Contains(s.camera.position));
}

TEST(SceneLoading, Buddha) {
  if (test::StanfordMeshDir().empty()) GTEST_SKIP() << "Stanford meshes absent";
  const Scene s = LoadWithMeshes("buddha");
  EXPECT_EQ(s.triangles.size(), 100000u + 12u);
  // The two longest walls are red and blue, everything else white.
  int red = 0, blue = 0;
  for (const Triangle& t : s.triangles) {
    const Rgb a = s.materials[t.material].albedo;
    if (a.r > 2 * a.b)
      ++red;
    else if (a.b > 2 * a.r)
      ++blue;
    else
      EXPECT_EQ(a.r, a.g);
  }
  EXPECT_EQ(red, 2);
  EXPECT_EQ(blue, 2);
  EXPECT_TRUE(s.Bounds().Contains(s.animation.from) && s.Bounds().Contains(s.animation.to));
  EXPECT_FALSE(s.normals.empty());
}

TEST(SceneLoading, MeshScenesWithoutMeshesSayWhereToPointAt) {
  SceneLoadOptions options;
  options.meshDir = (test::ScratchFolder() / "no-meshes-here").string();
  for (const auto& [name, file] :
       {std::pair{"colourful", "dragon_20k.ply"}, std::pair{"buddha", "buddha_100k.ply"}}) {
    try {
      (void)LoadScene(name, options);
      FAIL() << name << " loaded without its mesh";
    } catch (const Error& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(file), std::string::npos) << m;
      EXPECT_NE(m.find("--mesh-dir"), std::string::npos) << m;
      EXPECT_NE(m.find("LCGI_MESH_DIR"), std::string::npos) << m;
      EXPECT_NE(m.find("meshes[0].file"), std::string::npos) << m;
      EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    }
  }
}

TEST(SceneLoading, LightsAreInsideTheirScenes) {
  for (const char* name : {"cornell", "sphere", "maze", "maze-rotated"}) {
    const Scene s = LoadScene(name);
    for (const Light& l : s.lights) EXPECT_TRUE(s.Bounds().Contains(l.position)) << name;
  }
}

}  // namespace
}  // namespace lcgi
