#include "lcgi/util/math.h"

#include <gtest/gtest.h>

#include "lcgi/util/bits.h"
#include "lcgi/util/rng.h"

namespace lcgi {
namespace {

TEST(Frame, FromZIsOrthonormal) {
  Rng rng(7);
  for (int i = 0; i < 1000; ++i) {
    const Vec3 n =
        Normalize(Vec3{rng.NextFloat() - 0.5f, rng.NextFloat() - 0.5f, rng.NextFloat() - 0.5f});
    const Frame f = Frame::FromZ(n);
    EXPECT_NEAR(Length(f.x), 1, 1e-5);
    EXPECT_NEAR(Length(f.y), 1, 1e-5);
    EXPECT_NEAR(Dot(f.x, f.y), 0, 1e-5);
    EXPECT_NEAR(Dot(f.x, n), 0, 1e-5);
    EXPECT_NEAR(Dot(Cross(f.x, f.y), n), 1, 1e-5);
    const Vec3 v{0.3f, -0.2f, 0.9f};
    const Vec3 back = f.ToWorld(f.ToLocal(v));
    EXPECT_NEAR(Length(back - v), 0, 1e-5);
  }
}

TEST(BitRow, RangeQueriesMatchBitByBit) {
  Rng rng(3);
  BitMatrix m(4, 300);
  for (uint32_t r = 0; r < 4; ++r)
    for (uint32_t c = 0; c < 300; ++c)
      if (rng.NextFloat() < (r == 0 ? 0.01f : 0.2f * r)) m.Set(r, c);
  for (uint32_t r = 0; r < 4; ++r) {
    const BitRow row = m.Row(r);
    for (int trial = 0; trial < 2000; ++trial) {
      uint32_t a = rng.NextBelow(301), b = rng.NextBelow(301);
      if (a > b) std::swap(a, b);
      uint32_t count = 0;
      for (uint32_t i = a; i < b; ++i) count += m.Test(r, i);
      EXPECT_EQ(row.CountInRange(a, b), count);
      EXPECT_EQ(row.AnyInRange(a, b), count > 0);
    }
  }
}

}  // namespace
}  // namespace lcgi
