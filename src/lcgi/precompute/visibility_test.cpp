#include "lcgi/precompute/visibility.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <numeric>

#include "lcgi/precompute/dartthrower.h"
#include "lcgi/precompute/lighttree.h"
#include "lcgi/precompute/testscenes.h"
#include "lcgi/util/rng.h"

namespace lcgi {
namespace {

std::vector<SurfacePoint> Darts(const RayTracer& tracer, float radius, uint64_t seed) {
  DartSourceOptions so;
  so.seed = seed;
  DartOptions o;
  o.seed = seed;
  return ThrowDarts(tracer, MakeDartSources(tracer, so), radius, o).points;
}

// Facing as the brief states it, recomputed here: both cosines above the margin.
bool FacingReference(const SurfacePoint& p, const SurfacePoint& v) {
  const Vec3 d = v.position - p.position;
  const float l = Length(d);
  return Dot(p.normal, d) / l > kMinFacingCos && Dot(v.normal, -d) / l > kMinFacingCos;
}

TEST(Visibility, FacingAgreesWithTheCosines) {
  Rng rng(3);
  int disagreements = 0;
  for (int i = 0; i < 100000; ++i) {
    auto unit = [&] {
      return Normalize(
          Vec3(rng.NextFloat() - 0.5f, rng.NextFloat() - 0.5f, rng.NextFloat() - 0.5f));
    };
    SurfacePoint p, v;
    p.position = Vec3(rng.NextFloat(), rng.NextFloat(), rng.NextFloat()) * 4.0f;
    v.position = Vec3(rng.NextFloat(), rng.NextFloat(), rng.NextFloat()) * 4.0f;
    p.normal = unit(), v.normal = unit();
    disagreements += Facing(p.position, p.normal, v.position, v.normal) != FacingReference(p, v);
  }
  EXPECT_LE(disagreements, 2);  // only ties at the margin may round differently
  // Points on one plane never face each other.
  EXPECT_FALSE(Facing({0.3f, 0, 0.1f}, {0, 1, 0}, {2.7f, 0, 3.9f}, {0, 1, 0}));
  EXPECT_TRUE(Facing({0, 0, 0}, {0, 1, 0}, {1, 1, 0}, {-1, 0, 0}));
  EXPECT_FALSE(Facing({0, 0, 0}, {0, 1, 0}, {1, 1, 0}, {1, 0, 0}));
}

TEST(Visibility, InsideASphereEveryFacingPairIsVisible) {
  const Scene scene = testscenes::SphereInterior(1.0f, 3);
  const RayTracer tracer(scene);
  const std::vector<SurfacePoint> points = Darts(tracer, 0.15f, 1);
  const std::vector<SurfacePoint> vpls = Darts(tracer, 0.4f, 2);
  ASSERT_GT(points.size(), 200u);
  ASSERT_GT(vpls.size(), 30u);
  VisibilityStats stats;
  const BitMatrix m = ComputeVisibility(tracer, points, vpls, {}, {}, &stats);
  ASSERT_EQ(m.rows(), points.size());
  ASSERT_EQ(m.cols(), vpls.size());
  uint64_t facing = 0;
  for (uint32_t r = 0; r < m.rows(); ++r)
    for (uint32_t c = 0; c < m.cols(); ++c) {
      const bool f = Facing(points[r].position, points[r].normal, vpls[c].position, vpls[c].normal);
      facing += f;
      ASSERT_EQ(m.Test(r, c), f) << "point " << r << ", VPL " << c;
    }
  EXPECT_EQ(stats.rays, facing);
  EXPECT_EQ(stats.visible, facing);
  EXPECT_GT(facing, stats.pairs / 2);
}

TEST(Visibility, AWallBetweenTwoRoomsBlocks) {
  const Scene scene = testscenes::TwoRooms();
  const RayTracer tracer(scene);
  const std::vector<SurfacePoint> all = Darts(tracer, 0.2f, 5);
  std::vector<SurfacePoint> a, b;
  for (const SurfacePoint& p : all) (p.position.x < 2.1f ? a : b).push_back(p);
  ASSERT_GT(a.size(), 100u);
  ASSERT_GT(b.size(), 100u);
  const BitMatrix across = ComputeVisibility(tracer, a, b);
  for (uint32_t r = 0; r < across.rows(); ++r)
    ASSERT_FALSE(across.Row(r).AnyInRange(0, across.cols()));
  // Within one (convex) room a pair sees each other iff it faces each other.
  const BitMatrix within = ComputeVisibility(tracer, a, a);
  uint64_t visible = 0;
  for (uint32_t r = 0; r < within.rows(); ++r)
    for (uint32_t c = 0; c < within.cols(); ++c) {
      ASSERT_EQ(within.Test(r, c), Facing(a[r].position, a[r].normal, a[c].position, a[c].normal));
      visible += within.Test(r, c);
    }
  EXPECT_GT(visible, 0u);
}

// The room with its box and a finely tessellated ball (5120 triangles): FineCells marks the
// ball's cells, so that the adaptive method traces some chunks as packets and streams others.
Scene RoomWithBall() {
  Scene s = testscenes::RoomWithBox();
  testscenes::AddMesh(s, MakeSphere(Vec3{1, 1.5f, 3}, 0.6f, 4), Rgb(0.5f), "ball");
  return s;
}

// Every method, and the adaptive one with a packet for any facing lane, for half-filled chunks
// and for full chunks only, gives the bits of single Embree rays built here.
void ExpectBitsOfSingleRays(const Scene& scene, bool fine) {
  const RayTracer tracer(scene);
  const std::vector<SurfacePoint> points = Darts(tracer, 0.15f, 11);
  // The VPLs in the light tree's leaf order, as the pre-process gives them: chunks of 16
  // neighbours, some of them away from the ball.
  const std::vector<SurfacePoint> darts = Darts(tracer, 0.35f, 12);
  std::vector<SurfacePoint> vpls;
  for (const uint32_t i : BuildLightTree(darts, TreeMetric::kSphere).order)
    vpls.push_back(darts[i]);
  VisibilityStats adaptiveStats;
  const BitMatrix adaptive = ComputeVisibility(tracer, points, vpls, {}, {}, &adaptiveStats);
  VisibilityOptions streamOptions;
  streamOptions.method = VisibilityMethod::kStream;
  VisibilityStats streamStats;
  const BitMatrix stream = ComputeVisibility(tracer, points, vpls, streamOptions, {}, &streamStats);
  EXPECT_TRUE(adaptive == stream);
  EXPECT_EQ(streamStats.packetRays, 0u);
  EXPECT_EQ(adaptiveStats.rays, streamStats.rays);
  EXPECT_EQ(adaptiveStats.visible, streamStats.visible);
  // Both branches: chunks traced as packets and rays traced in the stream.
  EXPECT_GT(adaptiveStats.packetRays, adaptiveStats.rays / 4);
  EXPECT_LT(adaptiveStats.packetRays, adaptiveStats.rays);
  for (const uint32_t lanes : {1u, 16u}) {
    VisibilityOptions o;
    o.packetLanes = lanes;
    VisibilityStats st;
    EXPECT_TRUE(ComputeVisibility(tracer, points, vpls, o, {}, &st) == stream) << lanes;
    EXPECT_EQ(st.rays, streamStats.rays);
    if (lanes == 1) {
      // Every chunk with a facing lane is a packet unless its rays pass near the ball.
      if (fine)
        EXPECT_LT(st.packetRays, st.rays);
      else
        EXPECT_EQ(st.packetRays, st.rays);
    }
  }
  const float eps = RayEpsilon(scene);
  Rng rng(17);
  int occluded = 0, visible = 0;
  for (int i = 0; i < 20000; ++i) {
    const uint32_t r = rng.NextBelow(static_cast<uint32_t>(points.size()));
    const uint32_t c = rng.NextBelow(static_cast<uint32_t>(vpls.size()));
    const SurfacePoint& p = points[r];
    const SurfacePoint& v = vpls[c];
    bool expected = false;
    if (Facing(p.position, p.normal, v.position, v.normal)) {
      // The segment between the points offset along their normals (built here, not by
      // ShadowRay).
      Ray ray;
      ray.org = p.position + p.normal * eps;
      const Vec3 d = (v.position + v.normal * eps) - ray.org;
      ray.tfar = Length(d);
      ray.dir = d / ray.tfar;
      expected = !tracer.Occluded(ray);
      (expected ? visible : occluded)++;
    }
    ASSERT_EQ(adaptive.Test(r, c), expected) << "point " << r << ", VPL " << c;
  }
  // The box makes shadows: both outcomes occur.
  EXPECT_GT(occluded, 500);
  EXPECT_GT(visible, 500);
}

TEST(Visibility, BitsAgreeWithSingleEmbreeRays) {
  ExpectBitsOfSingleRays(testscenes::RoomWithBox(), false);
}

TEST(Visibility, BitsAgreeWithSingleEmbreeRaysNearFineGeometry) {
  const Scene scene = RoomWithBall();
  ASSERT_GT(FineCells(scene).fine(), 0u);
  ExpectBitsOfSingleRays(scene, true);
}

TEST(Visibility, SameBitsWithOneOrTwoThreads) {
  const Scene scene = testscenes::RoomWithBox();
  const RayTracer tracer(scene);
  const std::vector<SurfacePoint> points = Darts(tracer, 0.2f, 21);
  const std::vector<SurfacePoint> vpls = Darts(tracer, 0.4f, 22);
  BitMatrix one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = ComputeVisibility(tracer, points, vpls);
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    two = ComputeVisibility(tracer, points, vpls);
  }
  EXPECT_TRUE(one == two);
}

TEST(Visibility, ProgressReachesOne) {
  const Scene scene = testscenes::RoomWithBox();
  const RayTracer tracer(scene);
  const std::vector<SurfacePoint> points = Darts(tracer, 0.3f, 31);
  double last = -1;
  bool monotone = true;
  const BitMatrix m =
      ComputeVisibility(tracer, points, points, {}, [&](std::string_view stage, double f) {
        EXPECT_EQ(stage, "visibility");
        monotone &= f >= last;
        last = f;
      });
  EXPECT_TRUE(monotone);
  EXPECT_EQ(last, 1.0);
}

TEST(Visibility, PermuteColumnsMovesEachColumn) {
  Rng rng(5);
  BitMatrix m(7, 130);
  for (uint32_t r = 0; r < m.rows(); ++r)
    for (uint32_t c = 0; c < m.cols(); ++c) m.Set(r, c, rng.NextFloat() < 0.4f);
  std::vector<uint32_t> order(m.cols());
  std::iota(order.begin(), order.end(), 0u);
  for (uint32_t i = m.cols() - 1; i > 0; --i) std::swap(order[i], order[rng.NextBelow(i + 1)]);
  const BitMatrix p = PermuteColumns(m, order);
  for (uint32_t r = 0; r < m.rows(); ++r)
    for (uint32_t c = 0; c < m.cols(); ++c) ASSERT_EQ(p.Test(r, c), m.Test(r, order[c]));
}

TEST(Visibility, EmptySets) {
  const Scene scene = testscenes::RoomWithBox();
  const RayTracer tracer(scene);
  const std::vector<SurfacePoint> points = Darts(tracer, 0.5f, 41);
  EXPECT_EQ(ComputeVisibility(tracer, points, {}).cols(), 0u);
  EXPECT_EQ(ComputeVisibility(tracer, {}, points).rows(), 0u);
}

}  // namespace
}  // namespace lcgi
