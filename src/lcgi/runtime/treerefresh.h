// Per-frame light tree update (thesis §4.1.1, DESIGN.md "Light tree"): the total intensity of
// every cluster and its representative light, bottom-up from the VPL intensities; plus a hot copy
// of everything the cut loop reads per node.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "lcgi/precompute/lighttree.h"
#include "lcgi/precompute/surfacepoint.h"
#include "lcgi/runtime/bounds.h"
#include "lcgi/runtime/vplsoa.h"
#include "lcgi/util/math.h"

namespace lcgi {

/// What the cut loop reads of one node besides its bounding volumes: one cache line, for the
/// estimate and the traversal. The bounding volumes (TreeLighting::geometry) are a separate
/// array: a cut that starts from the last frame's cut takes most of its bounds from there and
/// reads only this line of most of its nodes.
struct alignas(64) CutNode {
  Vec3 repPosition;    ///< representative light position, m
  uint32_t first = 0;  ///< leaves [first, first + count) in leaf order
  Vec3 repNormal;      ///< representative light normal (unit)
  uint32_t count = 0;
  Rgb intensity;             ///< total intensity of the cluster, W/sr along the normals, RGB
  float luminance = 0;       ///< intensity.Luminance(), W/sr: the bound's multiplier
  uint32_t left = kNoChild;  ///< children (node indices), kNoChild for a leaf
  uint32_t right = kNoChild;
  uint32_t representative = 0;  ///< leaf index of the representative light
  uint32_t leftCount = 0;       ///< leaves of the left child (its range starts at first)
};
static_assert(sizeof(CutNode) == 64);

/// The per-frame state of the tree.
struct TreeLighting {
  /// The hot node array of the cut loop (same indices as LightTree::nodes): node k's intensity
  /// (the sum of its leaves', W/sr, RGB) and its representative (the leaf, in leaf order, whose
  /// position and normal stand for it) among what the cuts read.
  std::vector<CutNode> nodes;
  /// Per node (same indices): its bounding sphere, box and normal cone as the bounds read them.
  std::vector<ClusterGeometry> geometry;
  /// The VPLs in leaf order with this frame's intensities (what exact sums over clusters read).
  SoaLights lights;
  /// What the bottom-up refresh reads of each node, 16 bytes (a TreeNode is 80): its children
  /// (kNoChild for a leaf), its fixed random number and, for a leaf, its light.
  struct Link {
    uint32_t left = kNoChild, right = kNoChild;
    float u = 0;
    uint32_t first = 0;
  };
  std::vector<Link> links;
  /// The tree whose bounds (`geometry`), ranges and links `nodes` hold: RefreshTree copies them
  /// when it is called with another tree (or one of another size), else only updates the lighting.
  /// A tree edited in place needs a fresh TreeLighting.
  const LightTree* tree = nullptr;
};

/// Refreshes the tree for this frame's VPL intensities (W/sr, RGB, one per leaf, in leaf order;
/// vplsInLeafOrder[i] = vpls[tree.order[i]]). The tree must be in depth-first pre-order (as
/// BuildLightTree makes it and LoadCache checks). Bottom-up, subtrees in parallel (oneTBB): a
/// node's intensity is the sum of its children's; its representative is its left child's when
/// u_node < I_left / (I_left + I_right) (luminance; 1/2 when both are black), else its right
/// child's: a fixed random number per node keeps the choice temporally stable. Throws lcgi::Error
/// on mismatched sizes or a negative or non-finite intensity.
void RefreshTree(const LightTree& tree, std::span<const Vpl> vplsInLeafOrder,
                 std::span<const Rgb> leafIntensity, TreeLighting& out);

/// The same, returning a new TreeLighting.
[[nodiscard]] TreeLighting RefreshTree(const LightTree& tree, std::span<const Vpl> vplsInLeafOrder,
                                       std::span<const Rgb> leafIntensity);

}  // namespace lcgi
