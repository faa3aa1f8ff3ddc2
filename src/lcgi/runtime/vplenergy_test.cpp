// VPL energy: conservation in closed scenes, escaping power in open ones (checked by Monte
// Carlo light sampling), and the exact one-bounce irradiance inside a sphere (DESIGN.md).
#include "lcgi/runtime/vplenergy.h"

#include <gtest/gtest.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/partitioner.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <map>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "lcgi/util/rng.h"
#include "lcgi/util/sampling.h"

namespace lcgi {
namespace {

// A subdivided icosahedron of radius R whose triangles face inwards (normals towards the centre).
Scene IcoSphere(float radius, int levels) {
  const float t = (1 + std::sqrt(5.0f)) / 2;
  std::vector<Vec3> p = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                         {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  for (Vec3& v : p) v = Normalize(v);
  std::vector<std::array<uint32_t, 3>> faces = {
      {0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
      {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
      {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> mid;
    auto midpoint = [&](uint32_t a, uint32_t b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      p.push_back(Normalize(p[a] + p[b]));
      return mid[key] = static_cast<uint32_t>(p.size() - 1);
    };
    std::vector<std::array<uint32_t, 3>> next;
    for (const auto& f : faces) {
      const uint32_t a = midpoint(f[0], f[1]), b = midpoint(f[1], f[2]), c = midpoint(f[2], f[0]);
      next.push_back({f[0], a, c});
      next.push_back({f[1], b, a});
      next.push_back({f[2], c, b});
      next.push_back({a, b, c});
    }
    faces = std::move(next);
  }
  Scene s;
  s.name = "icosphere";
  for (const Vec3& v : p) s.positions.push_back(v * radius);
  s.materials.push_back(Material{});
  for (const auto& f : faces) {
    Triangle tri;
    tri.v[0] = f[0], tri.v[1] = f[1], tri.v[2] = f[2];
    s.triangles.push_back(tri);
    const uint32_t k = static_cast<uint32_t>(s.triangles.size() - 1);
    const Vec3 c = (p[f[0]] + p[f[1]] + p[f[2]]) / 3;
    if (Dot(s.GeometricNormal(k), c) > 0) std::swap(s.triangles[k].v[1], s.triangles[k].v[2]);
  }
  return s;
}

// One VPL at the centroid of every triangle, with the triangle's normal.
std::vector<Vpl> CentroidVpls(const Scene& s, Rgb albedo) {
  std::vector<Vpl> vpls;
  for (uint32_t t = 0; t < s.triangles.size(); ++t) {
    const Triangle& tri = s.triangles[t];
    Vpl v;
    v.position = (s.positions[tri.v[0]] + s.positions[tri.v[1]] + s.positions[tri.v[2]]) / 3;
    v.normal = s.GeometricNormal(t);
    v.albedo = albedo;
    vpls.push_back(v);
  }
  return vpls;
}

// Random VPLs on the triangles (uniform by triangle, uniform barycentrics).
std::vector<Vpl> RandomVpls(const Scene& s, int count, uint64_t seed) {
  Rng rng(seed);
  std::vector<Vpl> vpls;
  for (int i = 0; i < count; ++i) {
    const uint32_t t = rng.NextBelow(static_cast<uint32_t>(s.triangles.size()));
    float u = rng.NextFloat(), v = rng.NextFloat();
    if (u + v > 1) u = 1 - u, v = 1 - v;
    const Triangle& tri = s.triangles[t];
    Vpl vpl;
    vpl.position =
        s.positions[tri.v[0]] * (1 - u - v) + s.positions[tri.v[1]] * u + s.positions[tri.v[2]] * v;
    vpl.normal = s.GeometricNormal(t);
    vpl.albedo = Rgb(0.5f);
    vpls.push_back(vpl);
  }
  return vpls;
}

void AddQuad(Scene& s, Vec3 a, Vec3 b, Vec3 c, Vec3 d) {
  const auto base = static_cast<uint32_t>(s.positions.size());
  for (Vec3 v : {a, b, c, d}) s.positions.push_back(v);
  Triangle t1, t2;
  t1.v[0] = base, t1.v[1] = base + 1, t1.v[2] = base + 2;
  t2.v[0] = base, t2.v[1] = base + 2, t2.v[2] = base + 3;
  s.triangles.push_back(t1);
  s.triangles.push_back(t2);
}

// An open scene: a 2 x 2 floor (y = 0), a 2 x 1.5 back wall (z = -1) and a small 0.4 x 0.4
// horizontal blocker at y = 0.3 (two-sided).
struct OpenScene {
  Scene scene;
  std::vector<Vpl> vpls;
  OpenScene() {
    scene.name = "open";
    scene.materials.push_back(Material{});
    AddQuad(scene, {-1, 0, -1}, {-1, 0, 1}, {1, 0, 1}, {1, 0, -1});
    AddQuad(scene, {-1, 0, -1}, {1, 0, -1}, {1, 1.5f, -1}, {-1, 1.5f, -1});
    AddQuad(scene, {0, 0.3f, -0.2f}, {0, 0.3f, 0.2f}, {0.4f, 0.3f, 0.2f}, {0.4f, 0.3f, -0.2f});
    Rng rng(99);
    auto add = [&](Vec3 origin, Vec3 e1, Vec3 e2, Vec3 n, int count) {
      for (int i = 0; i < count; ++i) {
        Vpl v;
        v.position = origin + e1 * rng.NextFloat() + e2 * rng.NextFloat();
        v.normal = n;
        v.albedo = Rgb(0.6f, 0.5f, 0.4f);
        vpls.push_back(v);
      }
    };
    add({-1, 0, -1}, {2, 0, 0}, {0, 0, 2}, {0, 1, 0}, 2400);
    add({-1, 0, -1}, {2, 0, 0}, {0, 1.5f, 0}, {0, 0, 1}, 1800);
    add({0, 0.3f, -0.2f}, {0.4f, 0, 0}, {0, 0, 0.4f}, {0, 1, 0}, 80);   // blocker top
    add({0, 0.3f, -0.2f}, {0.4f, 0, 0}, {0, 0, 0.4f}, {0, -1, 0}, 80);  // blocker bottom
  }
};

double Sum(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s;
}

Light PointLight(Vec3 p, Rgb intensity = Rgb(1.0f)) {
  Light l;
  l.type = LightType::kPoint;
  l.position = p;
  l.intensity = intensity;
  return l;
}

Light SpotLight(Vec3 p, Vec3 axis, Rgb intensity = Rgb(1.0f), float cosCutoff = -1) {
  Light l;
  l.type = LightType::kSpot;
  l.position = p;
  l.direction = Normalize(axis);
  l.intensity = intensity;
  l.cosCutoff = cosCutoff;
  return l;
}

// Independent Monte Carlo estimate of the fraction of a light's power that hits geometry
// (random directions from the light distributed like its emission).
double HitFraction(const RayTracer& tracer, const Light& light, int samples) {
  const Frame frame = Frame::FromZ(light.direction);
  const double c = std::max(0.0f, light.cosCutoff);
  const double rc = std::sqrt(1 - c * c);
  std::vector<uint8_t> hit(samples);
  // Blocks of exactly 1024 (simple partitioner): each block's random stream is deterministic.
  tbb::parallel_for(
      tbb::blocked_range<int>(0, samples, 1024),
      [&](const auto& r) {
        Rng rng(12345, static_cast<uint64_t>(r.begin()));
        std::vector<Ray> rays;
        for (int j = r.begin(); j < r.end(); ++j) {
          Vec3 dir;
          if (light.type == LightType::kPoint) {
            dir = UniformSphere(rng);
          } else {
            // Cosine-weighted directions in the cone: uniform in the disc of radius rc, lifted.
            const float rad = static_cast<float>(rc) * std::sqrt(rng.NextFloat());
            const float phi = 2 * kPi * rng.NextFloat();
            const float x = rad * std::cos(phi), y = rad * std::sin(phi);
            dir = frame.ToWorld({x, y, std::sqrt(std::max(0.0f, 1 - x * x - y * y))});
          }
          Ray ray;
          ray.org = light.position;
          ray.dir = dir;
          rays.push_back(ray);
        }
        tracer.OccludedStream(rays);
        for (size_t k = 0; k < rays.size(); ++k) hit[r.begin() + k] = rays[k].tfar < 0;
      },
      tbb::simple_partitioner());
  double n = 0;
  for (uint8_t h : hit) n += h;
  return n / samples;
}

// Brute-force one-bounce irradiance E_ind(x_j) = sum_i I_i cos+phi cos+theta / d^2 at every
// VPL position (a convex interior: every facing pair is mutually visible).
std::vector<double> IndirectAtVpls(std::span<const Vpl> vpls, std::span<const Rgb> intensity) {
  std::vector<double> e(vpls.size(), 0.0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, vpls.size(), 64), [&](const auto& r) {
    for (size_t j = r.begin(); j < r.end(); ++j) {
      double sum = 0;
      const Vec3 x = vpls[j].position, n = vpls[j].normal;
      for (size_t i = 0; i < vpls.size(); ++i) {
        if (i == j) continue;
        const Vec3 d = vpls[i].position - x;
        const float d2 = LengthSquared(d);
        const float cosTheta = Dot(n, d), cosPhi = -Dot(vpls[i].normal, d);
        if (cosTheta <= 0 || cosPhi <= 0) continue;
        sum += intensity[i].g * cosTheta * cosPhi / (d2 * d2);
      }
      e[j] = sum;
    }
  });
  return e;
}

TEST(VplEnergy, ClosedSphereConservesPower) {
  const Scene s = IcoSphere(2, 4);
  const RayTracer tracer(s);
  const std::vector<Vpl> vpls = CentroidVpls(s, Rgb(0.7f));
  // Both cell algorithms: the default is now clipping; the kQhull pass keeps the original check.
  for (const VoronoiAlgorithm method : {VoronoiAlgorithm::kQhull, VoronoiAlgorithm::kClipping})
    for (const Light& light :
         {PointLight({0.6f, 0.4f, -0.8f}), PointLight({0, 0, 0}),
          SpotLight({0.6f, 0.4f, -0.8f}, {1, -1, 0.5f}), SpotLight({-1.2f, 1, 0.7f}, {1, 0, 0}),
          SpotLight({0, 0, 0}, {0, 1, 0}, Rgb(1.0f), 0.5f)}) {
      double escaped = -1;
      VplEnergyStats stats;
      VplEnergyOptions options;
      options.method = method;
      const std::vector<double> f =
          LightPowerFractions(tracer, vpls, light, options, &escaped, &stats);
      EXPECT_NEAR(Sum(f), 1.0, 1e-3);
      EXPECT_EQ(escaped, 0);  // closed: no escape sites
      EXPECT_EQ(stats.escapeSites, 0);
      ASSERT_EQ(stats.methods.size(), 1u);
      if (method == VoronoiAlgorithm::kQhull) {
        EXPECT_EQ(stats.methods[0], VoronoiMethod::kQhull);
      } else {
        EXPECT_EQ(stats.methods[0], VoronoiMethod::kClipping);
      }
      // A spot lights only the VPLs in front of it, and inside its cone.
      if (light.type == LightType::kSpot)
        for (size_t i = 0; i < vpls.size(); ++i) {
          const Vec3 w = Normalize(vpls[i].position - light.position);
          if (Dot(w, light.direction) < std::max(0.0f, light.cosCutoff) - 1e-4f) {
            EXPECT_EQ(f[i], 0);
          }
        }
    }
}

// DESIGN.md, "An exact test of all of it": inside a sphere of radius R and albedo rho the
// one-bounce irradiance is uniform, rho I / R^2 (point light) or rho I0 / (4 R^2) (cosine spot),
// for any light position.
TEST(VplEnergy, SphereInteriorIndirectIsUniformAndExact) {
  const float radius = 2, rho = 0.7f;
  const Scene s = IcoSphere(radius, 4);
  const RayTracer tracer(s);
  const std::vector<Vpl> vpls = CentroidVpls(s, Rgb(rho));
  const Vec3 poses[] = {Vec3(0.3f, 0.2f, -0.4f) * radius, Vec3(0, 0, 0),
                        Vec3(-0.6f, 0.5f, 0.35f) * radius};
  for (const Vec3& pos : poses)
    for (const bool spot : {false, true}) {
      const Light light =
          spot ? SpotLight(pos, {0.3f, -1, 0.4f}, Rgb(2.0f)) : PointLight(pos, Rgb(2.0f));
      const std::vector<Rgb> power = ComputeVplPower(tracer, vpls, std::span(&light, 1));
      const std::vector<Rgb> intensity = VplIntensities(vpls, power);
      const std::vector<double> e = IndirectAtVpls(vpls, intensity);
      const double expected =
          spot ? rho * 2.0 / (4 * radius * radius) : rho * 2.0 / (radius * radius);
      double worst = 0;
      for (double x : e) worst = std::max(worst, std::abs(x / expected - 1));
      EXPECT_LT(worst, 0.015) << (spot ? "spot" : "point") << " at " << pos.x << " " << pos.y << " "
                              << pos.z;
      std::printf(
          "{\"test\": \"vplenergy_sphere_interior\", \"light\": \"%s\", \"pos\": [%.2f, %.2f, "
          "%.2f], \"max_relative_error\": %.2e}\n",
          spot ? "spot" : "point", pos.x, pos.y, pos.z, worst);
    }
}

TEST(VplEnergy, OpenSceneLosesExactlyTheEscapingPower) {
  const OpenScene open;
  const RayTracer tracer(open.scene);
  for (const Light& light : {PointLight({0.2f, 0.6f, -0.3f}), PointLight({-0.5f, 1.2f, 0.4f}),
                             SpotLight({0.2f, 0.8f, 0.3f}, {0.3f, -1, -0.5f}),
                             SpotLight({0.2f, 0.8f, 0.3f}, {0.3f, -1, -0.5f}, Rgb(1.0f), 0.7f)}) {
    double escaped = 0;
    const std::vector<double> f = LightPowerFractions(tracer, open.vpls, light, {}, &escaped);
    const double reference = HitFraction(tracer, light, 400000);
    EXPECT_NEAR(Sum(f), reference, 0.01 * reference);
    std::printf(
        "{\"test\": \"vplenergy_open_scene\", \"light\": \"%s\", \"received\": %.5f, "
        "\"monte_carlo\": %.5f, \"relative_error\": %.2e}\n",
        light.type == LightType::kSpot ? "spot" : "point", Sum(f), reference,
        Sum(f) / reference - 1);
    EXPECT_NEAR(Sum(f) + escaped, 1.0, 1e-6);
    // Without escape sites the silhouette VPLs would take everything.
    VplEnergyOptions closed;
    closed.escapeSamples = 0;
    EXPECT_NEAR(Sum(LightPowerFractions(tracer, open.vpls, light, closed)), 1.0, 1e-6);
  }
}

TEST(VplEnergy, OccludedAndBackFacingVplsGetNothing) {
  const OpenScene open;
  const RayTracer tracer(open.scene);
  const Light light = PointLight({0.2f, 0.6f, 0});
  const std::vector<double> f = LightPowerFractions(tracer, open.vpls, light);
  int shadowed = 0;
  for (size_t i = 0; i < open.vpls.size(); ++i) {
    const Vpl& v = open.vpls[i];
    if (v.normal.y < -0.5f) {
      EXPECT_EQ(f[i], 0) << "blocker bottom faces away";
    }
    // Floor points whose segment to the light crosses the blocker (x in [0, 0.4], z in
    // [-0.2, 0.2] at y = 0.3): halfway up, since the light is at y = 0.6.
    const Vec3 mid = (v.position + light.position) * 0.5f;
    if (v.normal.y > 0.5f && v.position.y == 0 && mid.x > 0.01f && mid.x < 0.39f &&
        mid.z > -0.19f && mid.z < 0.19f) {
      EXPECT_EQ(f[i], 0) << "floor point in the blocker's shadow";
      ++shadowed;
    }
    // (Away from the floor's outer edges: VPLs in the silhouette band may get no sample.)
    const bool inner = std::abs(v.position.x) < 0.7f && std::abs(v.position.z) < 0.7f;
    if (inner && v.normal.y > 0.5f && v.position.y == 0 && (mid.x < -0.01f || mid.x > 0.41f)) {
      EXPECT_GT(f[i], 0) << "lit floor point";
    }
  }
  EXPECT_GT(shadowed, 20);
}

TEST(VplEnergy, TwoLightsGiveTheSumOfEach) {
  const OpenScene open;
  const RayTracer tracer(open.scene);
  const Light a = PointLight({0.2f, 0.6f, -0.3f}, Rgb(1, 0.5f, 0.2f));
  const Light b = SpotLight({-0.4f, 1, 0.5f}, {0, -1, -0.3f}, Rgb(0.1f, 0.3f, 2));
  const std::vector<Light> both = {a, b};
  const std::vector<Rgb> pa = ComputeVplPower(tracer, open.vpls, std::span(&a, 1));
  const std::vector<Rgb> pb = ComputeVplPower(tracer, open.vpls, std::span(&b, 1));
  VplEnergyStats stats;
  const std::vector<Rgb> pab = ComputeVplPower(tracer, open.vpls, both, {}, &stats);
  for (size_t i = 0; i < pab.size(); ++i)
    for (int c = 0; c < 3; ++c)
      EXPECT_NEAR(pab[i][c], pa[i][c] + pb[i][c], 1e-6f * (1 + pab[i][c]));
  // Power bookkeeping: received + escaped = emitted.
  Rgb received;
  for (const Rgb& p : pab) received += p;
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(stats.emitted[c], a.Power()[c] + b.Power()[c], 1e-4f);
    EXPECT_NEAR(received[c] + stats.escaped[c], stats.emitted[c], 1e-4f * stats.emitted[c]);
  }
}

TEST(VplEnergy, KeptCellsGiveTheSamePowerAsFreshCells) {
  // A spot and a point light in the open scene (escape sites and silhouette samples among the
  // sites), each moving in small steps, then jumping (and the spot turning); their cells start
  // from the last frame's neighbours.
  const OpenScene open;
  const RayTracer tracer(open.scene);
  VplEnergyOptions everyCell;  // kept cells even where most sites are escapes
  everyCell.voronoi.keptMinNeeded = 0;
  for (const bool spot : {true, false}) {
    CellHistory history;
    for (int frame = 0; frame < 7; ++frame) {
      const float t = frame < 4 ? 0.004f * frame : 0.1f * frame;
      const float turn = frame < 4 ? 0 : t;
      const Vec3 pos(0.2f + t, 0.8f, 0.3f - 0.5f * t);
      const Light light = spot ? SpotLight(pos, {0.3f + turn, -1, -0.5f}) : PointLight(pos);
      VplEnergyStats kept, fresh;
      double escapedKept = 0, escapedFresh = 0;
      const std::vector<double> a =
          LightPowerFractions(tracer, open.vpls, light, everyCell, &escapedKept, &kept, &history);
      const std::vector<double> b =
          LightPowerFractions(tracer, open.vpls, light, {}, &escapedFresh, &fresh);
      ASSERT_EQ(a.size(), b.size());
      for (size_t i = 0; i < a.size(); ++i)
        EXPECT_NEAR(a[i], b[i], 1e-12) << (spot ? "spot" : "point") << " frame " << frame;
      EXPECT_NEAR(escapedKept, escapedFresh, 1e-12);
      EXPECT_GT(kept.hitSamples, 0);
      EXPECT_EQ(kept.methods, std::vector<VoronoiMethod>{VoronoiMethod::kClipping});
      EXPECT_EQ(kept.cellOverlaps, 0);  // the check alone found every wrong cell
      if (frame == 0) {
        EXPECT_EQ(kept.cellsKept, 0);
      } else if (frame < 4) {  // small steps keep most cells
        EXPECT_GT(kept.cellsKept, (kept.sites + kept.escapeSites + kept.hitSamples) / 2);
      }
    }
  }
  // Through ComputeVplPower, with a point light beside (no history of its own is used).
  VplEnergyHistory lights;
  const std::vector<Light> both = {SpotLight({0.2f, 0.8f, 0.3f}, {0.3f, -1, -0.5f}),
                                   PointLight({-0.4f, 0.7f, 0.1f})};
  for (int frame = 0; frame < 3; ++frame) {
    const std::vector<Rgb> a = ComputeVplPower(tracer, open.vpls, both, {}, nullptr, &lights);
    const std::vector<Rgb> b = ComputeVplPower(tracer, open.vpls, both);
    for (size_t i = 0; i < a.size(); ++i)
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(a[i][c], b[i][c], 1e-6f * (1 + b[i][c]));
  }
  EXPECT_EQ(lights.lights.size(), 2u);
}

TEST(VplEnergy, TinyLightStepGivesTinyChange) {
  const Scene s = IcoSphere(2, 4);
  const RayTracer tracer(s);
  const std::vector<Vpl> vpls = RandomVpls(s, 3000, 5);
  for (const bool spot : {false, true}) {
    const Vec3 p0(0.6f, 0.4f, -0.8f), step(1e-4f, -0.7e-4f, 0.5e-4f);
    const Light l0 = spot ? SpotLight(p0, {0, -1, 0.2f}) : PointLight(p0);
    Light l1 = l0;
    l1.position = p0 + step;
    const std::vector<double> f0 = LightPowerFractions(tracer, vpls, l0);
    const std::vector<double> f1 = LightPowerFractions(tracer, vpls, l1);
    double l1norm = 0, worst = 0, biggest = 0;
    for (size_t i = 0; i < vpls.size(); ++i) {
      l1norm += std::abs(f1[i] - f0[i]);
      worst = std::max(worst, std::abs(f1[i] - f0[i]));
      biggest = std::max(biggest, f0[i]);
    }
    EXPECT_LT(l1norm, 2e-3);
    EXPECT_LT(worst, 0.01 * biggest);
  }
}

TEST(VplEnergy, DegenerateVplSetsNeverCrash) {
  const OpenScene open;
  const RayTracer tracer(open.scene);
  const Light point = PointLight({0.2f, 0.6f, -0.3f});
  const Light spot = SpotLight({0.2f, 0.6f, -0.3f}, {0, -1, 0});
  for (const Light& light : {point, spot}) {
    // No VPLs; one; two; three; many duplicates of one; VPLs on a line.
    EXPECT_TRUE(ComputeVplPower(tracer, {}, std::span(&light, 1)).empty());
    for (int n : {1, 2, 3, 50}) {
      std::vector<Vpl> vpls;
      for (int i = 0; i < n; ++i) {
        Vpl v;
        v.position = n == 50 ? Vec3(-0.6f, 0, 0.5f) : Vec3(-0.6f + 0.1f * i, 0, 0.5f);
        v.normal = {0, 1, 0};
        v.albedo = Rgb(0.5f);
        vpls.push_back(v);
      }
      for (const int escape : {0, 1024}) {
        VplEnergyOptions o;
        o.escapeSamples = escape;
        const std::vector<double> f = LightPowerFractions(tracer, vpls, light, o);
        double sum = 0;
        for (double x : f) {
          EXPECT_TRUE(std::isfinite(x));
          EXPECT_GE(x, 0);
          sum += x;
        }
        if (escape == 0) {
          EXPECT_NEAR(sum, 1.0, 1e-6);
        } else {
          EXPECT_LT(sum, 1.0);
        }
      }
    }
    // A VPL at the light's position, non-finite light position, black light.
    std::vector<Vpl> vpls = open.vpls;
    vpls[0].position = light.position;
    const std::vector<Rgb> p = ComputeVplPower(tracer, vpls, std::span(&light, 1));
    for (const Rgb& x : p)
      EXPECT_TRUE(std::isfinite(x.r) && std::isfinite(x.g) && std::isfinite(x.b));
    Light bad = light;
    bad.position = {std::nanf(""), 0, 0};
    for (const Rgb& x : ComputeVplPower(tracer, vpls, std::span(&bad, 1))) EXPECT_TRUE(x.IsBlack());
  }
}

// Timings for the report (not a pass/fail check): run with --gtest_also_run_disabled_tests.
TEST(VplEnergyBench, DISABLED_Timings) {
  const Scene sphere = IcoSphere(2, 7);
  const RayTracer sphereTracer(sphere);
  const OpenScene open;
  const RayTracer openTracer(open.scene);
  for (const int n : {6500, 65000}) {
    const std::vector<Vpl> sphereVpls = RandomVpls(sphere, n, 1);
    const std::vector<Vpl> openVpls = RandomVpls(open.scene, n, 2);
    struct Case {
      const char* scene;
      const RayTracer* tracer;
      const std::vector<Vpl>* vpls;
      Light light;
    };
    const Case cases[] = {
        {"sphere", &sphereTracer, &sphereVpls, PointLight({0.6f, 0.4f, -0.8f})},
        {"sphere", &sphereTracer, &sphereVpls, SpotLight({0.6f, 0.4f, -0.8f}, {0, -1, 0.2f})},
        {"open", &openTracer, &openVpls, PointLight({0.2f, 0.6f, -0.3f})},
        {"open", &openTracer, &openVpls, SpotLight({0.2f, 0.8f, 0.3f}, {0.3f, -1, -0.5f})}};
    for (const Case& c : cases) {
      (void)ComputeVplPower(*c.tracer, *c.vpls, std::span(&c.light, 1));  // warm-up
      constexpr int kRuns = 5;
      double best = 1e30;
      VplEnergyStats stats;
      for (int r = 0; r < kRuns; ++r) {
        stats = {};
        const auto t0 = std::chrono::steady_clock::now();
        (void)ComputeVplPower(*c.tracer, *c.vpls, std::span(&c.light, 1), {}, &stats);
        best = std::min(
            best, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                      .count());
      }
      std::printf(
          "{\"bench\": \"vplenergy\", \"scene\": \"%s\", \"light\": \"%s\", \"vpls\": %d, "
          "\"sites\": %d, \"escape_sites\": %d, \"hit_samples\": %d, \"slabs\": %d, "
          "\"ms\": %.2f}\n",
          c.scene, c.light.type == LightType::kSpot ? "spot" : "point", n, stats.sites,
          stats.escapeSites, stats.hitSamples, stats.slabs.empty() ? 0 : stats.slabs[0], best);
    }
  }
}

// An open room for the benchmark: floor, ceiling, back and side walls of [-1, 1] x [0, 2] x
// [-1, 1] with the front (z = 1) open; n VPLs spread over the five walls by area, facing in.
struct OpenRoom {
  Scene scene;
  std::vector<Vpl> vpls;
  explicit OpenRoom(int n) {
    scene.name = "openroom";
    scene.materials.push_back(Material{});
    AddQuad(scene, {-1, 0, -1}, {-1, 0, 1}, {1, 0, 1}, {1, 0, -1});    // floor
    AddQuad(scene, {-1, 2, -1}, {1, 2, -1}, {1, 2, 1}, {-1, 2, 1});    // ceiling
    AddQuad(scene, {-1, 0, -1}, {1, 0, -1}, {1, 2, -1}, {-1, 2, -1});  // back
    AddQuad(scene, {-1, 0, -1}, {-1, 2, -1}, {-1, 2, 1}, {-1, 0, 1});  // left
    AddQuad(scene, {1, 0, -1}, {1, 0, 1}, {1, 2, 1}, {1, 2, -1});      // right
    struct Wall {
      Vec3 origin, e1, e2, normal;
    };
    const Wall walls[] = {{{-1, 0, -1}, {2, 0, 0}, {0, 0, 2}, {0, 1, 0}},
                          {{-1, 2, -1}, {2, 0, 0}, {0, 0, 2}, {0, -1, 0}},
                          {{-1, 0, -1}, {2, 0, 0}, {0, 2, 0}, {0, 0, 1}},
                          {{-1, 0, -1}, {0, 2, 0}, {0, 0, 2}, {1, 0, 0}},
                          {{1, 0, -1}, {0, 2, 0}, {0, 0, 2}, {-1, 0, 0}}};
    Rng rng(17);
    for (int i = 0; i < n; ++i) {
      const Wall& w = walls[rng.NextBelow(5)];  // five walls of equal area
      Vpl v;
      v.position = w.origin + w.e1 * rng.NextFloat() + w.e2 * rng.NextFloat();
      v.normal = w.normal;
      v.albedo = Rgb(0.6f);
      vpls.push_back(v);
    }
  }
};

// Stage timings of ComputeVplPower (not a pass/fail check), one JSON line per case: run with
// --gtest_also_run_disabled_tests --gtest_filter=VplEnergyBench.DISABLED_Stages. Wall times are
// the best of the runs (the machine is shared); cpu_ms is the process CPU time of that run.
// LCGI_VPLBENCH_METHODS=qhull or clipping restricts the methods.
TEST(VplEnergyBench, DISABLED_Stages) {
  const Scene sphere = IcoSphere(2, 7);
  const RayTracer sphereTracer(sphere);
  const char* only = std::getenv("LCGI_VPLBENCH_METHODS");
  for (const int n : {617, 6500, 65000}) {
    const OpenRoom room(n);
    const RayTracer roomTracer(room.scene);
    const std::vector<Vpl> sphereVpls = RandomVpls(sphere, n, 1);
    struct Case {
      const char* scene;
      const RayTracer* tracer;
      const std::vector<Vpl>* vpls;
      Light light;
    };
    const Case cases[] = {
        {"sphere", &sphereTracer, &sphereVpls, PointLight({0.6f, 0.4f, -0.8f})},
        {"sphere", &sphereTracer, &sphereVpls, SpotLight({0.6f, 0.4f, -0.8f}, {0, -1, 0.2f})},
        {"openroom", &roomTracer, &room.vpls, PointLight({0.2f, 1.2f, -0.3f})},
        {"openroom", &roomTracer, &room.vpls, SpotLight({0, 1.8f, -0.2f}, {0, -1, 0.6f})}};
    for (const VoronoiAlgorithm method : {VoronoiAlgorithm::kQhull, VoronoiAlgorithm::kClipping}) {
      const char* name = method == VoronoiAlgorithm::kQhull ? "qhull" : "clipping";
      if (only && std::string(only) != name) continue;
      VplEnergyOptions options;
      options.method = method;
      for (const Case& c : cases) {
        (void)ComputeVplPower(*c.tracer, *c.vpls, std::span(&c.light, 1), options);  // warm-up
        const int runs = method == VoronoiAlgorithm::kQhull && n > 10000 ? 2 : 5;
        double best = 1e30, cpu = 0;
        VplEnergyStats stats;
        for (int r = 0; r < runs; ++r) {
          VplEnergyStats st;
          const std::clock_t c0 = std::clock();
          const auto t0 = std::chrono::steady_clock::now();
          (void)ComputeVplPower(*c.tracer, *c.vpls, std::span(&c.light, 1), options, &st);
          const double ms =
              std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                  .count();
          if (ms < best) {
            best = ms, stats = st;
            cpu = 1000.0 * static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
          }
        }
        std::printf(
            "{\"bench\": \"vplenergy_stages\", \"method\": \"%s\", \"scene\": \"%s\", \"light\": "
            "\"%s\", \"vpls\": %d, \"sites\": %d, \"escape_sites\": %d, \"hit_samples\": %d, "
            "\"cells_method\": %d, \"ms\": %.2f, \"cpu_ms\": %.2f, \"shadow_ms\": %.2f, "
            "\"escape_ms\": %.2f, \"project_ms\": %.2f, \"cells_ms\": %.2f, \"qhull_ms\": %.2f, "
            "\"assign_ms\": %.2f}\n",
            name, c.scene, c.light.type == LightType::kSpot ? "spot" : "point", n, stats.sites,
            stats.escapeSites, stats.hitSamples,
            stats.methods.empty() ? -1 : static_cast<int>(stats.methods[0]), best, cpu,
            stats.shadowMs, stats.escapeMs, stats.projectMs, stats.cellsMs, stats.qhullMs,
            stats.assignMs);
        std::fflush(stdout);
      }
    }
  }
}

}  // namespace
}  // namespace lcgi
