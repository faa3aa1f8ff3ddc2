// Albedo textures of mesh files: decoding and sampling, OBJ map_Kd and glTF baseColorTexture
// (an embedded image), the cache's scene hash, and the reflectance the pre-process and the
// renderer see.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "lcgi/precompute/precompute.h"
#include "lcgi/render/image.h"
#include "lcgi/render/renderer.h"
#include "lcgi/rt/raytracer.h"
#include "lcgi/scene/sceneloader.h"
#include "lcgi/scene/texture.h"
#include "lcgi/util/error.h"
#include "scene_testutil.h"

namespace lcgi {
namespace {

namespace fs = std::filesystem;

// Linear values that 8-bit sRGB holds exactly (so that a written PNG reads back the same).
float Byte(int b) {
  return SrgbToLinear(static_cast<float>(b) / 255.0f);
}
const Rgb kRed{Byte(230), Byte(20), Byte(10)};
const Rgb kBlue{Byte(15), Byte(40), Byte(200)};

// A width x height PNG whose left half is left and right half right.
std::string WriteHalves(const fs::path& path, int width, int height, Rgb left, Rgb right) {
  Image image(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) image.At(x, y) = x < width / 2 ? left : right;
  WriteImage(path.string(), image);
  return path.string();
}

const Rgb kGreen{Byte(30), Byte(210), Byte(60)};
const Rgb kGrey{Byte(90), Byte(90), Byte(90)};

// A size x size PNG of four quadrants: red top left, blue top right, green bottom left, grey
// bottom right.
std::string WriteQuadrants(const fs::path& path, int size) {
  Image image(size, size);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const bool top = y < size / 2, left = x < size / 2;
      image.At(x, y) = top ? (left ? kRed : kBlue) : (left ? kGreen : kGrey);
    }
  WriteImage(path.string(), image);
  return path.string();
}

void ExpectNear(Rgb a, Rgb b, float tolerance = 1e-6f) {
  EXPECT_NEAR(a.r, b.r, tolerance);
  EXPECT_NEAR(a.g, b.g, tolerance);
  EXPECT_NEAR(a.b, b.b, tolerance);
}

TEST(Textures, DecodedTexelsAndBilinearSamples) {
  const fs::path dir = test::ScratchFolder();
  Image image(4, 2);
  const Rgb colours[8] = {kRed,      kBlue,     Rgb(Byte(128)), Rgb(0.0f),
                          Rgb(1.0f), Rgb(0.0f), kBlue,          kRed};
  for (int i = 0; i < 8; ++i) image.At(i % 4, i / 4) = colours[i];
  WriteImage((dir / "t.png").string(), image);
  const auto t = LoadTexture((dir / "t.png").string());
  ASSERT_EQ(t->width, 4);
  ASSERT_EQ(t->height, 2);
  for (int i = 0; i < 8; ++i) ExpectNear(t->Texel(i % 4, i / 4), colours[i]);
  // Texel centres: s = (i + 0.5) / 4, t = 1 - (j + 0.5) / 2 (row 0 at the top).
  ExpectNear(t->Sample({0.125f, 0.75f}), kRed);
  ExpectNear(t->Sample({0.375f, 0.25f}), Rgb(0.0f));
  // Halfway between two texels of a row, and between the rows.
  ExpectNear(t->Sample({0.25f, 0.75f}), (kRed + kBlue) * 0.5f);
  ExpectNear(t->Sample({0.125f, 0.5f}), (kRed + Rgb(1.0f)) * 0.5f);
  // The image repeats: whole numbers added to s or t sample the same, and the left edge of
  // the first column blends with the last one.
  ExpectNear(t->Sample({2.125f, -0.25f}), kRed);
  ExpectNear(t->Sample({0.0f, 0.75f}), (kRed + Rgb(0.0f)) * 0.5f);
}

TEST(Textures, UnreadableTexturesAreErrorsNamingThem) {
  const fs::path dir = test::ScratchFolder();
  const std::string bad = test::WriteFile(dir / "bad.png", "not an image");
  try {
    (void)LoadTexture(bad);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(bad + ": cannot read the texture"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW((void)LoadTexture((dir / "none.png").string()), Error);
  EXPECT_THROW((void)LoadTexture(dir.string()), Error);  // a folder
}

// A unit quad in the y = 0 plane facing +y, with s = x and t = z, and material tex.
constexpr const char* kQuadObj =
    "mtllib quad.mtl\n"
    "v 0 0 0\nv 1 0 0\nv 1 0 1\nv 0 0 1\n"
    "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
    "vn 0 1 0\n"
    "usemtl tex\nf 1/1/1 4/4/1 3/3/1 2/2/1\n";

// The scene around the quad: a light above it and a camera looking down at it.
std::string QuadScene() {
  return R"({"meshes": [{"file": "quad.obj"}],
             "lights": [{"type": "point", "position": [0.5, 1, 0.5], "intensity": 1}],
             "camera": {"position": [0.5, 2, 0.5], "target": [0.5, 0, 0.5], "up": [0, 0, -1], "fov_y_deg": 40}})";
}

Scene LoadQuad(const fs::path& dir, const std::string& mtl) {
  test::WriteFile(dir / "quad.obj", kQuadObj);
  test::WriteFile(dir / "quad.mtl", mtl);
  return LoadScene(test::WriteFile(dir / "scene.json", QuadScene()));
}

// The reflectance at the point (x, 0, z) of the quad: the triangle and barycentrics found by
// the ray tracer.
Rgb AlbedoAt(const Scene& s, const RayTracer& tracer, float x, float z) {
  RayHit rh;
  rh.ray.org = {x, 1, z};
  rh.ray.dir = {0, -1, 0};
  rh.ray.tnear = 0;
  rh.ray.tfar = 10;
  tracer.Intersect(rh);
  EXPECT_NE(rh.hit.triangle, kNoHit);
  return s.Albedo(rh.hit.triangle, rh.hit.u, rh.hit.v);
}

TEST(Textures, ObjMapKdTimesKdIsTheAlbedo) {
  const fs::path dir = test::ScratchFolder();
  WriteQuadrants(dir / "halves.png", 64);
  const Scene s = LoadQuad(dir, "newmtl tex\nKd 0.5 1 1\nmap_Kd halves.png\n");
  ASSERT_EQ(s.uvs.size(), s.positions.size());
  const RayTracer tracer(s);
  const Rgb kd{0.5f, 1, 1};
  // OBJ's t = 0 is the image's bottom row: z = 1 (t = 1) is the top.
  for (float d : {0.1f, 0.3f}) {
    ExpectNear(AlbedoAt(s, tracer, 0.5f - d, 0.5f + d), kRed * kd);
    ExpectNear(AlbedoAt(s, tracer, 0.5f + d, 0.5f + d), kBlue * kd);
    ExpectNear(AlbedoAt(s, tracer, 0.5f - d, 0.5f - d), kGreen * kd);
    ExpectNear(AlbedoAt(s, tracer, 0.5f + d, 0.5f - d), kGrey * kd);
  }
  // The cache's scene hash follows the texture and the texture coordinates.
  const uint64_t h = s.GeometryHash();
  WriteHalves(dir / "halves.png", 64, 64, kBlue, kRed);
  EXPECT_NE(LoadQuad(dir, "newmtl tex\nKd 0.5 1 1\nmap_Kd halves.png\n").GeometryHash(), h);
  EXPECT_NE(LoadQuad(dir, "newmtl tex\nKd 0.5 1 1\n").GeometryHash(), h);
  // Texture coordinates without a texture do not change the hash (a cache made before lcgi
  // read them stays valid).
  Scene plain = LoadQuad(dir, "newmtl tex\nKd 0.5 1 1\n");
  const uint64_t withUvs = plain.GeometryHash();
  plain.uvs.clear();
  EXPECT_EQ(plain.GeometryHash(), withUvs);
  // A Windows path in the MTL file finds the file too.
  fs::create_directories(dir / "maps");
  WriteHalves(dir / "maps" / "h.png", 64, 64, kRed, kBlue);
  const Scene w = LoadQuad(dir, "newmtl tex\nKd 1 1 1\nmap_Kd maps\\h.png\n");
  ExpectNear(AlbedoAt(w, RayTracer(w), 0.2f, 0.5f), kRed);
}

TEST(Textures, MissingTextureIsAnErrorNamingTheMeshAndTheMaterial) {
  const fs::path dir = test::ScratchFolder();
  try {
    (void)LoadQuad(dir, "newmtl tex\nKd 1 1 1\nmap_Kd gone.png\n");
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("quad.obj"), std::string::npos) << m;
    EXPECT_NE(m.find("material 'tex'"), std::string::npos) << m;
    EXPECT_NE(m.find("gone.png: texture file not found"), std::string::npos) << m;
  }
  // Given a material of its own, the mesh's textures are not read.
  const Scene s = LoadScene(test::WriteFile(
      dir / "own.json", R"({"meshes": [{"file": "quad.obj", "material": {"albedo": 0.5}}]})"));
  for (const Material& m : s.materials) EXPECT_FALSE(m.albedoTexture);
  EXPECT_EQ(s.materials[s.triangles[0].material].albedo, Rgb(0.5f));
}

// glTF: the base colour factor times the base colour texture, an image embedded as a data URI
// (assimp hands it over as an embedded texture). glTF's texture coordinates have t = 0 at the
// image's top.
TEST(Textures, GltfBaseColourTextureEmbedded) {
  const fs::path dir = test::ScratchFolder();
  const std::string png = WriteQuadrants(dir / "quadrants.png", 16);
  std::ifstream in(png, std::ios::binary);
  const std::vector<uint8_t> image{std::istreambuf_iterator<char>(in),
                                   std::istreambuf_iterator<char>()};
  // The quad of ObjMapKdTimesKdIsTheAlbedo: 6 indices, 4 positions, 4 texture coordinates.
  std::vector<uint8_t> buffer;
  for (uint16_t i : {0, 3, 2, 0, 2, 1})
    for (int b = 0; b < 2; ++b) buffer.push_back(static_cast<uint8_t>(i >> (8 * b)));
  const auto floats = [&buffer](std::initializer_list<float> values) {
    for (float f : values) {
      uint8_t raw[4];
      std::memcpy(raw, &f, 4);
      buffer.insert(buffer.end(), raw, raw + 4);
    }
  };
  floats({0, 0, 0, 1, 0, 0, 1, 0, 1, 0, 0, 1});
  floats({0, 1, 1, 1, 1, 0, 0, 0});  // glTF t = 1 - OBJ t
  const std::string gltf = R"({
    "asset": {"version": "2.0"},
    "scene": 0, "scenes": [{"nodes": [0]}],
    "nodes": [{"mesh": 0}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 1, "TEXCOORD_0": 2}, "indices": 0,
                                "material": 0}]}],
    "materials": [{"name": "paint", "pbrMetallicRoughness": {
        "baseColorFactor": [0.5, 1, 1, 1], "baseColorTexture": {"index": 0}}}],
    "textures": [{"source": 0}],
    "images": [{"uri": "data:image/png;base64,)" +
                           test::Base64(image) + R"("}],
    "buffers": [{"byteLength": 92, "uri": "data:application/octet-stream;base64,)" +
                           test::Base64(buffer) + R"("}],
    "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 12, "target": 34963},
                    {"buffer": 0, "byteOffset": 12, "byteLength": 48, "target": 34962},
                    {"buffer": 0, "byteOffset": 60, "byteLength": 32, "target": 34962}],
    "accessors": [{"bufferView": 0, "componentType": 5123, "count": 6, "type": "SCALAR"},
                  {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3",
                   "min": [0, 0, 0], "max": [1, 0, 1]},
                  {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"}]
  })";
  ASSERT_EQ(buffer.size(), 92u);
  test::WriteFile(dir / "quad.gltf", gltf);
  const Scene s =
      LoadScene(test::WriteFile(dir / "scene.json", R"({"meshes": [{"file": "quad.gltf"}]})"));
  ASSERT_EQ(s.triangles.size(), 2u);
  const RayTracer tracer(s);
  const Rgb factor{0.5f, 1, 1};
  // The image's top (glTF t = 0) at z = 1, as with the OBJ quad.
  ExpectNear(AlbedoAt(s, tracer, 0.2f, 0.8f), kRed * factor);
  ExpectNear(AlbedoAt(s, tracer, 0.8f, 0.8f), kBlue * factor);
  ExpectNear(AlbedoAt(s, tracer, 0.2f, 0.2f), kGreen * factor);
  ExpectNear(AlbedoAt(s, tracer, 0.8f, 0.2f), kGrey * factor);
}

// The pre-process's points and VPLs get the texture's reflectance where they lie, and the
// direct light the renderer draws is the texture's colour: on the red half red over blue as
// kRed's, on the blue half as kBlue's.
TEST(Textures, PointsAndPixelsSeeTheTexture) {
  const fs::path dir = test::ScratchFolder();
  WriteHalves(dir / "halves.png", 64, 64, kRed, kBlue);
  const Scene s = LoadQuad(dir, "newmtl tex\nKd 1 1 1\nmap_Kd halves.png\n");
  const RayTracer tracer(s);
  PrecomputeOptions o;
  o.points = 400;
  o.vpls = 100;
  const Precomputed pre = Precompute(s, tracer, o);
  int left = 0, right = 0;
  for (const auto* set : {&pre.points, &pre.vpls})
    for (const SurfacePoint& p : *set) {
      // (Within half a texel of the quad's left and right edges the repeated image blends
      // the two halves.)
      const float x = p.position.x;
      if (x > 0.02f && x < 0.45f) ExpectNear(p.albedo, kRed), ++left;
      if (x > 0.55f && x < 0.98f) ExpectNear(p.albedo, kBlue), ++right;
    }
  EXPECT_GT(left, 100);
  EXPECT_GT(right, 100);
  Image image(64, 64);
  RenderOptions ro;
  ro.width = ro.height = 64;
  Renderer(tracer).RenderInto(image, s.camera, s.lights, ro);
  // The quad covers some 1900 of the 4096 pixels.
  int redPixels = 0, bluePixels = 0;
  for (const Rgb& px : image.pixels) {
    if (px.b == 0 && px.r == 0) continue;
    const float ratio = px.r / px.b;
    if (std::abs(ratio - kRed.r / kRed.b) < 1e-3f * ratio) ++redPixels;
    if (std::abs(ratio - kBlue.r / kBlue.b) < 1e-3f * ratio) ++bluePixels;
  }
  EXPECT_GT(redPixels, 800);
  EXPECT_GT(bluePixels, 800);
}

}  // namespace
}  // namespace lcgi
