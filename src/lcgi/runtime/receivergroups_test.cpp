#include "lcgi/runtime/receivergroups.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "lcgi/util/error.h"
#include "lcgi/util/rng.h"

namespace lcgi {
namespace {

std::vector<SurfacePoint> RandomPoints(uint32_t n, uint64_t seed) {
  Rng rng(seed);
  std::vector<SurfacePoint> p(n);
  for (SurfacePoint& s : p) {
    s.position = {rng.NextFloat(), rng.NextFloat(), rng.NextFloat()};
    s.normal = {0, 0, 1};
  }
  return p;
}

BitMatrix RandomBits(uint32_t rows, uint32_t cols, uint64_t seed) {
  Rng rng(seed);
  BitMatrix m(rows, cols);
  for (uint32_t r = 0; r < rows; ++r)
    for (uint32_t c = 0; c < cols; ++c)
      if (rng.NextFloat() < (r % 3 == 0 ? 0.0f : 0.2f)) m.Set(r, c);  // every third row empty
  return m;
}

TEST(ReceiverGroups, MortonOrderIsAPermutation) {
  std::vector<uint32_t> order = MortonOrder(RandomPoints(1000, 3));
  std::sort(order.begin(), order.end());
  for (uint32_t j = 0; j < order.size(); ++j) ASSERT_EQ(order[j], j);
}

// Every line holds word w of the 16 members' rows; a partial last group repeats its last
// member; the non-zero masks say which words are not zero.
TEST(ReceiverGroups, LinesAreTheRowsInterleaved) {
  for (const auto& [n, cols] : {std::pair{37u, 70u}, std::pair{16u, 64u}, std::pair{1u, 1u}}) {
    const std::vector<SurfacePoint> points = RandomPoints(n, n);
    const BitMatrix vis = RandomBits(n, cols, 7 + n);
    const ReceiverGroups groups(points, vis);
    ASSERT_EQ(groups.receivers(), n);
    ASSERT_EQ(groups.groups(), (n + 15) / 16);
    ASSERT_EQ(groups.stride(), vis.stride());
    ASSERT_EQ(groups.order().size(), n);
    for (uint32_t g = 0; g < groups.groups(); ++g) {
      const std::span<const uint32_t> members = groups.Members(g);
      for (uint32_t w = 0; w < groups.stride(); ++w) {
        uint32_t nonZero = 0;
        for (uint32_t k = 0; k < 16; ++k) {
          const uint32_t j = members[std::min<size_t>(k, members.size() - 1)];
          const uint64_t word = vis.RowWords(j)[w];
          EXPECT_EQ(groups.Lines(g)[w].lane[k], word) << g << " " << w << " " << k;
          nonZero |= uint32_t{word != 0} << k;
        }
        EXPECT_EQ(groups.NonZero(g)[w], nonZero);
      }
    }
  }
}

// interleave = false: the same order and groups, no rows.
TEST(ReceiverGroups, OrderOnlyHasTheOrderAndNoRows) {
  const std::vector<SurfacePoint> points = RandomPoints(37, 5);
  const BitMatrix vis = RandomBits(37, 70, 9);
  const ReceiverGroups full(points, vis), order(points, vis, false);
  EXPECT_TRUE(full.interleaved());
  EXPECT_FALSE(order.interleaved());
  ASSERT_EQ(order.groups(), full.groups());
  EXPECT_TRUE(std::equal(order.order().begin(), order.order().end(), full.order().begin(),
                         full.order().end()));
  EXPECT_EQ(order.SizeInBytes(), 37u * 4);
}

TEST(ReceiverGroups, MismatchedRowsThrow) {
  EXPECT_THROW(ReceiverGroups(RandomPoints(10, 1), BitMatrix(9, 5)), Error);
}

}  // namespace
}  // namespace lcgi
