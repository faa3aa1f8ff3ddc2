#include "lcgi/runtime/exactterms.h"

#include <gtest/gtest.h>

#include <vector>

namespace lcgi {
namespace {

// The per-group tables against what was inserted: every node found with its own block, absent
// nodes and other groups empty, blocks that do not overlap; the budget; forgetting.
TEST(ExactTermCache, FindsWhatWasInsertedPerGroup) {
  ExactTermCache cache(size_t{4} << 20);
  cache.Bind(3, 7);
  EXPECT_TRUE(cache.Find(0, 0).empty());
  // Nodes spread like a cut's (clustered indices and far ones), enough to grow the table.
  std::vector<uint32_t> nodes;
  for (uint32_t i = 0; i < 300; ++i) nodes.push_back(i < 200 ? 5000 + 3 * i : 131000 - 17 * i);
  for (uint32_t i = 0; i < nodes.size(); ++i) {
    const size_t count = 1 + i % 90;
    uint16_t* t = cache.Insert(1, nodes[i], count);
    ASSERT_NE(t, nullptr);
    for (size_t k = 0; k < count; ++k) t[k] = static_cast<uint16_t>(i);
  }
  for (uint32_t i = 0; i < nodes.size(); ++i) {
    const std::span<const uint16_t> t = cache.Find(1, nodes[i]);
    ASSERT_EQ(t.size(), 1 + i % 90) << nodes[i];
    for (const uint16_t v : t) ASSERT_EQ(v, i) << nodes[i];  // no block overwrote another
    EXPECT_TRUE(cache.Find(0, nodes[i]).empty());
    EXPECT_TRUE(cache.Find(2, nodes[i]).empty());
  }
  for (const uint32_t absent : {0u, 4999u, 5001u, 131001u, 0xfffffffeu})
    EXPECT_TRUE(cache.Find(1, absent).empty()) << absent;
  EXPECT_FALSE(cache.full());
  EXPECT_GT(cache.bytes(), 0u);
  // The same key keeps the terms; another key empties the cache.
  cache.Bind(3, 7);
  EXPECT_EQ(cache.Find(1, nodes[0]).size(), 1u);
  cache.Bind(3, 8);
  EXPECT_TRUE(cache.Find(1, nodes[0]).empty());
  EXPECT_EQ(cache.bytes(), 0u);
  // A block beyond the budget is refused, and the cache says it is full.
  EXPECT_EQ(cache.Insert(0, 1, (size_t{4} << 20) / 2 + 1), nullptr);
  EXPECT_TRUE(cache.full());
  cache.Clear();
  EXPECT_FALSE(cache.full());
  EXPECT_NE(cache.Insert(0, 1, 16), nullptr);
  EXPECT_EQ(cache.Find(0, 1).size(), 16u);
}

}  // namespace
}  // namespace lcgi
