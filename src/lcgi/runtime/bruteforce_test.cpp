#include "lcgi/runtime/bruteforce.h"

#include <gtest/gtest.h>

#include <cmath>

#include "lcgi/runtime/syntheticroom.h"
#include "lcgi/util/error.h"

namespace lcgi {
namespace {

TEST(BruteForce, OneLightIsTheFormula) {
  Vpl v;
  v.position = {0, 0, 2};
  v.normal = Normalize(Vec3{0.3f, 0, -1});
  SurfacePoint r;
  r.position = {0.5f, 0.2f, 0};
  r.normal = {0, 0, 1};
  const Rgb I(2, 3, 4);
  BitMatrix vis(1, 1);
  vis.Set(0, 0);
  const Vec3 d = v.position - r.position;
  const float len = Length(d);
  const float expected = (Dot(r.normal, d) / len) * (-Dot(v.normal, d) / len) / (len * len);
  for (bool vec : {false, true}) {
    Rgb out[1];
    BruteForceIrradiance({&v, 1}, {&I, 1}, {&r, 1}, vis, out, {.vectorised = vec});
    EXPECT_NEAR(out[0].r, 2 * expected, 2e-4 * expected);
    EXPECT_NEAR(out[0].b, 4 * expected, 4e-4 * expected);
  }
  vis.Set(0, 0, false);
  Rgb out[1];
  BruteForceIrradiance({&v, 1}, {&I, 1}, {&r, 1}, vis, out);
  EXPECT_EQ(out[0], Rgb());
}

TEST(BruteForce, VectorisedEqualsScalar) {
  // Facing visibility plus random holes, odd counts (partial lanes and passes).
  auto room = synthetic::MakeBoxRoom(1237, 203, 6);
  BitMatrix vis = synthetic::FacingVisibility(room.receivers, room.vpls);
  Rng rng(4);
  for (uint32_t j = 0; j < vis.rows(); ++j)
    for (uint32_t i = 0; i < vis.cols(); ++i)
      if (rng.NextFloat() < 0.2f) vis.Set(j, i, false);
  std::vector<Rgb> scalar(room.receivers.size()), simd(room.receivers.size());
  BruteForceIrradiance(room.vpls, room.intensity, room.receivers, vis, scalar,
                       {.vectorised = false});
  BruteForceIrradiance(room.vpls, room.intensity, room.receivers, vis, simd);
  for (size_t j = 0; j < scalar.size(); ++j)
    for (int c = 0; c < 3; ++c)
      EXPECT_NEAR(simd[j][c], scalar[j][c], 2e-4f * scalar[j][c] + 1e-12f) << "receiver " << j;
  // Serial and parallel runs agree exactly (each receiver is summed by one thread).
  std::vector<Rgb> serial(room.receivers.size());
  BruteForceIrradiance(room.vpls, room.intensity, room.receivers, vis, serial, {.parallel = false});
  EXPECT_EQ(serial, simd);
}

TEST(BruteForce, ClampLimitsEachLight) {
  auto room = synthetic::MakeBoxRoom(700, 64, 9);
  const BitMatrix vis = synthetic::FacingVisibility(room.receivers, room.vpls);
  const float clamp = 0.5f;
  std::vector<Rgb> scalar(64), simd(64);
  BruteForceIrradiance(room.vpls, room.intensity, room.receivers, vis, scalar,
                       {.vectorised = false, .clamp = clamp});
  BruteForceIrradiance(room.vpls, room.intensity, room.receivers, vis, simd, {.clamp = clamp});
  for (size_t j = 0; j < scalar.size(); ++j) {
    // Independent sum with the clamp.
    double e = 0;
    for (size_t i = 0; i < room.vpls.size(); ++i) {
      if (!vis.Test(static_cast<uint32_t>(j), static_cast<uint32_t>(i))) continue;
      const Vec3 d = room.vpls[i].position - room.receivers[j].position;
      const double d2 = Dot(d, d);
      const double mg = std::max(0.0f, Dot(room.receivers[j].normal, d)) *
                        std::max(0.0f, -Dot(room.vpls[i].normal, d)) / (d2 * d2);
      e += room.intensity[i].g * std::min(mg, double{clamp});
    }
    EXPECT_NEAR(scalar[j].g, e, 1e-4 * e + 1e-9);
    EXPECT_NEAR(simd[j].g, e, 2e-4 * e + 1e-9);
  }
}

// A VPL exactly at a receiver (distance 0) adds nothing, and never a NaN.
TEST(BruteForce, LightAtTheReceiverAddsNothing) {
  auto room = synthetic::MakeBoxRoom(40, 20, 5);
  BitMatrix vis = synthetic::FacingVisibility(room.receivers, room.vpls);
  std::vector<Rgb> before(20), after(20);
  BruteForceIrradiance(room.vpls, room.intensity, room.receivers, vis, before);
  room.vpls[3].position = room.receivers[7].position;
  vis.Set(7, 3);
  for (uint32_t j = 0; j < 20; ++j)
    if (j != 7) vis.Set(j, 3, false);
  BruteForceIrradiance(room.vpls, room.intensity, room.receivers, vis, after);
  const Vec3 d = room.vpls[3].position - room.receivers[7].position;
  ASSERT_EQ(Dot(d, d), 0.0f);
  // Receiver 7 lost what VPL 3 gave it from its old place: compare with the sum without it.
  BitMatrix without = vis;
  without.Set(7, 3, false);
  std::vector<Rgb> reference(20);
  BruteForceIrradiance(room.vpls, room.intensity, room.receivers, without, reference);
  for (int c = 0; c < 3; ++c) {
    EXPECT_TRUE(std::isfinite(after[7][c]));
    EXPECT_NEAR(after[7][c], reference[7][c], 1e-6f * reference[7][c] + 1e-12f);
  }
}

TEST(BruteForce, MismatchedSizesThrow) {
  auto room = synthetic::MakeBoxRoom(10, 5, 6);
  BitMatrix vis(5, 9);
  std::vector<Rgb> out(5);
  EXPECT_THROW(BruteForceIrradiance(room.vpls, room.intensity, room.receivers, vis, out), Error);
}

}  // namespace
}  // namespace lcgi
