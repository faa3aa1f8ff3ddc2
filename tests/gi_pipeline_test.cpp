// End-to-end tests of the run-time stage on the built-in scenes: the exact sphere interior
// (DESIGN.md "An exact test of all of it"), Lightcuts against the brute force, additivity.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <string>

#include "lcgi/precompute/precompute.h"
#include "lcgi/render/image.h"
#include "lcgi/rt/raytracer.h"
#include "lcgi/runtime/gipipeline.h"
#include "lcgi/runtime/lanes.h"
#include "lcgi/runtime/lightcuts.h"
#include "lcgi/scene/sceneloader.h"
#include "lcgi/util/error.h"
#include "scene_testutil.h"

namespace lcgi {
namespace {

/// One pre-process per scene, shared by the tests of this file.
struct Prepared {
  Scene scene;
  std::unique_ptr<RayTracer> tracer;
  Precomputed pre;
};

const Prepared& Prepare(const std::string& name, uint32_t points, uint32_t vpls) {
  static std::map<std::string, std::unique_ptr<Prepared>> cache;
  const std::string key = name + "/" + std::to_string(points) + "/" + std::to_string(vpls);
  auto& slot = cache[key];
  if (!slot) {
    slot = std::make_unique<Prepared>();
    slot->scene = LoadScene(name);
    slot->tracer = std::make_unique<RayTracer>(slot->scene);
    PrecomputeOptions o;
    o.points = points;
    o.vpls = vpls;
    slot->pre = Precompute(slot->scene, *slot->tracer, o);
  }
  return *slot;
}

std::vector<Rgb> Irradiance(const Prepared& p, std::span<const Light> lights, GiMethod method,
                            Bound bound = Bound::kSphere, float tau = 0.02f) {
  GiOptions o;
  o.method = method;
  o.cuts.bound = bound;
  o.cuts.tau = tau;
  GiPipeline pipeline(*p.tracer, p.pre, o);
  return pipeline.Update(lights);
}

/// Largest relative deviation of the luminance from `expected` over all points.
double MaxDeviation(std::span<const Rgb> e, float expected) {
  double worst = 0;
  for (const Rgb& x : e)
    worst = std::max(worst, static_cast<double>(std::abs(x.Luminance() - expected) / expected));
  return worst;
}

// Inside a sphere of radius R and albedo rho every VPL adds rho Phi_i / (4 pi R^2) to every
// point, whatever the distance: E_ind = rho I / R^2 for a point light of intensity I anywhere
// inside, rho I0 / (4 R^2) for a cosine spot.
TEST(SphereInterior, IndirectIsRhoIOverR2ForPointLights) {
  const Prepared& p = Prepare("sphere", 1500, 400);
  const float rho = 0.5f, r = 1.0f;
  for (Vec3 pos : {Vec3{0.3f, 0.2f, -0.4f}, Vec3{0, 0, 0}, Vec3{-0.2f, 0.4f, 0.3f}}) {
    std::vector<Light> lights = p.scene.lights;
    lights[0].position = pos;
    const float expected = rho * lights[0].intensity.Luminance() / (r * r);
    const auto brute = Irradiance(p, lights, GiMethod::kBruteForce);
    EXPECT_LT(MaxDeviation(brute, expected), 0.015) << "light at " << pos.x << "," << pos.y;
    const auto cuts = Irradiance(p, lights, GiMethod::kLightcuts);
    EXPECT_LT(MaxDeviation(cuts, expected), 0.03) << "light at " << pos.x << "," << pos.y;
  }
}

TEST(SphereInterior, IndirectIsRhoI0Over4R2ForACosineSpot) {
  const Prepared& p = Prepare("sphere", 1500, 400);
  Light spot;
  spot.type = LightType::kSpot;
  spot.position = {0.2f, -0.3f, 0.1f};
  spot.direction = Normalize(Vec3{0.3f, 1, -0.2f});
  spot.intensity = Rgb{2.0f};
  const std::vector<Light> lights{spot};
  const float expected = 0.5f * 2.0f / 4;
  EXPECT_LT(MaxDeviation(Irradiance(p, lights, GiMethod::kBruteForce), expected), 0.015);
  EXPECT_LT(MaxDeviation(Irradiance(p, lights, GiMethod::kLightcuts), expected), 0.03);
}

struct ErrorStats {
  double mean = 0, p99 = 0;
};

ErrorStats RelativeErrors(std::span<const Rgb> e, std::span<const Rgb> ref) {
  double meanRef = 0;
  for (const Rgb& r : ref) meanRef += r.Luminance() / ref.size();
  std::vector<double> err;
  for (size_t j = 0; j < ref.size(); ++j) {
    const double r = ref[j].Luminance();
    if (r > 1e-3 * meanRef) err.push_back(std::abs(e[j].Luminance() - r) / r);
  }
  ErrorStats s;
  for (double x : err) s.mean += x / err.size();
  std::sort(err.begin(), err.end());
  s.p99 = err.empty() ? 0 : err[err.size() * 99 / 100];
  return s;
}

class LightcutsVsBruteForce : public ::testing::TestWithParam<std::string> {};

TEST_P(LightcutsVsBruteForce, WithinTauAndFallingWithTau) {
  const std::string name = GetParam();
  if (name == "colourful" && test::StanfordMeshDir().empty())
    GTEST_SKIP() << "the Stanford meshes are absent";
  const Prepared& p = Prepare(name, 3000, 1500);
  const auto ref = Irradiance(p, p.scene.lights, GiMethod::kBruteForce);
  for (Bound bound : {Bound::kSphere, Bound::kBox}) {
    double previous = 1e9;
    for (float tau : {0.2f, 0.05f, 0.02f, 0.005f}) {
      const ErrorStats s =
          RelativeErrors(Irradiance(p, p.scene.lights, GiMethod::kLightcuts, bound, tau), ref);
      if (tau == 0.02f) {
        EXPECT_LE(s.mean, 0.015) << name << " bound " << int(bound);
        EXPECT_LE(s.p99, 0.05) << name << " bound " << int(bound);
      }
      EXPECT_LE(s.mean, previous * 1.05 + 1e-4) << name << " tau " << tau;
      previous = s.mean;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Scenes, LightcutsVsBruteForce,
                         ::testing::Values("cornell", "maze", "colourful"));

// GiOptions::temporalCuts: over a moving light each frame's cuts start from the last frame's
// and every frame stays within the error targets against that frame's brute force.
TEST(GiPipeline, TemporalCutsStayWithinTauAsTheLightMoves) {
  if (!CutReuseBuilt()) GTEST_SKIP() << "this build has no cut reuse (no 16-wide lanes)";
  for (const std::string name : {"cornell", "maze"}) {
    const Prepared& p = Prepare(name, 3000, 1500);
    GiOptions o;
    o.temporalCuts = true;
    GiPipeline pipeline(*p.tracer, p.pre, o);
    std::vector<Light> lights = p.scene.lights;
    for (int frame = 0; frame < 6; ++frame) {
      GiFrameStats stats;
      const std::vector<Rgb> got = pipeline.Update(lights, &stats);
      EXPECT_EQ(stats.cuts.startNodes > 0, frame > 0) << name << " frame " << frame;
      const ErrorStats s = RelativeErrors(got, Irradiance(p, lights, GiMethod::kBruteForce));
      EXPECT_LE(s.mean, 0.015) << name << " frame " << frame;
      EXPECT_LE(s.p99, 0.05) << name << " frame " << frame;
      lights[0].position += Vec3{0.03f, -0.02f, 0.02f};
    }
  }
}

TEST(GiPipeline, TwoLightsGiveTheSumOfEachAlone) {
  const Prepared& p = Prepare("cornell", 3000, 1500);
  Light a = p.scene.lights[0];
  Light b = a;
  b.position = a.position + Vec3{-0.4f, -0.3f, 0.2f};
  b.intensity = Rgb{1, 0.5f, 0.25f};
  const std::vector<Light> la{a}, lb{b}, both{a, b};
  const auto ea = Irradiance(p, la, GiMethod::kBruteForce),
             eb = Irradiance(p, lb, GiMethod::kBruteForce),
             eab = Irradiance(p, both, GiMethod::kBruteForce);
  for (size_t j = 0; j < eab.size(); ++j)
    for (int c = 0; c < 3; ++c)
      EXPECT_NEAR(eab[j][c], ea[j][c] + eb[j][c], 1e-4 * (1 + ea[j][c] + eb[j][c]));
}

// The indirect light does not depend on the unit of length: the Cornell box scaled by 2^-20
// (2 micrometres wide; a power of two, so that every coordinate scales exactly) has as many
// points and VPLs, and 2^40 times the irradiance. The ray offset had a floor of 1e-5 m, five
// times this box, and every shadow ray missed its target.
TEST(GiPipeline, ScaledSceneScalesTheIrradiance) {
  const Prepared& p = Prepare("cornell", 3000, 1500);
  const float s = 0x1p-20f;
  Scene small = p.scene;
  for (Vec3& v : small.positions) v = v * s;
  for (Light& l : small.lights) l.position = l.position * s;
  small.camera.position = small.camera.position * s;
  small.camera.target = small.camera.target * s;
  small.animation.from = small.animation.from * s;
  small.animation.to = small.animation.to * s;
  const RayTracer tracer(small);
  PrecomputeOptions o;
  o.points = 3000;
  o.vpls = 1500;
  const Precomputed pre = Precompute(small, tracer, o);
  ASSERT_EQ(pre.points.size(), p.pre.points.size());
  ASSERT_EQ(pre.vpls.size(), p.pre.vpls.size());
  GiOptions go;
  go.method = GiMethod::kBruteForce;
  GiPipeline big(*p.tracer, p.pre, go), tiny(tracer, pre, go);
  const std::vector<Rgb> e = big.Update(p.scene.lights), es = tiny.Update(small.lights);
  double total = 0, scaled = 0;
  for (size_t j = 0; j < e.size(); ++j) {
    total += e[j].Luminance();
    scaled += es[j].Luminance() * (double{s} * s);
  }
  ASSERT_GT(total, 0);
  EXPECT_NEAR(scaled / total, 1, 1e-3);
}

// Lights that cannot be traced are refused before any ray: one beyond kMaxCoordinate aborted
// in Embree's single-ray traversal.
TEST(GiPipeline, UnusableLightsThrow) {
  const Prepared& p = Prepare("cornell", 3000, 1500);
  std::vector<Light> far = p.scene.lights, bright = far, nan = far;
  far[0].position.x = 1e30f;
  bright[0].intensity = Rgb{1e38f};
  nan[0].position.z = std::numeric_limits<float>::quiet_NaN();
  for (const std::vector<Light>* l : {&far, &bright, &nan})
    EXPECT_THROW((void)Irradiance(p, *l, GiMethod::kBruteForce), Error);
}

TEST(GiPipeline, ATinyLightStepChangesTheResultByATinyAmount) {
  const Prepared& p = Prepare("cornell", 3000, 1500);
  std::vector<Light> l0 = p.scene.lights, l1 = l0;
  l1[0].position += Vec3{1e-4f, 0, 0};
  const auto e0 = Irradiance(p, l0, GiMethod::kBruteForce),
             e1 = Irradiance(p, l1, GiMethod::kBruteForce);
  double total = 0, diff = 0;
  for (size_t j = 0; j < e0.size(); ++j) {
    total += e0[j].Luminance();
    diff += std::abs(e1[j].Luminance() - e0[j].Luminance());
  }
  EXPECT_GT(total, 0);
  EXPECT_LT(diff / total, 2e-3);
}

// The stages run one by one compute what Update does, the cuts again on the same lighting give
// the same result, and the cuts refuse to run before any lighting.
TEST(GiPipeline, StagesOneByOneMatchUpdate) {
  const Prepared& p = Prepare("cornell", 3000, 1500);
  std::vector<Light> moved = p.scene.lights;
  moved[0].position += Vec3{0.1f, -0.05f, 0.02f};
  for (GiMethod method : {GiMethod::kLightcuts, GiMethod::kBruteForce}) {
    GiOptions o;
    o.method = method;
    GiPipeline whole(*p.tracer, p.pre, o), staged(*p.tracer, p.pre, o);
    EXPECT_THROW(staged.ComputeIrradiance(), Error);
    staged.UpdateLighting(p.scene.lights);
    const std::vector<Rgb> first = staged.ComputeIrradiance();
    EXPECT_EQ(first, whole.Update(p.scene.lights));
    EXPECT_EQ(staged.vplIntensity(), VplIntensities(p.pre.vpls, staged.vplPower()));
    GiFrameStats s;
    EXPECT_EQ(staged.ComputeIrradiance(&s), first);
    EXPECT_EQ(s.bruteForce, method == GiMethod::kBruteForce);
    EXPECT_EQ(s.meanCut > 0, method == GiMethod::kLightcuts);
    staged.UpdateLighting(moved);
    EXPECT_EQ(staged.ComputeIrradiance(), whole.Update(moved));
    EXPECT_NE(whole.irradiance(), first);
  }
}

// --bound auto: the brute force below autoThreshold VPLs, Lightcuts with sphere bounds from it
// on (whatever bound the options name), with the same results as those methods chosen directly.
TEST(GiPipeline, AutoPicksByVplCount) {
  const Prepared& p = Prepare("cornell", 3000, 1500);
  const auto vpls = static_cast<uint32_t>(p.pre.vpls.size());
  GiOptions o;
  o.method = GiMethod::kAuto;
  o.cuts.bound = Bound::kBox;
  o.autoThreshold = vpls + 1;
  GiPipeline below(*p.tracer, p.pre, o);
  EXPECT_TRUE(below.usesBruteForce());
  EXPECT_EQ(below.Update(p.scene.lights), Irradiance(p, p.scene.lights, GiMethod::kBruteForce));
  o.autoThreshold = vpls;
  GiPipeline at(*p.tracer, p.pre, o);
  EXPECT_FALSE(at.usesBruteForce());
  EXPECT_EQ(at.options().cuts.bound, Bound::kSphere);
  EXPECT_EQ(at.Update(p.scene.lights), Irradiance(p, p.scene.lights, GiMethod::kLightcuts));
  // With stored terms the other threshold decides (where the build keeps terms).
  o.autoThreshold = vpls + 1;
  o.autoThresholdStoredTerms = vpls;
  o.termCacheBytes = size_t{16} << 20;
  EXPECT_EQ(GiPipeline(*p.tracer, p.pre, o).usesBruteForce(), !StoredTermsBuilt());
  o.autoThreshold = vpls;
  o.autoThresholdStoredTerms = vpls + 1;
  EXPECT_EQ(GiPipeline(*p.tracer, p.pre, o).usesBruteForce(), StoredTermsBuilt());
  o.cuts.reuseCuts = false;  // no stored terms without cut reuse: autoThreshold decides
  EXPECT_FALSE(GiPipeline(*p.tracer, p.pre, o).usesBruteForce());
  // The documented defaults (docs/cli.md): 4000 VPLs with AVX2 lanes, else 6000; with stored
  // terms Lightcuts at any count with AVX2 lanes, else 6000.
  const bool avx2 = std::string(lanes::kIsa) == "avx2";
  EXPECT_EQ(GiOptions{}.autoThreshold, avx2 ? 4000u : 6000u);
  EXPECT_EQ(GiOptions{}.autoThresholdStoredTerms, avx2 ? 0u : 6000u);
}

// --bound auto with calibration (the default): the first frame uses the thresholds' method, the
// second the other one, then the faster is kept; every frame's result is that of its method
// chosen directly, and the frame's stats name it.
TEST(GiPipeline, AutoTimesBothMethodsAndKeepsOne) {
  const Prepared& p = Prepare("cornell", 3000, 1500);
  GiOptions o;
  o.method = GiMethod::kAuto;
  o.autoProbeInterval = 3;
  GiPipeline pipeline(*p.tracer, p.pre, o);
  const bool prior = pipeline.usesBruteForce();
  std::string used;
  for (int f = 0; f < 8; ++f) {
    std::vector<Light> lights = p.scene.lights;
    lights[0].position.x += 0.02f * static_cast<float>(f);
    GiFrameStats s;
    const std::vector<Rgb> e = pipeline.Update(lights, &s);
    EXPECT_EQ(s.bruteForce, pipeline.usesBruteForce());
    EXPECT_EQ(s.meanCut > 0, !s.bruteForce);
    const GiMethod method = s.bruteForce ? GiMethod::kBruteForce : GiMethod::kLightcuts;
    EXPECT_EQ(e, Irradiance(p, lights, method)) << "frame " << f;
    used += s.bruteForce ? 'b' : 'l';
  }
  EXPECT_EQ(used[0] == 'b', prior);
  EXPECT_NE(used[0], used[1]);  // the other method timed
  // From the third frame on the kept one, with the other timed again three frames after the
  // choice (frame 5, counting from 0): kept, kept, kept, other, and then the new choice.
  const AutoMethod& a = pipeline.autoMethod();
  EXPECT_GT(a.time(true), 0.0);
  EXPECT_GT(a.time(false), 0.0);
  EXPECT_EQ(used[2], used[3]);
  EXPECT_EQ(used[3], used[4]);
  EXPECT_NE(used[4], used[5]);
  EXPECT_EQ(used[7] == 'b', a.keptBrute());
  // Without calibration every frame uses the thresholds' method.
  o.autoCalibrate = false;
  GiPipeline fixed(*p.tracer, p.pre, o);
  for (int f = 0; f < 3; ++f) {
    GiFrameStats s;
    fixed.Update(p.scene.lights, &s);
    EXPECT_EQ(s.bruteForce, prior);
  }
}

// The term cache is used with cut reuse in a build that keeps terms, never by the brute force;
// the second frame reads its terms, and the irradiance is the same as without it to the half
// floats' rounding.
TEST(GiPipeline, StoredTermsNeedACacheAndCutReuse) {
  const Prepared& p = Prepare("cornell", 3000, 1500);
  GiOptions o;
  EXPECT_FALSE(UsesStoredTerms(o));  // no cache
  o.termCacheBytes = size_t{16} << 20;
  EXPECT_EQ(UsesStoredTerms(o), StoredTermsBuilt());
  o.cuts.reuseCuts = false;
  EXPECT_FALSE(UsesStoredTerms(o));
  o.cuts.reuseCuts = true;
  const std::vector<Rgb> reference = Irradiance(p, p.scene.lights, GiMethod::kLightcuts);
  GiPipeline gi(*p.tracer, p.pre, o);
  EXPECT_EQ(gi.usesStoredTerms(), StoredTermsBuilt());
  gi.Update(p.scene.lights);
  const std::vector<Rgb> e = gi.Update(p.scene.lights);  // the second frame reads the terms
  EXPECT_EQ(gi.termCache().bytes() > 0, gi.usesStoredTerms());
  ASSERT_EQ(e.size(), reference.size());
  for (size_t j = 0; j < e.size(); ++j)
    for (int c = 0; c < 3; ++c)
      ASSERT_NEAR(e[j][c], reference[j][c], 2e-3f * reference[j][c] + 1e-7f) << j;
  GiOptions brute = o;
  brute.method = GiMethod::kBruteForce;
  EXPECT_FALSE(GiPipeline(*p.tracer, p.pre, brute).usesStoredTerms());
}

// The clamp reaches both methods: the brute force equals an independent clamped double sum,
// Lightcuts stays within tau of it, and the clamp removes energy only where M * G exceeds it.
TEST(GiPipeline, ClampAppliesToBothMethods) {
  const Prepared& p = Prepare("cornell", 3000, 1500);
  const float clamp = 1 / (p.pre.parameters.vplSpacing * p.pre.parameters.vplSpacing);
  GiOptions o;
  o.method = GiMethod::kBruteForce;
  o.cuts.clamp = clamp;
  GiPipeline brute(*p.tracer, p.pre, o);
  const std::vector<Rgb> eb = brute.Update(p.scene.lights);
  const std::vector<Rgb>& power = brute.vplPower();
  const std::vector<Rgb> intensity = VplIntensities(p.pre.vpls, power);
  size_t clamped = 0;
  for (size_t j = 0; j < p.pre.points.size(); j += 7) {
    const SurfacePoint& x = p.pre.points[j];
    const BitRow row = p.pre.visibility.Row(static_cast<uint32_t>(j));
    double sum[3] = {0, 0, 0};
    for (uint32_t i = 0; i < p.pre.vpls.size(); ++i) {
      if (!row.Test(i)) continue;
      const Vpl& v = p.pre.vpls[i];
      const Vec3 d = v.position - x.position;
      const double d2 = Dot(d, d);
      const double mg = std::max(0.0, double(Dot(x.normal, d))) *
                        std::max(0.0, -double(Dot(v.normal, d))) / (d2 * d2);
      clamped += mg > clamp;
      for (int c = 0; c < 3; ++c) sum[c] += intensity[i][c] * std::min(mg, double(clamp));
    }
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(eb[j][c], sum[c], 1e-3 * (sum[c] + 1e-3)) << j;
  }
  EXPECT_GT(clamped, 0u) << "the clamp should bind somewhere in the corners of the box";
  o.method = GiMethod::kLightcuts;
  GiPipeline cuts(*p.tracer, p.pre, o);
  EXPECT_LE(RelativeErrors(cuts.Update(p.scene.lights), eb).mean, 0.015);
  const auto exact = Irradiance(p, p.scene.lights, GiMethod::kBruteForce);
  for (size_t j = 0; j < exact.size(); ++j)
    EXPECT_LE(eb[j].Luminance(), exact[j].Luminance() * (1 + 1e-5f) + 1e-6f) << j;
}

// The `--indirect-only` EXR of the sphere shows radiance rho^2 I / (pi R^2) everywhere.
TEST(RenderGi, SphereIndirectOnlyRadianceIsRho2IOverPiR2) {
  const std::string out = (test::ScratchFolder() / "sphere_gi.exr").string();
  const std::string cmd = std::string(LCGI_BINARY) +
                          " render sphere --indirect-only --points 1500 --vpls 400 --width 64 "
                          "--height 48 --float -o " +
                          out + " > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const Image image = ReadImage(out);
  const float expected = 0.5f * 0.5f * 1.0f / kPi;
  double worst = 0;
  for (const Rgb& px : image.pixels)
    worst = std::max(worst, static_cast<double>(std::abs(px.g - expected) / expected));
  EXPECT_LT(worst, 0.03);
}

}  // namespace
}  // namespace lcgi
