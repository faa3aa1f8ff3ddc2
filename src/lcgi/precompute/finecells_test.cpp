#include "lcgi/precompute/finecells.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "lcgi/precompute/testscenes.h"
#include "lcgi/util/rng.h"

namespace lcgi {
namespace {

// The room with its box and a finely tessellated ball (5120 triangles) at kBall.
constexpr Vec3 kBall{1, 1.5f, 3};
constexpr float kBallRadius = 0.6f;
Scene RoomWithBall() {
  Scene s = testscenes::RoomWithBox();
  testscenes::AddMesh(s, MakeSphere(kBall, kBallRadius, 4), Rgb(0.5f), "ball");
  return s;
}

// Triangles per cell by centroid, counted here: floor((c - lower) / extent * n), clamped.
std::vector<uint32_t> CountByCentroid(const Scene& scene, uint32_t n) {
  const Bounds3 b = scene.Bounds();
  std::vector<uint32_t> count(size_t{n} * n * n, 0);
  for (const Triangle& t : scene.triangles) {
    const Vec3 c =
        (scene.positions[t.v[0]] + scene.positions[t.v[1]] + scene.positions[t.v[2]]) / 3.0f;
    size_t index = 0;
    for (int a = 0; a < 3; ++a) {
      const float f = (c[a] - b.lower[a]) * (static_cast<float>(n) / b.Extent()[a]);
      index = index * n + static_cast<size_t>(std::clamp(std::floor(f), 0.0f, n - 1.0f));
    }
    ++count[index];
  }
  return count;
}

TEST(FineCells, AFineMeshMarksItsCellsOnly) {
  const Scene scene = RoomWithBall();
  FineCellsOptions options;
  const FineCells fine(scene, options);
  const uint32_t n = options.cells;
  ASSERT_EQ(fine.cells(), n);
  const std::vector<uint32_t> count = CountByCentroid(scene, n);
  uint32_t expected = 0;
  const Bounds3 b = scene.Bounds();
  const Vec3 cell = b.Extent() / static_cast<float>(n);
  for (uint32_t x = 0; x < n; ++x)
    for (uint32_t y = 0; y < n; ++y)
      for (uint32_t z = 0; z < n; ++z) {
        const bool f = count[(size_t{x} * n + y) * n + z] >= options.minTriangles;
        expected += f;
        ASSERT_EQ(fine.IsFine(x, y, z), f) << x << " " << y << " " << z;
        if (!f) continue;
        // Only the ball is fine: the cell lies within a cell's diagonal of its surface.
        const Vec3 centre = b.lower + Vec3(x + 0.5f, y + 0.5f, z + 0.5f) * cell;  // component-wise
        EXPECT_LT(std::abs(Length(centre - kBall) - kBallRadius), Length(cell));
      }
  EXPECT_EQ(fine.fine(), expected);
  EXPECT_GT(expected, 50u);
  // The walls and the box (2 triangles a face) make no cell fine.
  EXPECT_EQ(FineCells(testscenes::RoomWithBox(), options).fine(), 0u);
}

TEST(FineCells, TouchesAgreesWithTheCellsInTheBox) {
  const Scene scene = RoomWithBall();
  const FineCells fine(scene);
  const uint32_t n = fine.cells();
  const Bounds3 b = scene.Bounds();
  Rng rng(7);
  int touching = 0;
  for (int i = 0; i < 20000; ++i) {
    // Random boxes, some reaching out of the scene's bounds (clamped to the border cells).
    auto point = [&] {
      return b.lower + Vec3(rng.NextFloat() * 1.2f - 0.1f, rng.NextFloat() * 1.2f - 0.1f,
                            rng.NextFloat() * 1.2f - 0.1f) *
                           b.Extent();
    };
    Vec3 p = point(), q = point();
    if (i % 2) q = p + (q - p) * 0.1f;  // half of them small
    const Vec3 lo = Min(p, q), hi = Max(p, q);
    bool expected = false;
    for (int x = fine.Cell(lo.x, 0); x <= fine.Cell(hi.x, 0); ++x)
      for (int y = fine.Cell(lo.y, 1); y <= fine.Cell(hi.y, 1); ++y)
        for (int z = fine.Cell(lo.z, 2); z <= fine.Cell(hi.z, 2); ++z)
          expected |= fine.IsFine(static_cast<uint32_t>(x), static_cast<uint32_t>(y),
                                  static_cast<uint32_t>(z));
    ASSERT_EQ(fine.Touches(lo, hi), expected) << i;
    touching += expected;
  }
  EXPECT_GT(touching, 2000);
  EXPECT_LT(touching, 18000);
  ASSERT_LT(n, 100u);
  // A box around the ball touches; one in the far corner of the room does not.
  EXPECT_TRUE(fine.Touches(kBall - Vec3(kBallRadius), kBall + Vec3(kBallRadius)));
  EXPECT_FALSE(fine.Touches({3.5f, 0.1f, 0.1f}, {3.9f, 0.5f, 0.5f}));
}

TEST(FineCells, EmptySceneHasNoCells) {
  const FineCells fine(Scene{});
  EXPECT_EQ(fine.cells(), 0u);
  EXPECT_FALSE(fine.Touches({0, 0, 0}, {1, 1, 1}));
}

}  // namespace
}  // namespace lcgi
