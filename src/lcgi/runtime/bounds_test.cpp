#include "lcgi/runtime/bounds.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <vector>

#include "lcgi/util/rng.h"
#include "lcgi/util/sampling.h"

namespace lcgi {
namespace {

// The largest M * G a light at y with a normal inside the cone can give x (exact in the normal).
double LightMax(Vec3 y, Vec3 x, Vec3 n, Vec3 axis, double beta) {
  // In double from the float inputs: the truth the float bounds must not fall below.
  double d[3], nd = 0, ad = 0, len2 = 0;
  for (int k = 0; k < 3; ++k) {
    d[k] = static_cast<double>(y[k]) - x[k];
    nd += static_cast<double>(n[k]) * d[k];
    ad += static_cast<double>(axis[k]) * d[k];
    len2 += d[k] * d[k];
  }
  const double len = std::sqrt(len2);
  if (len <= 0) return 0;
  const double cosTheta = std::max(0.0, nd / len);
  const double cosToX = std::clamp(-ad / len, -1.0, 1.0);
  const double phi = std::max(0.0, std::acos(cosToX) - beta);
  const double cosPhi = phi >= kPi / 2 ? 0.0 : std::cos(phi);
  return cosTheta * cosPhi / (len * len);
}

struct Case {
  ClusterGeometry g;
  Vec3 x, n;
  double beta;
  bool wall = false;  // a flat box inside the sphere: the box is the volume
};

// A random cluster: sphere variant (box = the sphere's AABB, so the sphere is the volume) or
// box variant (sphere = the box's circumsphere, so the box is the volume). Some clusters are
// flat walls with one shared normal and a receiver in their plane, where the truth is 0.
Case RandomCase(Rng& rng, bool sphereVolume) {
  Case c;
  c.x = Vec3{rng.NextFloat(), rng.NextFloat(), rng.NextFloat()} * 2.0f - Vec3{1};
  c.n = UniformSphere(rng);
  TreeNode node;
  const float dist = 0.1f + 4 * rng.NextFloat();
  node.centre = c.x + UniformSphere(rng) * dist;
  node.axis = UniformSphere(rng);
  const float kind = rng.NextFloat();
  c.beta = kind < 0.3f    ? 0.0
           : kind < 0.55f ? 0.3 * rng.NextFloat()
           : kind < 0.8f  ? 0.5 * kPi * rng.NextFloat()
           : kind < 0.95f ? kPi * rng.NextFloat()
                          : kPi;
  node.cosHalfAngle = c.beta == 0 ? 1.0f : static_cast<float>(std::cos(c.beta));
  if (sphereVolume) {
    node.radius = (0.02f + 1.5f * rng.NextFloat()) * std::min(1.0f, dist);
    node.box.lower = node.centre - Vec3{node.radius};
    node.box.upper = node.centre + Vec3{node.radius};
  } else {
    Vec3 h{rng.NextFloat(), rng.NextFloat(), rng.NextFloat()};
    if (rng.NextFloat() < 0.3f) h[static_cast<int>(rng.NextBelow(3))] = 0;  // a flat cluster
    h = h * std::min(1.0f, dist);
    node.box.lower = node.centre - h;
    node.box.upper = node.centre + h;
    node.radius = Length(h);
  }
  if (rng.NextFloat() < 0.1f) {
    // A wall cluster: flat in one axis, one shared normal along it, receiver in its plane.
    const int k = static_cast<int>(rng.NextBelow(3));
    node.box.lower[k] = node.box.upper[k] = node.centre[k] = c.x[k];
    node.axis = Vec3{};
    node.axis[k] = rng.NextFloat() < 0.5f ? 1.0f : -1.0f;
    node.cosHalfAngle = 1;
    c.beta = 0;
    c.wall = true;
    node.radius = Length(node.box.upper - node.centre);
  }
  c.g = MakeClusterGeometry(node);
  return c;
}

// Dense sampling of positions in the volume (surface and interior) and the exact best normal.
double SampledMax(const Case& c, bool sphereVolume, Rng& rng, int samples) {
  sphereVolume = sphereVolume && !c.wall;
  double best = 0;
  const ClusterGeometry& g = c.g;
  for (int s = 0; s < samples; ++s) {
    Vec3 y;
    if (sphereVolume) {
      const float t = s % 2 == 0 ? 1.0f : std::cbrt(rng.NextFloat());
      y = g.centre + UniformSphere(rng) * (g.radius * t);
    } else {
      for (int k = 0; k < 3; ++k) y[k] = g.lower[k] + (g.upper[k] - g.lower[k]) * rng.NextFloat();
      if (s % 2 == 0) {  // on a face
        const int k = static_cast<int>(rng.NextBelow(3));
        y[k] = rng.NextFloat() < 0.5f ? g.lower[k] : g.upper[k];
      }
    }
    best = std::max(best, LightMax(y, c.x, c.n, g.axis, c.beta));
  }
  // The closest point of the volume to x is often where the maximum is.
  Vec3 closest;
  if (sphereVolume) {
    closest = g.centre + Normalize(c.x - g.centre) * g.radius;
  } else {
    closest = Min(Max(c.x, g.lower), g.upper);
  }
  best = std::max(best, LightMax(closest, c.x, c.n, g.axis, c.beta));
  return best;
}

void CheckBound(bool sphere) {
  Rng rng(sphere ? 17 : 23);
  const int kClusters = 100000;
  int finite = 0, zeroTruth = 0, zeroBound = 0;
  double hidden = 0;  // the largest sampled maximum where the bound is 0
  std::vector<double> ratios;
  for (int i = 0; i < kClusters; ++i) {
    const Case c = RandomCase(rng, sphere);
    const float bound = sphere ? SphereBound(c.g, c.x, c.n) : BoxBound(c.g, c.x, c.n);
    ASSERT_FALSE(std::isnan(bound)) << "cluster " << i;
    ASSERT_GE(bound, 0.0f);
    const double truth = SampledMax(c, sphere, rng, 96);
    if (std::isinf(bound)) continue;
    ++finite;
    if (bound == 0) {  // the plane and cone tests: at most a light at grazing incidence (kUlp)
      hidden = std::max(hidden, truth);
      zeroTruth += truth == 0;
      ++zeroBound;
      continue;
    }
    ASSERT_GE(bound, truth) << "cluster " << i << ": bound " << bound << " below sampled maximum "
                            << truth;
    if (truth > 1e-5) {
      ratios.push_back(bound / truth);
    } else if (truth == 0) {
      ++zeroTruth;
    }
  }
  // Tightness: the geometric mean and the quartiles of bound / sampled maximum.
  std::sort(ratios.begin(), ratios.end());
  double logSum = 0;
  for (double r : ratios) logSum += std::log(r);
  auto quantile = [&](double q) { return ratios[static_cast<size_t>(q * (ratios.size() - 1))]; };
  std::printf(
      "{\"test\":\"%s_bound\",\"clusters\":%d,\"finite\":%d,\"geomean_bound_over_max\":%.3f,"
      "\"q25\":%.3f,\"median\":%.3f,\"q75\":%.3f,\"zero_truth\":%d,\"zero_bound\":%d,"
      "\"largest_max_where_zero\":%.3g}\n",
      sphere ? "sphere" : "box", kClusters, finite, std::exp(logSum / ratios.size()),
      quantile(0.25), quantile(0.5), quantile(0.75), zeroTruth, zeroBound, hidden);
  EXPECT_GT(finite, kClusters / 2);
  EXPECT_GT(zeroBound, 0);  // the plane and cone tests do reject
  // Where the plane and cone tests say no light reaches, the sampled lights give rounding only.
  EXPECT_LT(hidden, 1e-9);
}

TEST(Bounds, SphereBoundNeverBelowDenseSampling) {
  CheckBound(true);
}
TEST(Bounds, BoxBoundNeverBelowDenseSampling) {
  CheckBound(false);
}

TEST(Bounds, PointClusterBoundIsExactUpToItsRoundingMargin) {
  // A cluster of one point and one normal: both bounds are the light's own M * G, never below
  // it (computed in double), above it by the rounding margin of bounds.h (kUlp) at most.
  Rng rng(5);
  for (int i = 0; i < 100000; ++i) {
    TreeNode node;
    node.centre = Vec3{rng.NextFloat(), rng.NextFloat(), rng.NextFloat()} * 3.0f;
    node.box.Extend(node.centre);
    node.axis = UniformSphere(rng);
    const ClusterGeometry g = MakeClusterGeometry(node);
    const Vec3 x = Vec3{rng.NextFloat(), rng.NextFloat(), rng.NextFloat()} * 3.0f;
    const Vec3 n = UniformSphere(rng);
    const double exact = LightMax(node.centre, x, n, node.axis, 0);
    const Vec3 c = node.centre - x;
    const double d = Length(c);
    const double e =
        2 * bounds::kUlp * (1 + (std::fabs(c.x) + std::fabs(c.y) + std::fabs(c.z)) / d);
    const double cosTheta = std::max(0.0, static_cast<double>(Dot(n, c)) / d);
    const double cosPhi = std::max(0.0, -static_cast<double>(Dot(node.axis, c)) / d);
    const double most =
        std::min(1.0, cosTheta + e) * std::min(1.0, cosPhi + e) / (d * d) * (1 + 1e-5);
    for (const float bound : {SphereBound(g, x, n), BoxBound(g, x, n)}) {
      ASSERT_GE(bound, exact) << "case " << i;
      ASSERT_LE(bound, most) << "case " << i << ": exact " << exact;
    }
  }
}

TEST(Bounds, PlaneTestsGiveZero) {
  // Lights on the floor facing up; receiver on the floor, and receiver below the floor.
  TreeNode node;
  node.box.lower = {0, 0, 0};
  node.box.upper = {2, 2, 0};
  node.centre = {1, 1, 0};
  node.radius = std::sqrt(2.0f);
  node.axis = {0, 0, 1};
  node.cosHalfAngle = 1;
  const ClusterGeometry g = MakeClusterGeometry(node);
  EXPECT_EQ(SphereBound(g, {3, 1, 0}, {0, 0, 1}), 0.0f);
  EXPECT_EQ(BoxBound(g, {3, 1, 0}, {0, 0, 1}), 0.0f);
  EXPECT_EQ(SphereBound(g, {1, 1, -1}, {0, 0, 1}), 0.0f);
  // A receiver on a wall facing away from the floor cluster's box.
  EXPECT_EQ(SphereBound(g, {3, 1, 1}, {1, 0, 0}), 0.0f);
  // Above the floor, facing down: a positive bound.
  EXPECT_GT(SphereBound(g, {1, 1, 1}, {0, 0, -1}), 0.0f);
  EXPECT_GT(BoxBound(g, {1, 1, 1}, {0, 0, -1}), 0.0f);
}

// A flat square cluster with one shared normal (lights on a wall) and a receiver near one of
// the planes that bound it: the sphere bound takes cos(theta) <= front / (D - r) and cos(phi)
// <= behind / (D - r) (bounds.h), where the angles alone give some 70 and 140 times the truth.
TEST(Bounds, SphereBoundIsTightNearTheClusterPlanes) {
  struct Setup {
    Vec3 lower, upper, axis, x, n;
    double atMost;  // bound / sampled maximum
  };
  const Setup setups[] = {
      // Square on the floor z = 0 facing up, receiver just above the floor plane, facing it.
      {{-0.5f, -0.5f, 0}, {0.5f, 0.5f, 0}, {0, 0, 1}, {2, 0, 0.01f}, {-1, 0, 0}, 2.0},
      // Square on the wall x = 0 facing +x, receiver facing up just below its top edge.
      {{0, -0.5f, 0}, {0, 0.5f, 1}, {1, 0, 0}, {1, 0, 0.99f}, {0, 0, 1}, 20.0},
  };
  Rng rng(41);
  for (const Setup& s : setups) {
    TreeNode node;
    node.box.lower = s.lower;
    node.box.upper = s.upper;
    node.centre = (s.lower + s.upper) * 0.5f;
    node.radius = Length(s.upper - node.centre);
    node.axis = s.axis;
    node.cosHalfAngle = 1;
    Case c;
    c.g = MakeClusterGeometry(node);
    c.x = s.x;
    c.n = s.n;
    c.beta = 0;
    const double truth = SampledMax(c, /*sphereVolume=*/false, rng, 200000);
    const float bound = SphereBound(c.g, c.x, c.n);
    ASSERT_GT(truth, 0);
    EXPECT_GE(bound, truth);
    EXPECT_LE(bound, s.atMost * truth) << "bound " << bound << ", sampled maximum " << truth;
  }
}

#if defined(LCGI_LANES16)
TEST(Bounds, SixteenLanesMatchScalar) {
  Rng rng(99);
  for (int i = 0; i < 20000; ++i) {
    const Case c = RandomCase(rng, i % 2 == 0);
    alignas(64) float px[16], py[16], pz[16], nx[16], ny[16], nz[16], s[16], b[16], e[16];
    Vec3 xs[16], ns[16];
    for (int k = 0; k < 16; ++k) {
      xs[k] = k == 0 ? c.x : Vec3{rng.NextFloat(), rng.NextFloat(), rng.NextFloat()} * 2.0f;
      ns[k] = k == 0 ? c.n : UniformSphere(rng);
      px[k] = xs[k].x, py[k] = xs[k].y, pz[k] = xs[k].z;
      nx[k] = ns[k].x, ny[k] = ns[k].y, nz[k] = ns[k].z;
    }
    using lanes::F16;
    const F16 X = F16::Load(px), Y = F16::Load(py), Z = F16::Load(pz);
    const F16 NX = F16::Load(nx), NY = F16::Load(ny), NZ = F16::Load(nz);
    bounds::Sphere<F16>(c.g, X, Y, Z, NX, NY, NZ).Store(s);
    bounds::Box<F16>(c.g, X, Y, Z, NX, NY, NZ).Store(b);
    bounds::LightMG<F16>(c.g.centre, c.g.axis, X, Y, Z, NX, NY, NZ).Store(e);
    for (int k = 0; k < 16; ++k) {
      const float ss = SphereBound(c.g, xs[k], ns[k]), bb = BoxBound(c.g, xs[k], ns[k]);
      const float ee = bounds::LightMG<float>(c.g.centre, c.g.axis, xs[k].x, xs[k].y, xs[k].z,
                                              ns[k].x, ns[k].y, ns[k].z);
      auto near = [](float a, float b) {
        // Refined hardware reciprocals: equal to ~1e-6, except close to a sphere (huge bounds)
        return std::isinf(b) ? a == b : std::fabs(a - b) <= 1e-3f * b + 1e-7f;
      };
      EXPECT_TRUE(near(s[k], ss)) << s[k] << " vs " << ss;
      EXPECT_TRUE(near(b[k], bb)) << b[k] << " vs " << bb;
      EXPECT_TRUE(near(e[k], ee)) << e[k] << " vs " << ee;
    }
    // Lane 0 is the case's receiver: the 16-wide bound is never below the sampled maximum.
    const double truth = SampledMax(c, i % 2 == 0, rng, 96);
    // (Where it is 0, the plane and cone tests: at most a light at grazing incidence.)
    const float bound = i % 2 == 0 ? s[0] : b[0];
    if (bound == 0)
      EXPECT_LT(truth, 1e-9) << "case " << i;
    else
      EXPECT_GE(bound, truth) << "case " << i;
#if !defined(__AVX512F__)
    // AVX2: the cut loop takes the bounds 8 lanes at a time; the same instructions per lane,
    // so the same bits as 16 wide.
    using lanes::F8;
    for (int h = 0; h < 2; ++h) {
      alignas(32) float s8[8], b8[8];
      const auto half = [&](const float* v) { return F8(_mm256_loadu_ps(v + 8 * h)); };
      _mm256_store_ps(
          s8,
          bounds::Sphere<F8>(c.g, half(px), half(py), half(pz), half(nx), half(ny), half(nz)).v);
      _mm256_store_ps(
          b8, bounds::Box<F8>(c.g, half(px), half(py), half(pz), half(nx), half(ny), half(nz)).v);
      for (int k = 0; k < 8; ++k) {
        EXPECT_EQ(std::bit_cast<uint32_t>(s8[k]), std::bit_cast<uint32_t>(s[8 * h + k]));
        EXPECT_EQ(std::bit_cast<uint32_t>(b8[k]), std::bit_cast<uint32_t>(b[8 * h + k]));
      }
    }
#endif
  }
}
#endif

}  // namespace
}  // namespace lcgi
