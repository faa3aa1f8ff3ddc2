// Point-set lookup: brute-force nearest, exact values at points, linear fields, thin walls.
#include "lcgi/runtime/pointset.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <vector>

#include "lcgi/util/rng.h"
#include "lcgi/util/sampling.h"

namespace lcgi {
namespace {

// A jittered grid of points (spacing h, jitter 0.3 h) on the square [-1, 1]^2 of a plane through
// `centre` spanned by the frame's x and y, normal frame.z; Poisson radius 0.4 h (the minimum
// distance of the jittered grid).
std::vector<SurfacePoint> PlanePoints(const Frame& frame, Vec3 centre, float h, Rng& rng) {
  std::vector<SurfacePoint> points;
  const int n = static_cast<int>(std::lround(2 / h));
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) {
      const float u = -1 + i * h + 0.3f * h * (rng.NextFloat() - 0.5f);
      const float v = -1 + j * h + 0.3f * h * (rng.NextFloat() - 0.5f);
      SurfacePoint p;
      p.position = centre + frame.x * u + frame.y * v;
      p.normal = frame.z;
      p.albedo = Rgb(0.5f);
      p.radius = 0.7f * h;
      points.push_back(p);
    }
  return points;
}

TEST(PointGrid, NearestMatchesBruteForce) {
  Rng rng(1);
  std::vector<Vec3> points(2000);
  for (Vec3& p : points) p = {4 * rng.NextFloat(), rng.NextFloat(), 2 * rng.NextFloat() - 1};
  points[17] = {kInfinity, 0, 0};  // ignored
  const PointGrid grid(points, 0);
  for (int q = 0; q < 3000; ++q) {
    // Inside, near and far outside the points' box.
    const float spread = q < 1000 ? 1.0f : (q < 2000 ? 2.0f : 20.0f);
    const Vec3 p =
        Vec3(2, 0.5f, 0) +
        (Vec3(rng.NextFloat(), rng.NextFloat(), rng.NextFloat()) - Vec3(0.5f)) * (4 * spread);
    const float limit = q % 3 == 0 ? 0.3f : kInfinity;
    int best = -1;
    float bestD = limit * limit;
    for (size_t i = 0; i < points.size(); ++i)
      if (IsFinite(points[i]) && i % 5 != 0 && LengthSquared(points[i] - p) < bestD)
        bestD = LengthSquared(points[i] - p), best = static_cast<int>(i);
    const int got = grid.Nearest(
        p, [](uint32_t i) { return i % 5 != 0; }, limit);
    ASSERT_EQ(got >= 0, best >= 0) << q;
    if (best >= 0) {
      EXPECT_EQ(LengthSquared(points[got] - p), bestD) << q;
    }
  }
}

TEST(PointSet, NearestMatchesBruteForceWithNormals) {
  Rng rng(2);
  std::vector<SurfacePoint> points(3000);
  for (SurfacePoint& s : points) {
    s.position = {rng.NextFloat(), rng.NextFloat(), 0.3f * rng.NextFloat()};
    s.normal = UniformSphere(rng);
    s.radius = 0.01f;
  }
  const PointSet set(points);
  for (int q = 0; q < 2000; ++q) {
    const Vec3 p = Vec3(rng.NextFloat(), rng.NextFloat(), rng.NextFloat()) * 1.6f - Vec3(0.3f);
    const Vec3 n = UniformSphere(rng);
    int best = -1;
    float bestD = kInfinity;
    for (size_t i = 0; i < points.size(); ++i)
      if (Dot(points[i].normal, n) > set.options().minNormalDot &&
          LengthSquared(points[i].position - p) < bestD)
        bestD = LengthSquared(points[i].position - p), best = static_cast<int>(i);
    const int got = set.Nearest(p, n);
    ASSERT_GE(got, 0);
    EXPECT_EQ(LengthSquared(points[got].position - p), bestD) << q;
    EXPECT_GT(Dot(points[got].normal, n), set.options().minNormalDot);
    (void)best;
  }
}

// 2000 points in the unit cube with random normals (Poisson radius 5 cm) and random values.
void RandomCloud(Rng& rng, std::vector<SurfacePoint>& points, std::vector<Rgb>& values) {
  points.assign(2000, SurfacePoint{});
  values.resize(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    points[i].position = {rng.NextFloat(), rng.NextFloat(), rng.NextFloat()};
    points[i].normal = UniformSphere(rng);
    points[i].radius = 0.05f;
    values[i] = {rng.NextFloat(), rng.NextFloat(), rng.NextFloat()};
  }
}

TEST(PointSet, ExactValueAtEveryPoint) {
  Rng rng(3);
  std::vector<SurfacePoint> points;
  std::vector<Rgb> values;
  RandomCloud(rng, points, values);
  const PointSet set(points);
  const PointSet::GridValues laidOut = set.Layout(values);
  int interpolated = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    const Rgb v = set.Interpolate(points[i].position, points[i].normal, values);
    EXPECT_EQ(v, values[i]) << i;
    EXPECT_EQ(set.Interpolate(points[i].position, points[i].normal, laidOut), values[i]) << i;
    // Elsewhere too, both ways of passing the values agree (to the rounding of the sums).
    const Vec3 q = points[i].position + UniformSphere(rng) * 0.03f;
    const Rgb a = set.Interpolate(q, points[i].normal, values);
    const Rgb b = set.Interpolate(q, points[i].normal, laidOut);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(a[c], b[c], 1e-5f * std::max(1.0f, a[c])) << i;
    interpolated += a != values[i];
  }
  EXPECT_GT(interpolated, 1000);  // most of the off-point queries mix several points
  // Values laid out by another point set are refused (black), not misread.
  const PointSet other(std::span<const SurfacePoint>(points).first(100));
  EXPECT_TRUE(
      set.Interpolate(points[0].position, points[0].normal, other.Layout(values)).IsBlack());
  // Also one of the same points (same size, same grid).
  const PointSet twin(points);
  EXPECT_EQ(twin.GridEntries(), set.GridEntries());
  EXPECT_TRUE(set.Interpolate(points[0].position, points[0].normal, twin.Layout(values)).IsBlack());
  EXPECT_EQ(twin.Interpolate(points[0].position, points[0].normal, twin.Layout(values)), values[0]);
}

TEST(PointSet, BatchEqualsOneByOne) {
  // Points in a box with random normals, and a plane of points (the renderer's flat walls).
  Rng rng(8);
  std::vector<SurfacePoint> points =
      PlanePoints(Frame::FromZ({0, 1, 0}), {0.5f, 0, 0.5f}, 0.02f, rng);
  const size_t plane = points.size();
  for (int i = 0; i < 3000; ++i) {
    SurfacePoint s;
    s.position = {rng.NextFloat(), 0.05f + rng.NextFloat(), rng.NextFloat()};
    s.normal = UniformSphere(rng);
    s.radius = 0.03f;
    points.push_back(s);
  }
  std::vector<Rgb> values(points.size());
  for (Rgb& v : values) v = {rng.NextFloat(), rng.NextFloat(), rng.NextFloat()};
  const PointSet set(points);
  const PointSet::GridValues laidOut = set.Layout(values);
  int mixed = 0, fallback = 0;
  for (int batch = 0; batch < 3000; ++batch) {
    // A cluster of queries, as the hits of one packet: mostly in one grid cell, sometimes
    // across cells; some at points themselves (their values exactly), some outside the grid
    // (black), some with normals that agree with nothing nearby; batches of other sizes too.
    const size_t count = batch % 10 == 0 ? 1 + rng.NextBelow(40) : 16;
    const bool onPlane = batch % 2 == 0;
    const Vec3 centre = onPlane ? Vec3(rng.NextFloat(), 0, rng.NextFloat())
                                : Vec3(rng.NextFloat(), 0.05f + rng.NextFloat(), rng.NextFloat());
    const float spread = batch % 3 == 0 ? 0.2f : 0.01f;
    std::vector<Vec3> p(count), n(count);
    std::vector<int> at(count, -1);  // the point a query is at, or -2 for far away
    for (size_t i = 0; i < count; ++i) {
      const uint32_t kind = rng.NextBelow(10);
      if (kind == 0) {
        at[i] =
            static_cast<int>(rng.NextBelow(static_cast<uint32_t>(onPlane ? plane : points.size())));
        p[i] = points[at[i]].position, n[i] = points[at[i]].normal;
      } else if (kind == 1) {
        p[i] = {1000, 0, 0}, n[i] = {0, 1, 0}, at[i] = -2;
      } else {
        p[i] = centre + Vec3(rng.NextFloat() - 0.5f, 0, rng.NextFloat() - 0.5f) * spread;
        if (!onPlane) p[i].y += (rng.NextFloat() - 0.5f) * spread;
        n[i] = onPlane && kind < 8 ? Vec3(0, 1, 0) : UniformSphere(rng);
      }
    }
    std::vector<Rgb> out(count, Rgb(-1));
    set.InterpolateBatch(p, n, laidOut, out);
    // The batch's weights (a renderer's plan) give the same values.
    std::vector<uint32_t> index, ends{0};
    std::vector<float> weight;
    set.InterpolationWeightsBatch(p, n, index, weight, ends);
    ASSERT_EQ(ends.size(), count + 1);
    for (size_t i = 0; i < count; ++i) {
      Rgb planned;
      for (uint32_t k = ends[i]; k < ends[i + 1]; ++k) planned += values[index[k]] * weight[k];
      for (int c = 0; c < 3; ++c)
        ASSERT_NEAR(planned[c], out[i][c], 1e-5f * std::max(1.0f, out[i][c])) << batch << " " << i;
    }
    for (size_t i = 0; i < count; ++i) {
      const Rgb one = set.Interpolate(p[i], n[i], laidOut);
      if (at[i] >= 0) {
        ASSERT_EQ(out[i], values[at[i]]) << batch << " " << i;
      } else if (at[i] == -2) {
        ASSERT_TRUE(out[i].IsBlack()) << batch << " " << i;
      }
      for (int c = 0; c < 3; ++c)
        ASSERT_NEAR(out[i][c], one[c], 1e-5f * std::max(1.0f, one[c])) << batch << " " << i;
      if (at[i] == -1) {
        const int j = set.Nearest(p[i], n[i]);
        (j >= 0 && one == values[j] ? fallback : mixed) += 1;
      }
    }
  }
  // Both kinds of other answers were compared: mixtures, and the fallback's nearest point.
  EXPECT_GT(mixed, 10000);
  EXPECT_GT(fallback, 100);
  // Values laid out by another point set: black, as one by one.
  const PointSet other(std::span<const SurfacePoint>(points).first(100));
  const Vec3 p[2] = {points[0].position, points[1].position};
  const Vec3 n[2] = {points[0].normal, points[1].normal};
  Rgb out[2];
  set.InterpolateBatch(p, n, other.Layout(values), out);
  EXPECT_TRUE(out[0].IsBlack() && out[1].IsBlack());
}

// The weights of a lookup (for a renderer's plan) give its interpolation: exact values at
// points, nothing (black) far away, the fallback's point, a mixture elsewhere; for another
// normal exponent too.
TEST(PointSet, WeightsGiveTheInterpolation) {
  Rng rng(9);
  std::vector<SurfacePoint> points;
  std::vector<Rgb> values;
  RandomCloud(rng, points, values);
  for (const float exponent : {2.0f, 3.0f}) {
    PointSetOptions options;
    options.normalExponent = exponent;
    const PointSet set(points, options);
    int mixed = 0, single = 0, none = 0;
    for (int q = 0; q < 6000; ++q) {
      const size_t j = rng.NextBelow(static_cast<uint32_t>(points.size()));
      Vec3 p = points[j].position, n = points[j].normal;
      if (q % 3 == 1) p = p + UniformSphere(rng) * 0.03f;
      if (q % 3 == 2) p = p + UniformSphere(rng) * 0.03f, n = UniformSphere(rng);
      if (q % 50 == 0) p = {1000, 0, 0};
      std::vector<uint32_t> index;
      std::vector<float> weight;
      set.InterpolationWeights(p, n, index, weight);
      Rgb e;
      for (size_t k = 0; k < index.size(); ++k) e += values[index[k]] * weight[k];
      const Rgb one = set.Interpolate(p, n, values);
      for (int c = 0; c < 3; ++c) ASSERT_NEAR(e[c], one[c], 1e-5f) << q;
      if (q % 3 == 0 && q % 50 != 0) {
        ASSERT_EQ(index.size(), 1u);
        EXPECT_EQ(index[0], j);
        EXPECT_EQ(weight[0], 1.0f);
      }
      (index.size() > 1 ? mixed : index.size() == 1 ? single : none) += 1;
    }
    EXPECT_GT(mixed, 1000);
    EXPECT_GT(none, 50);  // the far queries
    EXPECT_GT(single, 2000);
  }
}

TEST(PointSet, LinearFieldOnAPlaneIsReproduced) {
  Rng rng(4);
  const float h = 0.02f;
  for (const Vec3 normal : {Vec3(0, 0, 1), Normalize(Vec3(0.3f, -0.5f, 0.8f))}) {
    const Frame frame = Frame::FromZ(normal);
    const Vec3 centre(0.2f, -0.1f, 0.5f);
    const std::vector<SurfacePoint> points = PlanePoints(frame, centre, h, rng);
    // f = 1 + 0.5 u - 0.3 v: gradient 0.58 per m.
    auto field = [&](Vec3 p) {
      const Vec3 l = frame.ToLocal(p - centre);
      return 1 + 0.5f * l.x - 0.3f * l.y;
    };
    std::vector<Rgb> values;
    for (const SurfacePoint& s : points) values.push_back(Rgb(field(s.position)));
    const PointSet set(points);
    const PointSet::GridValues laidOut = set.Layout(values);  // the renderer's form
    float worst = 0;
    for (int q = 0; q < 5000; ++q) {
      const Vec3 p = centre + frame.x * (1.6f * rng.NextFloat() - 0.8f) +
                     frame.y * (1.6f * rng.NextFloat() - 0.8f);
      const float a = set.Interpolate(p, normal, values).g;
      const float b = set.Interpolate(p, normal, laidOut).g;
      EXPECT_NEAR(a, b, 1e-5f * std::abs(a)) << "the two forms disagree at " << p.x << " " << p.y;
      worst = std::max({worst, std::abs(a - field(p)), std::abs(b - field(p))});
    }
    // Shepard interpolation is not linear-exact; its error is a fraction of gradient x spacing.
    EXPECT_LT(worst, 0.4f * 0.58f * h);
    std::printf(
        "{\"test\": \"pointset_linear_field\", \"max_error\": %.2e, \"gradient_x_h\": %.2e}\n",
        worst, 0.58 * h);
  }
}

TEST(PointSet, ThinWallNeverLeaks) {
  // A 1 mm wall: the bottom face (z = 0, normal -z) is red, the top face (z = 1 mm, normal +z)
  // is blue. Receivers on either face, anywhere, with tilted normals too, see only their side.
  Rng rng(5);
  const float h = 0.02f;
  std::vector<SurfacePoint> points = PlanePoints(Frame::FromZ({0, 0, -1}), {0, 0, 0}, h, rng);
  const size_t bottom = points.size();
  const std::vector<SurfacePoint> top = PlanePoints(Frame::FromZ({0, 0, 1}), {0, 0, 1e-3f}, h, rng);
  points.insert(points.end(), top.begin(), top.end());
  std::vector<Rgb> values(points.size());
  for (size_t i = 0; i < points.size(); ++i) values[i] = i < bottom ? Rgb(1, 0, 0) : Rgb(0, 0, 1);
  const PointSet set(points);
  const PointSet::GridValues laidOut = set.Layout(values);  // the renderer's form
  int checked = 0;
  for (int q = 0; q < 20000; ++q) {
    const bool onTop = q % 2 == 0;
    // Anywhere over the wall and a little beyond its edges, on the face or inside the wall.
    const float depth = q % 4 < 2 ? 4e-4f * rng.NextFloat() : 0.0f;
    const float z = onTop ? 1e-3f - depth : depth;
    const Vec3 p(2.2f * rng.NextFloat() - 1.1f, 2.2f * rng.NextFloat() - 1.1f, z);
    Vec3 n(0, 0, onTop ? 1.0f : -1.0f);
    if (q % 3 == 0) n = Normalize(n + UniformSphere(rng) * 0.5f);
    for (const Rgb v : {set.Interpolate(p, n, values), set.Interpolate(p, n, laidOut)}) {
      if (onTop) {
        EXPECT_EQ(v.r, 0) << "red leaked to the top at " << p.x << " " << p.y;
      } else {
        EXPECT_EQ(v.b, 0) << "blue leaked to the bottom at " << p.x << " " << p.y;
      }
    }
    const int j = set.Nearest(p, n);
    ASSERT_GE(j, 0);
    EXPECT_EQ(static_cast<size_t>(j) >= bottom, onTop);
    ++checked;
  }
  EXPECT_EQ(checked, 20000);
}

TEST(PointSet, FallbackAndEdgeCases) {
  const PointSet empty(std::span<const SurfacePoint>{});
  EXPECT_EQ(empty.Nearest({0, 0, 0}, {0, 0, 1}), -1);
  EXPECT_TRUE(empty.Interpolate({0, 0, 0}, {0, 0, 1}, std::span<const Rgb>{}).IsBlack());
  EXPECT_TRUE(empty.Interpolate({0, 0, 0}, {0, 0, 1}, empty.Layout({})).IsBlack());
  // Two points without a Poisson radius: R = radiusScale x their distance (1 m).
  std::vector<SurfacePoint> points(3);
  points[0].position = {0, 0, 0};
  points[1].position = {1, 0, 0};
  points[2].position = {kInfinity, 0, 0};  // ignored
  for (SurfacePoint& s : points) s.normal = {0, 0, 1};
  const std::vector<Rgb> values = {Rgb(1), Rgb(3), Rgb(100)};
  const PointSet set(points);
  EXPECT_FLOAT_EQ(set.InterpolationRadius(0), set.options().radiusScale);
  // Halfway: equal weights.
  EXPECT_NEAR(set.Interpolate({0.5f, 0, 0}, {0, 0, 1}, values).g, 2.0f, 1e-5f);
  // Beyond every R (2.5 m) but within the fallback radius: the nearest point.
  EXPECT_EQ(set.Interpolate({-3, 0, 0}, {0, 0, 1}, values), Rgb(1));
  // Disagreeing normal: nothing (black), never the other side.
  EXPECT_TRUE(set.Interpolate({0.2f, 0, 0}, {0, 0, -1}, values).IsBlack());
  EXPECT_EQ(set.Nearest({0.2f, 0, 0}, {0, 0, -1}), -1);
  // Far away: black.
  EXPECT_TRUE(set.Interpolate({1000, 0, 0}, {0, 0, 1}, values).IsBlack());
  EXPECT_EQ(set.Nearest({1000, 0, 0}, {0, 0, 1}), 1);
}

// Speed for the report (not a pass/fail check): run with --gtest_also_run_disabled_tests.
TEST(PointSetBench, DISABLED_QueryTimes) {
  // 100k points on the six walls of a 4 x 3 x 5 room, queries at random wall positions.
  Rng rng(6);
  struct Wall {
    Vec3 origin, e1, e2, normal;
  };
  const Wall walls[] = {
      {{0, 0, 0}, {4, 0, 0}, {0, 0, 5}, {0, 1, 0}}, {{0, 3, 0}, {4, 0, 0}, {0, 0, 5}, {0, -1, 0}},
      {{0, 0, 0}, {0, 3, 0}, {0, 0, 5}, {1, 0, 0}}, {{4, 0, 0}, {0, 3, 0}, {0, 0, 5}, {-1, 0, 0}},
      {{0, 0, 0}, {4, 0, 0}, {0, 3, 0}, {0, 0, 1}}, {{0, 0, 5}, {4, 0, 0}, {0, 3, 0}, {0, 0, -1}}};
  auto sample = [&](Vec3& p, Vec3& n) {
    const Wall& w = walls[rng.NextBelow(6)];
    p = w.origin + w.e1 * rng.NextFloat() + w.e2 * rng.NextFloat();
    n = w.normal;
  };
  std::vector<SurfacePoint> points(100000);
  for (SurfacePoint& s : points) {
    sample(s.position, s.normal);
    s.radius = 0.025f;  // 94 m^2 / 100k points: mean spacing about 3 cm
  }
  std::vector<Rgb> values(points.size(), Rgb(1));
  float sink = 0;
  for (const float cellScale : {1.0f, 1.5f, 2.0f}) {
    PointSetOptions options;
    options.cellScale = cellScale;
    const auto t0 = std::chrono::steady_clock::now();
    const PointSet set(points, options);
    const double buildMs =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    // Random order (cache-unfriendly) and image order (4 x 4 blocks of a 408 x 408 grid over a
    // third of each wall's sides in turn, as the renderer's packets of pixels would hit it: 4
    // pixels about a fifth of R, as at 1280 x 720 on colourful with 20k points).
    constexpr int kQueries = 1000000;
    std::vector<Vec3> qp(kQueries), qn(kQueries);
    for (int q = 0; q < kQueries; ++q) sample(qp[q], qn[q]);
    std::vector<Vec3> ip, in;
    for (const Wall& w : walls)
      for (int i0 = 0; i0 < 408; i0 += 4)
        for (int j0 = 0; j0 < 408; j0 += 4)
          for (int i = i0; i < i0 + 4; ++i)
            for (int j = j0; j < j0 + 4; ++j) {
              ip.push_back(w.origin + w.e1 * ((i + 0.5f) / 1224) + w.e2 * ((j + 0.5f) / 1224));
              in.push_back(w.normal);
            }
    const PointSet::GridValues laidOut = set.Layout(values);
    // Thread CPU time: less disturbed by other processes on a shared machine than wall time.
    auto cpuNow = [] {
      timespec ts;
      clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
      return ts.tv_sec * 1e9 + ts.tv_nsec;
    };
    auto timeNs = [&](const std::vector<Vec3>& p, const std::vector<Vec3>& n, int mode) {
      const double t = cpuNow();
      if (mode == 3) {  // batches of 16 consecutive queries
        Rgb out[16];
        for (size_t q = 0; q + 16 <= p.size(); q += 16) {
          set.InterpolateBatch(std::span(&p[q], 16), std::span(&n[q], 16), laidOut, out);
          sink += out[0].g;
        }
        return (cpuNow() - t) / static_cast<double>(p.size());
      }
      for (size_t q = 0; q < p.size(); ++q)
        sink += mode == 0   ? set.Interpolate(p[q], n[q], values).g
                : mode == 1 ? set.Interpolate(p[q], n[q], laidOut).g
                            : static_cast<float>(set.Nearest(p[q], n[q]));
      return (cpuNow() - t) / static_cast<double>(p.size());
    };
    for (const bool coherent : {false, true}) {
      const double interpNs = coherent ? timeNs(ip, in, 0) : timeNs(qp, qn, 0);
      const double orderedNs = coherent ? timeNs(ip, in, 1) : timeNs(qp, qn, 1);
      const double nearestNs = coherent ? timeNs(ip, in, 2) : timeNs(qp, qn, 2);
      const double batchNs = coherent ? timeNs(ip, in, 3) : timeNs(qp, qn, 3);
      std::printf(
          "{\"bench\": \"pointset\", \"points\": %zu, \"order\": \"%s\", \"build_ms\": %.1f, "
          "\"interpolate_ns\": %.1f, \"interpolate_laidout_ns\": %.1f, "
          "\"interpolate_batch_ns\": %.1f, \"nearest_ns\": %.1f, \"cell_m\": %.3f, "
          "\"grid_entries\": %zu, \"threads\": 1}\n",
          points.size(), coherent ? "image" : "random", buildMs, interpNs, orderedNs, batchNs,
          nearestNs, set.cellSize(), set.GridEntries());
    }
  }
  EXPECT_NE(sink, -1.0f);
}

}  // namespace
}  // namespace lcgi
