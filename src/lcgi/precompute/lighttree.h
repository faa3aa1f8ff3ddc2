// The light tree: a binary tree over the VPLs built by agglomerative clustering (thesis §4.1.1,
// §4.2.3; Walter et al. 2008, "Fast agglomerative clustering for rendering").
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "lcgi/precompute/surfacepoint.h"
#include "lcgi/util/math.h"

namespace lcgi {

inline constexpr uint32_t kNoChild = 0xffffffffu;

/// The clustering metric the tree is built with.
enum class TreeMetric : uint8_t {
  kSphere,  ///< eq. 4.25: r_C^2 + r_scene^2 (1 - cos beta_C)^2
  kBox,     ///< eq. 4.24 without intensity: diag_C^2 + diag_scene^2 (1 - cos beta_C)^2
};

/// One cluster. Geometry only: the per-frame intensities live in TreeLighting.
struct TreeNode {
  Vec3 centre;               ///< bounding sphere of the VPL positions, m
  float radius = 0;          ///< m
  Bounds3 box;               ///< bounding box of the VPL positions, m
  Vec3 axis;                 ///< normal cone: unit axis
  float cosHalfAngle = 1;    ///< normal cone: cos of the half-angle beta_C (-1: all directions)
  uint32_t left = kNoChild;  ///< child node indices; kNoChild for a leaf
  uint32_t right = kNoChild;
  uint32_t first = 0;  ///< leaves under this node: VPLs [first, first + count) in leaf order
  uint32_t count = 0;
  float u = 0;  ///< fixed uniform random number for the representative choice
  uint32_t pad = 0;
  [[nodiscard]] bool IsLeaf() const { return left == kNoChild; }
};
static_assert(sizeof(TreeNode) == 80);

/// A light tree. Node 0 is the root. The VPLs are numbered in leaf order (depth-first), so the
/// leaves under any node are one contiguous range and leaf i is VPL i of that order. The nodes
/// themselves are stored in depth-first pre-order: an internal node i has left == i + 1.
struct LightTree {
  TreeMetric metric = TreeMetric::kSphere;
  std::vector<TreeNode> nodes;
  /// order[i]: index in the builder's input span of the VPL that is leaf i.
  std::vector<uint32_t> order;
  /// leafNode[i]: the node index of leaf i.
  std::vector<uint32_t> leafNode;
  [[nodiscard]] uint32_t LeafCount() const { return static_cast<uint32_t>(order.size()); }
};

/// Builds the tree over vpls. The result's order says how to renumber them. Deterministic for
/// a seed (the seed only draws the nodes' fixed random numbers u).
/// Greedy agglomerative clustering (always merges the globally cheapest pair under `metric`),
/// made sub-quadratic as in Walter et al. 2008: a k-d tree over the clusters answers best-match
/// queries by branch and bound, and a heap of (cost, cluster, best match) pairs is popped lazily.
/// Each node's bounding sphere contains its children's spheres and all its leaves; its box and
/// normal cone contain its children's. Throws lcgi::Error on a non-finite position or a zero
/// normal.
[[nodiscard]] LightTree BuildLightTree(std::span<const Vpl> vpls, TreeMetric metric,
                                       uint64_t seed = 1);

/// A simple top-down build (median split of a position-and-normal key on its widest axis, ties
/// broken on position), kept as the baseline BuildLightTree's cluster quality is compared with.
/// Same node layout and bounds as BuildLightTree.
[[nodiscard]] LightTree BuildLightTreeTopDown(std::span<const Vpl> vpls, TreeMetric metric,
                                              uint64_t seed = 1);

/// Cluster quality: the sum over the internal nodes of the tree's metric (eq. 4.25 or the
/// intensity-free eq. 4.24), evaluated on the final node bounds, m^2. Lower is better.
[[nodiscard]] double TreeCost(const LightTree& tree);

}  // namespace lcgi
