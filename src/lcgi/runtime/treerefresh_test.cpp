#include "lcgi/runtime/treerefresh.h"

#include <gtest/gtest.h>

#include <cmath>

#include "lcgi/runtime/syntheticroom.h"
#include "lcgi/util/error.h"

namespace lcgi {
namespace {

std::vector<Vpl> InLeafOrder(const LightTree& tree, const std::vector<Vpl>& vpls) {
  std::vector<Vpl> out(tree.LeafCount());
  for (uint32_t i = 0; i < out.size(); ++i) out[i] = vpls[tree.order[i]];
  return out;
}

TEST(TreeRefresh, IntensitiesAreLeafSumsAndRepresentativesAreOwnLeaves) {
  const auto room = synthetic::MakeBoxRoom(2000, 0, 4);
  const LightTree tree = BuildLightTree(room.vpls, TreeMetric::kSphere);
  const auto vpls = InLeafOrder(tree, room.vpls);
  std::vector<Rgb> leaf(tree.LeafCount());
  for (uint32_t i = 0; i < leaf.size(); ++i) leaf[i] = room.intensity[tree.order[i]];
  const TreeLighting lit = RefreshTree(tree, vpls, leaf);
  ASSERT_EQ(lit.nodes.size(), tree.nodes.size());
  for (size_t k = 0; k < tree.nodes.size(); ++k) {
    const TreeNode& node = tree.nodes[k];
    double sum[3] = {0, 0, 0};
    bool anyPositive = false;
    for (uint32_t i = node.first; i < node.first + node.count; ++i) {
      for (int c = 0; c < 3; ++c) sum[c] += leaf[i][c];
      anyPositive = anyPositive || leaf[i].Luminance() > 0;
    }
    for (int c = 0; c < 3; ++c)
      EXPECT_NEAR(lit.nodes[k].intensity[c], sum[c], 1e-5 * sum[c] + 1e-12);
    const uint32_t rep = lit.nodes[k].representative;
    EXPECT_GE(rep, node.first);
    EXPECT_LT(rep, node.first + node.count);
    if (anyPositive) {
      EXPECT_GT(leaf[rep].Luminance(), 0.0f) << "a black light represents node " << k;
    }
    const CutNode& hot = lit.nodes[k];
    EXPECT_EQ(hot.repPosition, vpls[rep].position);
    EXPECT_EQ(hot.repNormal, vpls[rep].normal);
    EXPECT_EQ(hot.luminance, hot.intensity.Luminance());
    EXPECT_EQ(hot.first, node.first);
    EXPECT_EQ(hot.count, node.count);
    EXPECT_EQ(hot.left, node.left);
    ASSERT_EQ(lit.geometry.size(), tree.nodes.size());
    EXPECT_EQ(lit.geometry[k].radius, node.radius);
    EXPECT_EQ(lit.geometry[k].centre, node.centre);
    if (!node.IsLeaf()) {  // the children's ranges split the node's at first + leftCount
      EXPECT_EQ(hot.leftCount, tree.nodes[node.left].count);
      EXPECT_EQ(tree.nodes[node.left].first, node.first);
      EXPECT_EQ(tree.nodes[node.right].first, node.first + hot.leftCount);
      EXPECT_EQ(tree.nodes[node.right].count, node.count - hot.leftCount);
    }
  }
}

TEST(TreeRefresh, RepresentativeProbabilityIsProportionalToIntensity) {
  // Over many seeds (the same tree, other fixed random numbers u), the root's representative is
  // leaf i with probability I_i / I_total.
  const auto room = synthetic::MakeBoxRoom(6, 0, 3);
  std::vector<Rgb> intensity = {Rgb(1), Rgb(2), Rgb(0), Rgb(3), Rgb(0.5f), Rgb(1.5f)};
  const int kTrials = 20000;
  std::vector<int> hits(6, 0);
  for (int t = 0; t < kTrials; ++t) {
    const LightTree tree = BuildLightTree(room.vpls, TreeMetric::kBox, 1000 + t);
    std::vector<Rgb> leaf(6);
    for (uint32_t i = 0; i < 6; ++i) leaf[i] = intensity[tree.order[i]];
    const TreeLighting lit = RefreshTree(tree, InLeafOrder(tree, room.vpls), leaf);
    ++hits[tree.order[lit.nodes[0].representative]];
  }
  for (int i = 0; i < 6; ++i) {
    const double p = intensity[i].r / 8.0;
    const double sigma = std::sqrt(p * (1 - p) / kTrials);
    EXPECT_NEAR(hits[i] / double(kTrials), p, 5 * sigma + 1e-9) << "leaf " << i;
  }
}

TEST(TreeRefresh, BadInputThrows) {
  const auto room = synthetic::MakeBoxRoom(10, 0, 3);
  const LightTree tree = BuildLightTree(room.vpls, TreeMetric::kSphere);
  const auto vpls = InLeafOrder(tree, room.vpls);
  std::vector<Rgb> leaf(9, Rgb(1));
  EXPECT_THROW((void)RefreshTree(tree, vpls, leaf), Error);
  leaf.resize(10, Rgb(1));
  leaf[3].g = -1;
  EXPECT_THROW((void)RefreshTree(tree, vpls, leaf), Error);
  leaf[3].g = std::nanf("");
  EXPECT_THROW((void)RefreshTree(tree, vpls, leaf), Error);
}

}  // namespace
}  // namespace lcgi
