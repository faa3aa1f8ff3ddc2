#include "lcgi/precompute/lighttree.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "lcgi/runtime/syntheticroom.h"
#include "lcgi/util/error.h"

namespace lcgi {
namespace {

void ExpectValidTree(const LightTree& tree, std::span<const Vpl> vpls) {
  const uint32_t n = static_cast<uint32_t>(vpls.size());
  ASSERT_EQ(tree.LeafCount(), n);
  ASSERT_EQ(tree.nodes.size(), n == 0 ? 0 : 2 * size_t{n} - 1);
  if (n == 0) return;
  // order is a permutation: every VPL is in exactly one leaf.
  std::vector<uint32_t> seen(n, 0);
  for (uint32_t i = 0; i < n; ++i) {
    ASSERT_LT(tree.order[i], n);
    ++seen[tree.order[i]];
    const TreeNode& leaf = tree.nodes[tree.leafNode[i]];
    EXPECT_TRUE(leaf.IsLeaf());
    EXPECT_EQ(leaf.first, i);
    EXPECT_EQ(leaf.count, 1u);
    EXPECT_EQ(leaf.centre, vpls[tree.order[i]].position);
    EXPECT_EQ(leaf.radius, 0.0f);
    EXPECT_EQ(leaf.cosHalfAngle, 1.0f);
  }
  for (uint32_t i = 0; i < n; ++i) EXPECT_EQ(seen[i], 1u) << "VPL " << i;
  EXPECT_EQ(tree.nodes[0].first, 0u);
  EXPECT_EQ(tree.nodes[0].count, n);
  uint32_t leaves = 0;
  for (uint32_t k = 0; k < tree.nodes.size(); ++k) {
    const TreeNode& node = tree.nodes[k];
    EXPECT_GE(node.u, 0.0f);
    EXPECT_LT(node.u, 1.0f);
    if (node.IsLeaf()) {
      ++leaves;
      EXPECT_EQ(node.right, kNoChild);
      continue;
    }
    // Pre-order, contiguous leaf ranges.
    ASSERT_EQ(node.left, k + 1);
    ASSERT_GT(node.right, node.left);
    ASSERT_LT(node.right, tree.nodes.size());
    const TreeNode& l = tree.nodes[node.left];
    const TreeNode& r = tree.nodes[node.right];
    EXPECT_EQ(l.first, node.first);
    EXPECT_EQ(r.first, node.first + l.count);
    EXPECT_EQ(l.count + r.count, node.count);
    EXPECT_EQ(node.right, node.left + 2 * l.count - 1);
    // The box contains the children's boxes; sphere, box and cone contain every leaf.
    EXPECT_TRUE(node.box.Contains(l.box) && node.box.Contains(r.box));
    EXPECT_NEAR(Length(node.axis), 1.0f, 1e-5f);
    for (uint32_t i = node.first; i < node.first + node.count; ++i) {
      const Vpl& v = vpls[tree.order[i]];
      EXPECT_TRUE(node.box.Contains(v.position));
      EXPECT_LE(Length(v.position - node.centre), node.radius) << "node " << k << " leaf " << i;
      EXPECT_GE(Dot(v.normal, node.axis), node.cosHalfAngle - 1e-6f) << "node " << k;
    }
  }
  EXPECT_EQ(leaves, n);
}

std::vector<Vpl> RandomVpls(uint32_t n, uint64_t seed) {
  Rng rng(seed);
  std::vector<Vpl> v(n);
  for (Vpl& p : v) {
    p.position = Vec3{rng.NextFloat(), rng.NextFloat(), rng.NextFloat()} * 10.0f - Vec3{3};
    p.normal = Normalize(Vec3{rng.NextFloat(), rng.NextFloat(), rng.NextFloat()} - Vec3{0.5f});
  }
  return v;
}

TEST(LightTree, BoxRoomTreeIsValidForBothMetrics) {
  const auto room = synthetic::MakeBoxRoom(3000, 0, 5);
  for (TreeMetric m : {TreeMetric::kSphere, TreeMetric::kBox}) {
    ExpectValidTree(BuildLightTree(room.vpls, m, 3), room.vpls);
    ExpectValidTree(BuildLightTreeTopDown(room.vpls, m, 3), room.vpls);
  }
}

TEST(LightTree, RandomNormalsTreeIsValid) {
  const auto vpls = RandomVpls(1500, 9);
  ExpectValidTree(BuildLightTree(vpls, TreeMetric::kSphere), vpls);
  ExpectValidTree(BuildLightTree(vpls, TreeMetric::kBox), vpls);
}

TEST(LightTree, TinyInputs) {
  for (uint32_t n : {0u, 1u, 2u, 3u, 17u}) {
    const auto vpls = RandomVpls(n, n + 1);
    ExpectValidTree(BuildLightTree(vpls, TreeMetric::kSphere), vpls);
    ExpectValidTree(BuildLightTreeTopDown(vpls, TreeMetric::kBox), vpls);
  }
}

TEST(LightTree, CoincidentVplsAndSharedNormals) {
  std::vector<Vpl> vpls(200);
  for (uint32_t i = 0; i < vpls.size(); ++i) {
    vpls[i].position = Vec3{static_cast<float>(i % 3), 0, 1};
    vpls[i].normal = Vec3{0, 1, 0};
  }
  const LightTree tree = BuildLightTree(vpls, TreeMetric::kSphere);
  ExpectValidTree(tree, vpls);
  // All normals are the same: every cone is exactly one direction (the plane test relies on it).
  for (const TreeNode& node : tree.nodes) EXPECT_EQ(node.cosHalfAngle, 1.0f);
}

TEST(LightTree, DeterministicForASeed) {
  const auto room = synthetic::MakeBoxRoom(2000, 0, 8);
  const LightTree a = BuildLightTree(room.vpls, TreeMetric::kSphere, 42);
  const LightTree b = BuildLightTree(room.vpls, TreeMetric::kSphere, 42);
  ASSERT_EQ(a.nodes.size(), b.nodes.size());
  EXPECT_EQ(0, std::memcmp(a.nodes.data(), b.nodes.data(), a.nodes.size() * sizeof(TreeNode)));
  EXPECT_EQ(a.order, b.order);
  EXPECT_EQ(a.leafNode, b.leafNode);
  // Another seed changes only the random numbers.
  const LightTree c = BuildLightTree(room.vpls, TreeMetric::kSphere, 43);
  EXPECT_EQ(a.order, c.order);
  EXPECT_NE(a.nodes[0].u, c.nodes[0].u);
}

TEST(LightTree, AgglomerativeBeatsTopDownOnTheMetric) {
  const auto room = synthetic::MakeBoxRoom(4000, 0, 2);
  for (TreeMetric m : {TreeMetric::kSphere, TreeMetric::kBox}) {
    const double agglomerative = TreeCost(BuildLightTree(room.vpls, m));
    const double topDown = TreeCost(BuildLightTreeTopDown(room.vpls, m));
    EXPECT_LT(agglomerative, topDown) << "metric " << static_cast<int>(m);
  }
}

TEST(LightTree, BadInputThrows) {
  auto vpls = RandomVpls(10, 1);
  vpls[4].position.y = std::nanf("");
  EXPECT_THROW((void)BuildLightTree(vpls, TreeMetric::kSphere), Error);
  vpls = RandomVpls(10, 1);
  vpls[2].normal = Vec3{};
  EXPECT_THROW((void)BuildLightTree(vpls, TreeMetric::kBox), Error);
}

}  // namespace
}  // namespace lcgi
