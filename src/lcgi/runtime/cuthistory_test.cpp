#include "lcgi/runtime/cuthistory.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

namespace lcgi {
namespace {

// The tree 0 -> (1, 4), 1 -> (2, 3), 4 -> (5, 6), in pre-order.
LightTree SevenNodes() {
  LightTree t;
  t.nodes.resize(7);
  const auto link = [&](uint32_t p, uint32_t l, uint32_t r) {
    t.nodes[p].left = l;
    t.nodes[p].right = r;
  };
  link(0, 1, 4);
  link(1, 2, 3);
  link(4, 5, 6);
  return t;
}

// Stores cut for group 0, each node with the bounds node + lane / 100 (in reverse order of the
// entries, so that the offsets matter), the visible lanes 1 << node and the representative
// 100 + node seen by the lanes 3 node + 1; returns the start cut (ascending), after checking
// that each of its nodes kept its own bounds, lanes and representative, and that a node that
// replaced its children has no bounds, their lanes and no representative.
std::vector<uint32_t> StoreAndStart(CutHistory& h, std::vector<CutHistory::Entry> cut) {
  const uint32_t right[7] = {4, 3, 0, 0, 6, 0, 0};  // SevenNodes' right children
  std::vector<float> bounds(16 * cut.size());
  for (size_t i = 0; i < cut.size(); ++i) {
    cut[i].bound = static_cast<uint32_t>(16 * (cut.size() - 1 - i));
    cut[i].lanes = static_cast<uint16_t>(1u << cut[i].node);
    cut[i].rep = 100 + cut[i].node;
    cut[i].repLanes = static_cast<uint16_t>(3 * cut[i].node + 1);
    for (uint32_t k = 0; k < 16; ++k)
      bounds[cut[i].bound + k] = static_cast<float>(cut[i].node) + 0.01f * static_cast<float>(k);
  }
  std::vector<uint32_t> given;
  for (const CutHistory::Entry& e : cut) given.push_back(e.node);
  h.Store(0, cut, bounds);
  const std::span<const uint32_t> s = h.Start(0);
  for (size_t i = 0; i < s.size(); ++i) {
    const float* b = h.Bounds(0, i);
    const bool merged = std::find(given.begin(), given.end(), s[i]) == given.end();
    EXPECT_EQ(b == nullptr, merged) << "node " << s[i];
    const uint32_t lanes = merged ? 1u << (s[i] + 1) | 1u << right[s[i]] : 1u << s[i];
    EXPECT_EQ(h.Lanes(0, i), lanes) << "node " << s[i];
    // The representative's receivers while it stays the representative; a merged node's
    // representative is not known.
    EXPECT_EQ(h.RepLanes(0, i, 100 + s[i]), merged ? -1 : static_cast<int32_t>(3 * s[i] + 1))
        << "node " << s[i];
    EXPECT_EQ(h.RepLanes(0, i, 99), -1) << "node " << s[i];
    if (b) {
      for (uint32_t k = 0; k < 16; ++k)
        EXPECT_EQ(b[k], static_cast<float>(s[i]) + 0.01f * static_cast<float>(k));
    }
  }
  std::vector<uint32_t> nodes(s.begin(), s.end());
  std::sort(nodes.begin(), nodes.end());  // (the order is the cut's, not the test's concern)
  return nodes;
}

TEST(CutHistory, SmallSiblingsMergeIntoTheirParentOneLevelPerFrame) {
  const LightTree tree = SevenNodes();
  CutHistory h;
  h.Bind(2, 1, tree);
  EXPECT_TRUE(h.Start(0).empty());
  // Both children of 1 small, of 4 only one: 1 replaces 2 and 3, 5 and 6 stay.
  EXPECT_EQ(StoreAndStart(h, {{6, false}, {2, true}, {5, true}, {3, true}}),
            (std::vector<uint32_t>{1, 5, 6}));
  // 1 and 4 small: the root. Not 1 with 5 and 6 (4 is not in the cut).
  EXPECT_EQ(StoreAndStart(h, {{1, true}, {5, true}, {6, true}}), (std::vector<uint32_t>{1, 4}));
  EXPECT_EQ(StoreAndStart(h, {{4, true}, {1, true}}), (std::vector<uint32_t>{0}));
  EXPECT_EQ(StoreAndStart(h, {{0, true}}), (std::vector<uint32_t>{0}));  // the root stays
  EXPECT_TRUE(h.Start(1).empty());
  EXPECT_TRUE(h.Start(7).empty());  // no such group
  EXPECT_EQ(h.nodes(), 1u);
  h.Bind(2, 1, tree);  // the same key: kept
  EXPECT_EQ(h.nodes(), 1u);
  h.Bind(2, 2, tree);  // another: emptied
  EXPECT_EQ(h.nodes(), 0u);
  StoreAndStart(h, {{1, false}, {4, false}});
  h.Bind(3, 2, tree);  // another group count
  EXPECT_EQ(h.nodes(), 0u);
}

}  // namespace
}  // namespace lcgi
