#include "lcgi/precompute/dartthrower.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cstring>

#include "lcgi/precompute/testscenes.h"

namespace lcgi {
namespace {

using testscenes::kBoxLower;
using testscenes::kBoxUpper;
using testscenes::kRoomSize;

PoissonSet Throw(const Scene& scene, float radius, uint64_t seed = 7) {
  const RayTracer tracer(scene);
  DartSourceOptions so;
  so.seed = seed;
  const std::vector<DartSource> sources = MakeDartSources(tracer, so);
  DartOptions o;
  o.seed = seed;
  return ThrowDarts(tracer, sources, radius, o);
}

bool SameBytes(const std::vector<SurfacePoint>& a, const std::vector<SurfacePoint>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(SurfacePoint)) == 0);
}

TEST(DartThrower, PoissonDiscPropertyExceptByTheNormalRule) {
  const Scene scene = testscenes::RoomWithBox();
  const float base = 0.3f;
  const PoissonSet set = Throw(scene, base);
  const DartOptions o;
  ASSERT_GT(set.points.size(), 300u);
  uint32_t closeByNormal = 0;
  for (size_t j = 0; j < set.points.size(); ++j) {
    const SurfacePoint& q = set.points[j];
    EXPECT_GE(q.radius, o.minRadiusScale * base * 0.999f);
    EXPECT_LE(q.radius, base);
    EXPECT_NEAR(Length(q.normal), 1.0f, 1e-4f);
    // Each point lies outside the disc of every earlier point with a similar normal.
    for (size_t i = 0; i < j; ++i) {
      const SurfacePoint& p = set.points[i];
      if (Length(q.position - p.position) >= p.radius) continue;
      EXPECT_LT(Dot(p.normal, q.normal), o.creaseCos) << "points " << i << " and " << j;
      ++closeByNormal;
    }
  }
  // Corners and the box's edges make some close pairs of different normals.
  EXPECT_GT(closeByNormal, 0u);
  EXPECT_GT(set.stats.byNormalRule, 0u);
}

// Distance from a point on a wall of the empty room to the nearest other wall.
float DistanceToOtherWall(const SurfacePoint& p) {
  float d = kInfinity;
  for (int k = 0; k < 3; ++k)
    if (std::abs(p.normal[k]) < 0.5f)
      d = std::min(d, std::min(p.position[k], kRoomSize[k] - p.position[k]));
  return d;
}

TEST(DartThrower, DensityRisesNearCorners) {
  const Scene scene = testscenes::RoomWithBox(/*withBox=*/false);
  const float base = 0.2f;
  const PoissonSet set = Throw(scene, base);
  // Bands along the room's edges (within w of another wall) against the middle of the walls
  // (farther than D from every other wall, beyond the reach of the AO rays, 3 base radii).
  const float w = 0.5f * base, D = 1.0f;
  double nearArea = 0, farArea = 0;
  for (int axis = 0; axis < 3; ++axis) {
    const float a = kRoomSize[(axis + 1) % 3], b = kRoomSize[(axis + 2) % 3];
    nearArea += 2 * (a * b - (a - 2 * w) * (b - 2 * w));
    farArea += 2 * (a - 2 * D) * (b - 2 * D);
  }
  double nearCount = 0, farCount = 0;
  for (const SurfacePoint& p : set.points) {
    const float d = DistanceToOtherWall(p);
    nearCount += d < w;
    farCount += d > D;
  }
  const double nearDensity = nearCount / nearArea, farDensity = farCount / farArea;
  ASSERT_GT(farCount, 100);
  // Full occlusion halves the radius of an edge point's hemisphere: expect about twice the
  // density there; the normal rule adds points right at the edges.
  EXPECT_GT(nearDensity, 1.4 * farDensity) << nearDensity << " vs " << farDensity;
  RecordProperty("near_over_far_density", std::to_string(nearDensity / farDensity));
}

TEST(DartThrower, DensityRisesWhereTheBoxTouchesTheFloor) {
  const Scene scene = testscenes::RoomWithBox();
  const float base = 0.2f;
  const PoissonSet set = Throw(scene, base);
  // Floor points in a ring around the box (within w of it) against floor points far from the
  // box and from the walls.
  const float w = 0.5f * base;
  double ringCount = 0, farCount = 0;
  for (const SurfacePoint& p : set.points) {
    if (p.normal.y < 0.99f || p.position.y > 1e-3f) continue;
    const float dx = std::max({kBoxLower.x - p.position.x, p.position.x - kBoxUpper.x, 0.0f});
    const float dz = std::max({kBoxLower.z - p.position.z, p.position.z - kBoxUpper.z, 0.0f});
    const float dBox = std::max(dx, dz);
    const float dWall = std::min(
        {p.position.x, p.position.z, kRoomSize.x - p.position.x, kRoomSize.z - p.position.z});
    if (dBox > 0 && dBox < w) ringCount += 1;
    if (dBox > 0.6f && dWall > 0.6f) farCount += 1;
  }
  // Beyond 0.6 m (the AO rays' length) of the box and the walls: [0.6, 3.4]^2 minus [0.9, 3.1]^2.
  const double ringArea = (1 + 2 * w) * (1 + 2 * w) - 1;
  const double farArea = 2.8 * 2.8 - 2.2 * 2.2;
  ASSERT_GT(farCount, 10);
  const double ringDensity = ringCount / ringArea, farDensity = farCount / farArea;
  EXPECT_GT(ringDensity, 1.4 * farDensity) << ringDensity << " vs " << farDensity;
}

TEST(DartThrower, NothingInsideTheSolidBoxOrOutsideTheRoom) {
  const Scene scene = testscenes::RoomWithBox();
  const PoissonSet set = Throw(scene, 0.15f);
  ASSERT_GT(set.points.size(), 1000u);
  const Vec3 boxCentre = (kBoxLower + kBoxUpper) * 0.5f;
  const float eps = 1e-4f;
  size_t onBox = 0;
  for (const SurfacePoint& p : set.points) {
    const Vec3 x = p.position;
    // Within the room, never strictly inside the box.
    EXPECT_TRUE((Bounds3{Vec3(0.0f), kRoomSize}.Contains(x, eps)));
    const bool inside = x.x > kBoxLower.x + eps && x.x < kBoxUpper.x - eps &&
                        x.y > kBoxLower.y + eps && x.y < kBoxUpper.y - eps &&
                        x.z > kBoxLower.z + eps && x.z < kBoxUpper.z - eps;
    EXPECT_FALSE(inside) << x.x << " " << x.y << " " << x.z;
    // On the box: the normal points out of it, with the box's albedo. On the room: inwards.
    if ((Bounds3{kBoxLower, kBoxUpper}.Contains(x, eps)) && x.y > eps) {
      ++onBox;
      EXPECT_GT(Dot(p.normal, x - boxCentre), 0);
      EXPECT_EQ(p.albedo, Rgb(0.8f, 0.2f, 0.2f));
    } else {
      EXPECT_GT(Dot(p.normal, Vec3(2, 1.5f, 2) - x), 0);
      EXPECT_EQ(p.albedo, Rgb(0.5f));
    }
  }
  EXPECT_GT(onBox, 50u);
}

TEST(DartThrower, SameSeedSameBytesWithOneOrTwoThreads) {
  const Scene scene = testscenes::RoomWithBox();
  PoissonSet one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = Throw(scene, 0.25f, 99);
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    two = Throw(scene, 0.25f, 99);
  }
  EXPECT_GT(one.points.size(), 100u);
  EXPECT_TRUE(SameBytes(one.points, two.points));
  EXPECT_EQ(one.stats.darts, two.stats.darts);
  const PoissonSet other = Throw(scene, 0.25f, 100);
  EXPECT_FALSE(SameBytes(one.points, other.points));
}

TEST(DartThrower, TargetCountIsMet) {
  const Scene scene = testscenes::RoomWithBox();
  const RayTracer tracer(scene);
  const std::vector<DartSource> sources = MakeDartSources(tracer, {});
  DartOptions o;
  for (uint32_t target : {150u, 2500u}) {
    const PoissonSet set = ThrowDartsForCount(tracer, sources, target, o);
    EXPECT_NEAR(static_cast<double>(set.points.size()), target, 2 * o.countTolerance * target);
  }
}

TEST(DartThrower, ThinWallGetsPointsOnBothSides) {
  // A zero-thickness quad across the room, lit from one side only by a light; particles bounce
  // around it, so both of its sides get points, closer to each other than the radius.
  Scene scene = testscenes::RoomWithBox(false);
  testscenes::AddMesh(scene,
                      MakeQuad({Vec3{2, 0.5f, 0.5f}, Vec3{2, 0.5f, 3.5f}, Vec3{2, 2.5f, 3.5f},
                                Vec3{2, 2.5f, 0.5f}}),
                      Rgb(0.3f), "panel");
  const PoissonSet set = Throw(scene, 0.25f);
  size_t left = 0, right = 0;
  for (const SurfacePoint& p : set.points)
    if (std::abs(p.position.x - 2) < 1e-4f && p.albedo == Rgb(0.3f)) {
      EXPECT_NEAR(std::abs(p.normal.x), 1.0f, 1e-5f);
      (p.normal.x < 0 ? left : right)++;
    }
  EXPECT_GT(left, 20u);
  EXPECT_GT(right, 20u);
}

TEST(DartThrower, SourcesLieInsideTheRoomAndOutsideTheBox) {
  const Scene scene = testscenes::RoomWithBox();
  const RayTracer tracer(scene);
  DartSourceOptions o;
  o.particlesPerLight = 200;
  const std::vector<DartSource> sources = MakeDartSources(tracer, o);
  EXPECT_EQ(sources.front().position, scene.lights[0].position);
  EXPECT_GT(sources.size(), 200u);
  for (const DartSource& s : sources) {
    EXPECT_TRUE((Bounds3{Vec3(0.0f), kRoomSize}.Contains(s.position)));
    EXPECT_FALSE((Bounds3{kBoxLower, kBoxUpper}.Contains(s.position, -1e-6f)));
  }
}

TEST(DartThrower, EmptyInputsGiveEmptySets) {
  const Scene scene = testscenes::RoomWithBox();
  const RayTracer tracer(scene);
  EXPECT_TRUE(ThrowDarts(tracer, {}, 0.2f, {}).points.empty());
  const std::vector<DartSource> sources = MakeDartSources(tracer, {});
  EXPECT_TRUE(ThrowDarts(tracer, sources, 0.0f, {}).points.empty());
  EXPECT_TRUE(ThrowDarts(tracer, sources, kInfinity, {}).points.empty());
}

}  // namespace
}  // namespace lcgi
