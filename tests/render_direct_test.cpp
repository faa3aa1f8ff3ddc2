// Direct light of the Renderer against values computed independently per pixel: the camera ray
// of the documented pinhole (scene.h) hits an analytic plane, and the radiance there is
// rho / pi * I(w) * cos(theta) / d^2 (DESIGN.md, "Radiometry").
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <optional>

#include "lcgi/render/pointsetlight.h"
#include "lcgi/render/renderer.h"
#include "lcgi/rt/raytracer.h"
#include "lcgi/scene/sceneloader.h"
#include "lcgi/util/error.h"
#include "lcgi/util/rng.h"

namespace lcgi {
namespace {

struct V {
  double x, y, z;
};
V operator+(V a, V b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
V operator-(V a, V b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
V operator*(V a, double s) {
  return {a.x * s, a.y * s, a.z * s};
}
double Dot(V a, V b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
V Cross(V a, V b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
V Unit(V a) {
  return a * (1 / std::sqrt(Dot(a, a)));
}
V ToV(Vec3 a) {
  return {a.x, a.y, a.z};
}

constexpr double kPiD = 3.14159265358979323846;

/// Adds an axis-aligned square at height z, half-size h, centred at (cx, cy), facing +z.
void AddSquare(Scene& scene, float cx, float cy, float z, float h, uint32_t material,
               bool flip = false) {
  const auto base = static_cast<uint32_t>(scene.positions.size());
  scene.positions.push_back({cx - h, cy - h, z});
  scene.positions.push_back({cx + h, cy - h, z});
  scene.positions.push_back({cx + h, cy + h, z});
  scene.positions.push_back({cx - h, cy + h, z});
  if (flip) {
    scene.triangles.push_back({{base, base + 2, base + 1}, material});
    scene.triangles.push_back({{base, base + 3, base + 2}, material});
  } else {
    scene.triangles.push_back({{base, base + 1, base + 2}, material});
    scene.triangles.push_back({{base, base + 2, base + 3}, material});
  }
}

/// A large plane z = 0 of albedo rho, seen from above at an angle.
Scene PlaneScene(bool flip = false) {
  Scene scene;
  scene.name = "plane";
  Material m;
  m.albedo = Rgb{0.7f, 0.5f, 0.3f};
  scene.materials.push_back(m);
  AddSquare(scene, 0, 0, 0, 50, 0, flip);
  scene.camera.position = {0.4f, -0.9f, 1.6f};
  scene.camera.target = {0.1f, 0.2f, 0};
  scene.camera.up = {0, 0, 1};
  scene.camera.fovYDeg = 50;
  return scene;
}

/// The camera ray through image point (sx, sy), from the convention in scene.h / camera.h.
V CameraDir(const Camera& c, int w, int h, double sx, double sy) {
  const V f = Unit(ToV(c.target) - ToV(c.position));
  const V r = Unit(Cross(f, ToV(c.up)));
  const V u = Cross(r, f);
  const double t = std::tan(0.5 * c.fovYDeg * kPiD / 180);
  const double aspect = static_cast<double>(w) / h;
  return Unit(f + r * ((2 * sx - 1) * t * aspect) + u * ((1 - 2 * sy) * t));
}

/// Hit of pixel (i, j)'s centre ray on the plane z = 0, if any.
std::optional<V> PlaneHit(const Camera& c, int w, int h, int i, int j) {
  const V o = ToV(c.position);
  const V d = CameraDir(c, w, h, (i + 0.5) / w, (j + 0.5) / h);
  if (d.z >= 0) return std::nullopt;
  return o + d * (-o.z / d.z);
}

/// rho / pi * I(w) * cos(theta) / d^2 at x on the plane (normal +z), per channel.
V ExpectedDirect(const Light& light, V x, Rgb rho) {
  const V toL = ToV(light.position) - x;
  const double d2 = Dot(toL, toL);
  const V wi = toL * (1 / std::sqrt(d2));
  const double cosTheta = std::max(0.0, wi.z);
  double falloff = 1;
  if (light.type == LightType::kSpot) falloff = std::max(0.0, -Dot(wi, Unit(ToV(light.direction))));
  const double k = falloff * cosTheta / d2 / kPiD;
  return {rho.r * light.intensity.r * k, rho.g * light.intensity.g * k,
          rho.b * light.intensity.b * k};
}

void ExpectMatches(const Scene& scene, const Light& light, double tolerance) {
  const RayTracer tracer(scene);
  const Renderer renderer(tracer);
  RenderOptions o;
  o.width = 80;
  o.height = 60;
  const Light lights[] = {light};
  RenderStats stats;
  const Image image = renderer.Render(scene.camera, lights, o, nullptr, &stats);
  ASSERT_EQ(image.width, o.width);
  ASSERT_EQ(image.height, o.height);
  int checked = 0;
  for (int j = 0; j < o.height; ++j)
    for (int i = 0; i < o.width; ++i) {
      const auto x = PlaneHit(scene.camera, o.width, o.height, i, j);
      ASSERT_TRUE(x.has_value());
      const V e = ExpectedDirect(light, *x, scene.materials[0].albedo);
      const Rgb got = image.At(i, j);
      const double want[3] = {e.x, e.y, e.z};
      for (int c = 0; c < 3; ++c) {
        ASSERT_GT(want[c], 0) << "pixel " << i << "," << j;
        ASSERT_NEAR(got[c] / want[c], 1.0, tolerance) << "pixel " << i << "," << j << " ch " << c;
      }
      ++checked;
    }
  EXPECT_EQ(checked, o.width * o.height);
  EXPECT_EQ(stats.primaryRays, static_cast<uint64_t>(o.width * o.height));
  EXPECT_EQ(stats.shadowRays, static_cast<uint64_t>(o.width * o.height));
}

TEST(RenderDirect, PointLightOnPlaneIsRhoIcosOverPiD2) {
  Light light;
  light.type = LightType::kPoint;
  light.position = {0.3f, 0.4f, 1.1f};
  light.intensity = Rgb{2.0f, 1.0f, 0.5f};
  ExpectMatches(PlaneScene(), light, 1e-4);
}

TEST(RenderDirect, TiltedCosineSpotOnPlane) {
  Light light;
  light.type = LightType::kSpot;
  light.position = {-0.2f, 0.5f, 1.2f};
  light.direction = Normalize(Vec3{0.3f, -0.2f, -1.0f});
  light.intensity = Rgb{3.0f, 2.0f, 1.0f};
  ExpectMatches(PlaneScene(), light, 1e-4);
}

TEST(RenderDirect, BackFaceIsLitTheSame) {
  // The same plane wound the other way: two-sided lighting gives the same picture.
  Light light;
  light.position = {0.3f, 0.4f, 1.1f};
  light.intensity = Rgb{2.0f, 1.0f, 0.5f};
  ExpectMatches(PlaneScene(/*flip=*/true), light, 1e-4);
}

TEST(RenderDirect, LargeBlockerZeroesDirectLightExactly) {
  // A blocker above the camera, between the plane and the light, covers every shadow ray.
  Scene scene = PlaneScene();
  AddSquare(scene, 0, 0, 2.0f, 40, 0);
  Light light;
  light.position = {0.3f, 0.4f, 3.0f};
  light.intensity = Rgb{5.0f};
  const RayTracer tracer(scene);
  const Renderer renderer(tracer);
  RenderOptions o;
  o.width = 40;
  o.height = 30;
  const Light lights[] = {light};
  const Image image = renderer.Render(scene.camera, lights, o);
  for (const Rgb& p : image.pixels) {
    ASSERT_EQ(p.r, 0.0f);
    ASSERT_EQ(p.g, 0.0f);
    ASSERT_EQ(p.b, 0.0f);
  }
  // Without shadow rays the same pixels are lit, so the zero above is the blocker's doing.
  o.shadows = false;
  const Image unshadowed = renderer.Render(scene.camera, lights, o);
  for (const Rgb& p : unshadowed.pixels) ASSERT_GT(p.r, 0.0f);
}

TEST(RenderDirect, SmallBlockerCastsTheAnalyticShadow) {
  // A small square at height zb between the light and the plane; the camera looks from below
  // it. A plane point is in shadow iff its segment to the light crosses the square.
  Scene scene = PlaneScene();
  const float zb = 0.5f, half = 0.25f, cx = 0.2f, cy = 0.3f;
  AddSquare(scene, cx, cy, zb, half, 0);
  scene.camera.position = {0.4f, -0.5f, 0.45f};
  scene.camera.target = {0.2f, 0.3f, 0};
  Light light;
  light.position = {0.25f, 0.35f, 1.5f};
  light.intensity = Rgb{2.0f};
  const RayTracer tracer(scene);
  const Renderer renderer(tracer);
  RenderOptions o;
  o.width = 96;
  o.height = 72;
  const Light lights[] = {light};
  const Image image = renderer.Render(scene.camera, lights, o);
  int shadowed = 0, lit = 0;
  for (int j = 0; j < o.height; ++j)
    for (int i = 0; i < o.width; ++i) {
      const auto x = PlaneHit(scene.camera, o.width, o.height, i, j);
      ASSERT_TRUE(x.has_value());
      // Where the segment to the light crosses z = zb.
      const V l = ToV(light.position);
      const double s = (zb - x->z) / (l.z - x->z);
      const V q = *x + (l - *x) * s;
      const double m = std::max(std::abs(q.x - cx), std::abs(q.y - cy));
      if (std::abs(m - half) < 0.01) continue;  // too close to the shadow's edge to call
      const Rgb got = image.At(i, j);
      if (m < half) {
        ASSERT_EQ(got.r, 0.0f) << i << "," << j;
        ++shadowed;
      } else {
        const V e = ExpectedDirect(light, *x, scene.materials[0].albedo);
        ASSERT_NEAR(got.r / e.x, 1.0, 1e-4) << i << "," << j;
        ++lit;
      }
    }
  EXPECT_GT(shadowed, 100);
  EXPECT_GT(lit, 100);
}

TEST(RenderDirect, SpecularMatchesNormalisedPhong) {
  Scene scene = PlaneScene();
  scene.materials[0].specular = Rgb{0.3f};
  scene.materials[0].shininess = 20;
  Light light;
  light.position = {0.1f, 0.3f, 1.0f};
  light.intensity = Rgb{1.0f};
  const RayTracer tracer(scene);
  const Renderer renderer(tracer);
  RenderOptions o;
  o.width = 48;
  o.height = 36;
  const Light lights[] = {light};
  const Image image = renderer.Render(scene.camera, lights, o);
  const Material& mat = scene.materials[0];
  double peak = 0;
  for (int j = 0; j < o.height; ++j)
    for (int i = 0; i < o.width; ++i) {
      const V x = *PlaneHit(scene.camera, o.width, o.height, i, j);
      const V toL = ToV(light.position) - x;
      const double d2 = Dot(toL, toL);
      const V wi = toL * (1 / std::sqrt(d2));
      const V v = Unit(ToV(scene.camera.position) - x);
      const V r = V{-wi.x, -wi.y, wi.z};  // mirror about +z
      const double e = light.intensity.r * wi.z / d2;
      const double spec = mat.specular.r * (mat.shininess + 2) / (2 * kPiD) *
                          std::pow(std::max(0.0, Dot(r, v)), mat.shininess);
      const double want = (mat.albedo.r / kPiD + spec) * e;
      peak = std::max(peak, spec / (mat.albedo.r / kPiD));
      ASSERT_NEAR(image.At(i, j).r / want, 1.0, 2e-4) << i << "," << j;
    }
  EXPECT_GT(peak, 1.0);  // the highlight is in view and dominates somewhere
}

TEST(RenderDirect, SmoothNormalsAreSceneShadingNormals) {
  // A plane whose vertex normals lean in different directions: each pixel's expected radiance
  // uses Scene::ShadingNormal at the hit that a single-ray query reports for that pixel.
  Scene scene = PlaneScene();
  scene.normals = {Normalize(Vec3{0.3f, 0, 1}), Normalize(Vec3{0, 0.4f, 1}),
                   Normalize(Vec3{-0.2f, -0.3f, 1}), Normalize(Vec3{0.1f, -0.5f, 1})};
  Light light;
  light.position = {0.3f, 0.4f, 1.1f};
  light.intensity = Rgb{2.0f};
  const RayTracer tracer(scene);
  const Renderer renderer(tracer);
  RenderOptions o;
  o.width = 48;
  o.height = 36;
  const Light lights[] = {light};
  const Image image = renderer.Render(scene.camera, lights, o);
  for (int j = 0; j < o.height; ++j)
    for (int i = 0; i < o.width; ++i) {
      const V d =
          CameraDir(scene.camera, o.width, o.height, (i + 0.5) / o.width, (j + 0.5) / o.height);
      RayHit rh;
      rh.ray.org = scene.camera.position;
      rh.ray.dir = Vec3{static_cast<float>(d.x), static_cast<float>(d.y), static_cast<float>(d.z)};
      tracer.Intersect(rh);
      ASSERT_NE(rh.hit.triangle, kNoHit);
      const V x = ToV(rh.ray.org) + ToV(rh.ray.dir) * rh.ray.tfar;
      const V n = ToV(scene.ShadingNormal(rh.hit.triangle, rh.hit.u, rh.hit.v));
      const V toL = ToV(light.position) - x;
      const double d2 = Dot(toL, toL);
      const double cosTheta = Dot(n, toL) / std::sqrt(d2);
      const double want = scene.materials[0].albedo.r / kPiD * light.intensity.r * cosTheta / d2;
      ASSERT_GT(want, 0);
      ASSERT_NEAR(image.At(i, j).r / want, 1.0, 1e-4) << i << "," << j;
    }
}

TEST(RenderDirect, SpotCutoffIsAHardEdge) {
  Light light;
  light.type = LightType::kSpot;
  light.position = {0.1f, 0.2f, 1.0f};
  light.direction = {0, 0, -1};
  light.intensity = Rgb{3.0f};
  light.cosCutoff = std::cos(25 * kPi / 180);
  const Scene scene = PlaneScene();
  const RayTracer tracer(scene);
  const Renderer renderer(tracer);
  RenderOptions o;
  o.width = 64;
  o.height = 48;
  const Light lights[] = {light};
  const Image image = renderer.Render(scene.camera, lights, o);
  int inside = 0, outside = 0;
  for (int j = 0; j < o.height; ++j)
    for (int i = 0; i < o.width; ++i) {
      const V x = *PlaneHit(scene.camera, o.width, o.height, i, j);
      const V w = Unit(x - ToV(light.position));
      const double c = -w.z;
      if (std::abs(c - light.cosCutoff) < 1e-3) continue;  // on the edge
      if (c < light.cosCutoff) {
        ASSERT_EQ(image.At(i, j).r, 0.0f) << i << "," << j;
        ++outside;
      } else {
        ASSERT_NEAR(image.At(i, j).r / ExpectedDirect(light, x, scene.materials[0].albedo).x, 1.0,
                    1e-4);
        ++inside;
      }
    }
  EXPECT_GT(inside, 100);
  EXPECT_GT(outside, 100);
}

/// A constant indirect irradiance, W/m^2.
class ConstantIndirect : public IndirectLight {
 public:
  explicit ConstantIndirect(Rgb e) : e_(e) {}
  Rgb Irradiance(Vec3, Vec3 n) const override { return n.z > 0.99f ? e_ : Rgb{-1e9f}; }

 private:
  Rgb e_;
};

TEST(RenderDirect, IndirectPlugAddsRhoEOverPi) {
  const Scene scene = PlaneScene(/*flip=*/true);  // the plug sees the viewer-facing normal
  Light light;
  light.position = {0.3f, 0.4f, 1.1f};
  const RayTracer tracer(scene);
  const Renderer renderer(tracer);
  const ConstantIndirect indirect(Rgb{1.0f, 2.0f, 3.0f});
  RenderOptions o;
  o.width = 32;
  o.height = 24;
  const Light lights[] = {light};
  o.terms = LightingTerms::kIndirectOnly;
  const Image ind = renderer.Render(scene.camera, lights, o, &indirect);
  o.terms = LightingTerms::kDirectOnly;
  const Image dir = renderer.Render(scene.camera, lights, o, &indirect);
  o.terms = LightingTerms::kAll;
  const Image all = renderer.Render(scene.camera, lights, o, &indirect);
  const Rgb rho = scene.materials[0].albedo;
  for (size_t k = 0; k < ind.pixels.size(); ++k)
    for (int c = 0; c < 3; ++c) {
      ASSERT_NEAR(ind.pixels[k][c], rho[c] * (c + 1) / kPiD, 1e-6);
      ASSERT_NEAR(all.pixels[k][c], dir.pixels[k][c] + ind.pixels[k][c], 1e-6);
    }
}

TEST(RenderDirect, EmissionIsSeenDirectly) {
  Scene scene = PlaneScene();
  scene.materials[0].emission = Rgb{0.25f, 0.5f, 1.0f};
  const RayTracer tracer(scene);
  const Renderer renderer(tracer);
  RenderOptions o;
  o.width = 16;
  o.height = 16;
  const Image image = renderer.Render(scene.camera, {}, o);
  for (const Rgb& p : image.pixels) EXPECT_EQ(p, (Rgb{0.25f, 0.5f, 1.0f}));
}

TEST(RenderDirect, SupersamplingIsStratifiedAndDeterministic) {
  // An emitting half-plane seen face-on: its edge crosses pixel column 10 at 30% of its width.
  // Columns 0-9 are covered, 11+ are not; in column 10, 16 samples in 4 x 4 strata put 4 samples
  // in the covered first stratum column, 0-4 (each with probability 0.2) in the second and
  // none in the others, so every pixel there is 4/16..8/16 of the emission, 0.3 on average.
  Scene scene;
  Material m;
  m.albedo = Rgb{0.0f};
  m.emission = Rgb{1.0f};
  scene.materials.push_back(m);
  const int w = 32, h = 24;
  const float aspect = static_cast<float>(w) / h;
  const float edge = (2 * 10.3f / w - 1) * aspect;  // world x of the edge, camera at z = 1
  scene.positions = {{-10, -10, 0}, {edge, -10, 0}, {edge, 10, 0}, {-10, 10, 0}};
  scene.triangles = {{{0, 1, 2}, 0}, {{0, 2, 3}, 0}};
  scene.camera.position = {0, 0, 1};
  scene.camera.target = {0, 0, 0};
  scene.camera.fovYDeg = 90;
  const RayTracer tracer(scene);
  const Renderer renderer(tracer);
  RenderOptions o;
  o.width = w;
  o.height = h;
  o.spp = 16;
  const Image a = renderer.Render(scene.camera, {}, o);
  double mean = 0;
  for (int j = 0; j < h; ++j) {
    for (int i = 0; i < w; ++i) {
      const float v = a.At(i, j).r;
      if (i < 10) {
        ASSERT_NEAR(v, 1.0f, 1e-6f) << i << "," << j;
      } else if (i > 10) {
        ASSERT_EQ(v, 0.0f) << i << "," << j;
      }
    }
    const float v = a.At(10, j).r;
    EXPECT_GE(v, 4 / 16.0f - 1e-6f) << j;
    EXPECT_LE(v, 8 / 16.0f + 1e-6f) << j;
    mean += v / h;
  }
  // 24 rows x 4 Bernoulli(0.2) samples / 16: the standard deviation of the mean is 0.005.
  EXPECT_NEAR(mean, 0.3, 0.02);
  EXPECT_EQ(renderer.Render(scene.camera, {}, o).pixels, a.pixels);  // repeatable
  o.seed = 7;
  EXPECT_NE(renderer.Render(scene.camera, {}, o).pixels, a.pixels);  // the seed matters
  o.spp = 1;  // the pixel centre: column 10's centre is outside
  const Image c = renderer.Render(scene.camera, {}, o);
  EXPECT_EQ(c.At(10, 5).r, 0.0f);
  EXPECT_EQ(c.At(9, 5).r, 1.0f);
}

TEST(RenderDirect, TilesOfEightAndImageEdgesCoverEveryPixel) {
  const Scene scene = PlaneScene();
  const Light lights[] = {Light{LightType::kPoint, {0.3f, 0.4f, 1.1f}}};
  const RayTracer tracer(scene);
  const Renderer renderer(tracer);
  RenderOptions o;
  o.width = 37;  // not a multiple of the tile or packet size
  o.height = 23;
  const Image a = renderer.Render(scene.camera, lights, o);
  o.tileSize = 8;
  const Image b = renderer.Render(scene.camera, lights, o);
  EXPECT_EQ(a.pixels, b.pixels);
  for (const Rgb& p : a.pixels) EXPECT_GT(p.r, 0);
}

TEST(RenderDirect, CaptureHoldsTheTracedRays) {
  const Scene scene = PlaneScene();
  const Light lights[] = {Light{LightType::kPoint, {0.3f, 0.4f, 1.1f}}};
  const RayTracer tracer(scene);
  const Renderer renderer(tracer);
  RenderOptions o;
  o.width = 40;
  o.height = 20;
  const RayCapture capture = renderer.CaptureRays(scene.camera, lights, o);
  EXPECT_EQ(capture.primary.RayCount(), 800u);
  EXPECT_EQ(capture.shadow.RayCount(), 800u);
  EXPECT_EQ(capture.primary.rays.size(), capture.primary.valid.size());
}

// PrimaryHits: frames that change only the lights read the camera rays' hits of the frame
// before; the images are those of a render without it, bit for bit, whatever else changes.
TEST(RenderDirect, KeptPrimaryHitsGiveTheSameImages) {
  const Scene scene = LoadScene("cornell");
  const RayTracer tracer(scene);
  const Renderer renderer(tracer);
  const ConstantIndirect indirect(Rgb{0.5f, 0.25f, 0.125f});
  RenderOptions o;
  o.width = 45;  // not a multiple of the tile size
  o.height = 30;
  o.background = Rgb{0.1f, 0.2f, 0.3f};
  Camera back = scene.camera;  // pulled back out of the open box: some rays miss
  back.position = back.position + (back.position - back.target) * 1.5f;
  PrimaryHits hits;
  Image image;
  int reused = 0;
  for (int frame = 0; frame < 14; ++frame) {
    std::vector<Light> lights = scene.lights;
    for (Light& l : lights) l.position = l.position + Vec3(0.02f * frame, -0.01f * frame, 0);
    const Camera& camera = frame >= 8 && frame < 11 ? back : scene.camera;
    o.spp = frame >= 4 && frame < 6 ? 4 : 1;
    o.tileSize = frame == 6 ? 8 : 16;
    o.terms = frame == 3 ? LightingTerms::kIndirectOnly : LightingTerms::kAll;
    RenderStats stats;
    renderer.RenderInto(image, camera, lights, o, &indirect, &stats, &hits);
    const Image fresh = renderer.Render(camera, lights, o, &indirect);
    ASSERT_EQ(image.pixels, fresh.pixels) << "frame " << frame;
    // The view changed at frames 0, 4, 6, 7 (the tile size back), 8 and 11; the hits are kept
    // in the frame after (the view repeats) and read from the one after that on.
    const bool read = frame == 2 || frame == 3 || frame == 10 || frame == 13;
    EXPECT_EQ(stats.primaryRays == 0, read) << "frame " << frame;
    reused += read;
  }
  EXPECT_EQ(reused, 4);
  EXPECT_GT(hits.bytes(), 0u);
  // Another renderer of the same scene does not read this one's hits; a view too large for
  // maxBytes is rendered without keeping anything.
  const Renderer other(tracer);
  RenderStats stats;
  other.RenderInto(image, scene.camera, scene.lights, o, &indirect, &stats, &hits);
  EXPECT_GT(stats.primaryRays, 0u);
  PrimaryHits tiny(1024);
  for (int k = 0; k < 3; ++k) {
    renderer.RenderInto(image, scene.camera, scene.lights, o, &indirect, &stats, &tiny);
    EXPECT_GT(stats.primaryRays, 0u);
    EXPECT_EQ(tiny.bytes(), 0u);
  }
  EXPECT_EQ(image.pixels, renderer.Render(scene.camera, scene.lights, o, &indirect).pixels);
}

// count points on the scene's triangles, by area (Shepard radius: about the spacing).
std::vector<SurfacePoint> PointsOnSurfaces(const Scene& scene, int count, Rng& rng) {
  double total = 0;
  std::vector<double> cdf;
  for (uint32_t t = 0; t < scene.triangles.size(); ++t)
    cdf.push_back(total += scene.TriangleArea(t));
  std::vector<SurfacePoint> points(count);
  for (SurfacePoint& s : points) {
    const double u = rng.NextFloat() * total;
    const auto t = static_cast<uint32_t>(std::lower_bound(cdf.begin(), cdf.end(), u) - cdf.begin());
    const Triangle& tri = scene.triangles[std::min<size_t>(t, scene.triangles.size() - 1)];
    float a = rng.NextFloat(), b = rng.NextFloat();
    if (a + b > 1) a = 1 - a, b = 1 - b;
    s.position = scene.positions[tri.v[0]] * (1 - a - b) + scene.positions[tri.v[1]] * a +
                 scene.positions[tri.v[2]] * b;
    s.normal = scene.GeometricNormal(t);
    s.radius = static_cast<float>(std::sqrt(total / count));
  }
  return points;
}

// The cornell box with its tracer and renderer, and two point sets on it (count and otherCount
// points by area, drawn in that order from rng), for the tests of the planned lookups.
struct CornellWithPoints {
  CornellWithPoints(uint64_t seed, int count, int otherCount)
      : scene(LoadScene("cornell")),
        tracer(scene),
        renderer(tracer),
        rng(seed),
        points(PointsOnSurfaces(scene, count, rng)),
        others(PointsOnSurfaces(scene, otherCount, rng)),
        set(points),
        otherSet(others) {}
  const Scene scene;
  const RayTracer tracer;
  const Renderer renderer;
  Rng rng;
  const std::vector<SurfacePoint> points, others;
  const PointSet set, otherSet;
};

// The largest difference between an image and a fresh render's, relative to max(1, the fresh
// value).
float DifferenceFrom(const Image& image, const Image& fresh) {
  float worst = image.pixels.size() == fresh.pixels.size() ? 0.0f : kInfinity;
  for (size_t k = 0; k < image.pixels.size() && k < fresh.pixels.size(); ++k)
    for (int c = 0; c < 3; ++c)
      worst = std::max(worst, std::abs(image.pixels[k][c] - fresh.pixels[k][c]) /
                                  std::max(1.0f, fresh.pixels[k][c]));
  return worst;
}

// The same for a frame rendered with kept hits, against a fresh render of it.
float DifferenceFromFresh(const Renderer& renderer, const Scene& scene, const RenderOptions& o,
                          const IndirectLight& light, const Image& image) {
  return DifferenceFrom(image, renderer.Render(scene.camera, scene.lights, o, &light));
}

// With kept hits, a point-set light's lookups are planned once per view (weights of the
// points' values) and the plan is evaluated with each frame's values: the images are a fresh
// render's to rounding, for both lookups, new values every frame, and another point set.
TEST(RenderDirect, PlannedLookupsFollowTheValues) {
  CornellWithPoints f(11, 3000, 2000);
  RenderOptions o;
  o.width = 48;
  o.height = 32;
  for (const Lookup lookup : {Lookup::kInterpolate, Lookup::kNearest}) {
    PrimaryHits hits;
    Image image;
    std::vector<Rgb> values(f.points.size()), otherValues(f.others.size());
    for (int frame = 0; frame < 6; ++frame) {
      for (Rgb& v : values) v = {f.rng.NextFloat(), f.rng.NextFloat(), f.rng.NextFloat()};
      for (Rgb& v : otherValues) v = {f.rng.NextFloat(), f.rng.NextFloat(), f.rng.NextFloat()};
      const bool other = frame == 3;  // another point set in the middle
      const PointSetLight light(other ? f.otherSet : f.set, other ? otherValues : values, lookup);
      o.terms = LightingTerms::kIndirectOnly;
      RenderStats stats;
      f.renderer.RenderInto(image, f.scene.camera, f.scene.lights, o, &light, &stats, &hits);
      EXPECT_EQ(stats.primaryRays == 0, frame > 1) << frame;
      const Image fresh = f.renderer.Render(f.scene.camera, f.scene.lights, o, &light);
      EXPECT_LE(DifferenceFrom(image, fresh), 1e-5f) << frame;
      double sum = 0;
      for (const Rgb& p : fresh.pixels) sum += p.r + p.g + p.b;
      EXPECT_GT(sum, 0) << frame;
    }
  }
}

// The plans count against PrimaryHits' maxBytes with the hits: with room for about half of
// them, the tiles whose plan does not fit make their lookups every frame, the images are a
// fresh render's to rounding, and the memory held stays within maxBytes, also when another
// light's plans replace them.
TEST(RenderDirect, PlansBeyondMaxBytesAreNotKept) {
  CornellWithPoints f(5, 2000, 2000);
  std::vector<Rgb> values(f.points.size());
  RenderOptions o;
  o.width = 48;
  o.height = 32;
  o.terms = LightingTerms::kIndirectOnly;
  // From frame `other` on, another point set (a light of another plan source: planned anew).
  auto frames = [&](PrimaryHits& hits, int count, int other, std::vector<size_t>* bytes) {
    Image image;
    for (int frame = 0; frame < count; ++frame) {
      for (Rgb& v : values) v = {f.rng.NextFloat(), f.rng.NextFloat(), f.rng.NextFloat()};
      const PointSetLight light(frame < other ? f.set : f.otherSet, values, Lookup::kInterpolate);
      f.renderer.RenderInto(image, f.scene.camera, f.scene.lights, o, &light, nullptr, &hits);
      EXPECT_LE(DifferenceFromFresh(f.renderer, f.scene, o, light, image), 1e-5f) << frame;
      if (bytes) bytes->push_back(hits.bytes());
    }
  };
  // Frame 0 keeps nothing (a new view), frame 1 the hits, frame 2 makes the plans (all of them:
  // one plan frame).
  PrimaryHits probe(size_t{512} << 20, 1);
  std::vector<size_t> bytes;
  frames(probe, 3, 3, &bytes);
  const size_t hitsOnly = bytes[1], withPlans = bytes[2];
  ASSERT_GT(withPlans, hitsOnly + 1000);
  const size_t limit = hitsOnly + (withPlans - hitsOnly) / 2;
  PrimaryHits capped(limit, 1);
  bytes.clear();
  frames(capped, 7, 4, &bytes);
  for (const size_t b : bytes) EXPECT_LE(b, limit);
  EXPECT_GT(bytes[3], hitsOnly);  // some plans kept
  // Planned anew for the other set, in the same memory: about as many plans kept.
  EXPECT_GT(bytes[6] - hitsOnly, (bytes[3] - hitsOnly) * 4 / 5);
}

// The plans of a view are made over PrimaryHits' planFrames renders, a share of the tiles in
// each: the plans' memory grows from frame to frame until it holds all of them (as many bytes
// as when they are all made at once), and every image is a fresh render's to rounding.
TEST(RenderDirect, PlansAreSpreadOverFrames) {
  const Scene scene = LoadScene("cornell");
  const RayTracer tracer(scene);
  const Renderer renderer(tracer);
  Rng rng(7);
  const std::vector<SurfacePoint> points = PointsOnSurfaces(scene, 2000, rng);
  const PointSet set(points);
  std::vector<Rgb> values(points.size());
  RenderOptions o;
  o.width = 64;
  o.height = 48;  // 8 x 6 tiles of 8 pixels
  o.tileSize = 8;
  o.terms = LightingTerms::kIndirectOnly;
  auto frames = [&](PrimaryHits& hits, int count) {
    std::vector<size_t> bytes;
    Image image;
    for (int frame = 0; frame < count; ++frame) {
      for (Rgb& v : values) v = {rng.NextFloat(), rng.NextFloat(), rng.NextFloat()};
      const PointSetLight light(set, values, Lookup::kInterpolate);
      renderer.RenderInto(image, scene.camera, scene.lights, o, &light, nullptr, &hits);
      EXPECT_LE(DifferenceFromFresh(renderer, scene, o, light, image), 1e-5f) << frame;
      bytes.push_back(hits.bytes());
    }
    return bytes;
  };
  PrimaryHits once(size_t{512} << 20, 1), spread(size_t{512} << 20, 4);
  const std::vector<size_t> all = frames(once, 4), some = frames(spread, 8);
  const size_t hitsOnly = all[1], planned = all[2];
  ASSERT_GT(planned, hitsOnly + 1000);
  EXPECT_EQ(all[3], planned);
  EXPECT_EQ(some[1], hitsOnly);
  // Frames 2-5 plan 12 of the 48 tiles each (which ones depends on the threads' order; every
  // tile sees the box, so every plan adds bytes), and the last of them completes the plans.
  for (int f = 2; f <= 5; ++f) EXPECT_GT(some[f], some[f - 1]) << f;
  EXPECT_LT(some[4], planned);
  for (int f = 5; f < 8; ++f) EXPECT_EQ(some[f], planned) << f;
}

// Bad options are an Error, and so are lights and cameras the library cannot trace (for the
// renderer too, not only for the scene loader): a light at 1e30 m and a NaN field of view
// aborted in Embree's traversal.
TEST(RenderDirect, BadOptionsLightsAndCamerasThrow) {
  const Scene scene = PlaneScene();
  const RayTracer tracer(scene);
  const Renderer renderer(tracer);
  RenderOptions o;
  o.width = 0;
  EXPECT_THROW((void)renderer.Render(scene.camera, {}, o), Error);
  o.width = 16385;
  EXPECT_THROW((void)renderer.Render(scene.camera, {}, o), Error);
  o.width = 16;
  o.spp = 0;
  EXPECT_THROW((void)renderer.Render(scene.camera, {}, o), Error);
  o.spp = 1;
  o.tileSize = 12;
  EXPECT_THROW((void)renderer.Render(scene.camera, {}, o), Error);
  o.tileSize = RenderOptions{}.tileSize;
  o.height = 16;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  Light good;
  good.position = {0.2f, 0.3f, 1.0f};
  Light l = good;
  EXPECT_NO_THROW((void)renderer.Render(scene.camera, {&l, 1}, o));
  l.position.x = 1e30f;
  EXPECT_THROW((void)renderer.Render(scene.camera, {&l, 1}, o), Error);
  l = good;
  l.intensity = Rgb{1e38f};
  EXPECT_THROW((void)renderer.Render(scene.camera, {&l, 1}, o), Error);
  l = good;
  l.position.y = nan;
  EXPECT_THROW((void)renderer.Render(scene.camera, {&l, 1}, o), Error);

  for (float fov : {nan, 0.0f, 180.0f, -10.0f, std::numeric_limits<float>::infinity()}) {
    Camera c = scene.camera;
    c.fovYDeg = fov;
    EXPECT_THROW((void)renderer.Render(c, {}, o), Error) << fov;
  }
  Camera c = scene.camera;
  c.position.y = nan;
  EXPECT_THROW((void)renderer.Render(c, {}, o), Error);
  c = scene.camera;
  c.target = c.position;
  EXPECT_THROW((void)renderer.Render(c, {}, o), Error);
  c = scene.camera;
  c.up = c.target - c.position;
  EXPECT_THROW((void)renderer.Render(c, {}, o), Error);
}

}  // namespace
}  // namespace lcgi
