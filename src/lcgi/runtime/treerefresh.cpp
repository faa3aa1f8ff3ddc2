// Per-frame light tree update: cluster intensities and representatives, bottom-up.
#include "lcgi/runtime/treerefresh.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <string>
#include <vector>

#include "lcgi/util/error.h"

namespace lcgi {

void RefreshTree(const LightTree& tree, std::span<const Vpl> vplsInLeafOrder,
                 std::span<const Rgb> leafIntensity, TreeLighting& out) {
  const uint32_t n = tree.LeafCount();
  if (vplsInLeafOrder.size() != n)
    throw Error("RefreshTree: " + std::to_string(vplsInLeafOrder.size()) + " VPLs for a tree of " +
                std::to_string(n) + " leaves");
  if (leafIntensity.size() != n)
    throw Error("RefreshTree: " + std::to_string(leafIntensity.size()) +
                " intensities for a tree of " + std::to_string(n) + " leaves");
  // The first bad intensity, found in parallel (65k VPLs a frame).
  std::atomic<uint32_t> bad = n;
  tbb::parallel_for(tbb::blocked_range<uint32_t>(0, n, 8192), [&](const auto& range) {
    for (uint32_t i = range.begin(); i < range.end(); ++i) {
      const Rgb& c = leafIntensity[i];
      if (!(c.r >= 0 && c.g >= 0 && c.b >= 0) || !std::isfinite(c.r + c.g + c.b)) {
        uint32_t first = bad.load();
        while (i < first && !bad.compare_exchange_weak(first, i)) continue;
        return;
      }
    }
  });
  if (bad < n)
    throw Error("RefreshTree: intensity[" + std::to_string(bad.load()) +
                "] is negative or not finite");
  const auto count = static_cast<uint32_t>(tree.nodes.size());
  // The static part of the hot nodes (bounds, ranges, links) is written when the tree changes.
  const bool topology = out.tree != &tree || out.nodes.size() != count;
  if (topology)
    for (uint32_t k = 0; k < count; ++k) {
      const TreeNode& node = tree.nodes[k];
      if (!node.IsLeaf() && (node.left != k + 1 || node.left >= count || node.right >= count ||
                             node.right != k + 2 * tree.nodes[node.left].count))
        throw Error("RefreshTree: the tree is not in depth-first pre-order (node " +
                    std::to_string(k) + ")");
    }
  out.lights.Assign(vplsInLeafOrder, leafIntensity);
  if (topology) {
    out.links.resize(count);
    for (uint32_t k = 0; k < count; ++k) {
      const TreeNode& node = tree.nodes[k];
      out.links[k] = {node.left, node.right, node.u, node.first};
    }
  }
  out.nodes.resize(count);
  out.geometry.resize(count);
  out.tree = &tree;
  // Bottom-up over nodes [begin, end) in reverse: the tree is in depth-first pre-order (built so,
  // checked by LoadCache), so node k's subtree is [k, k + 2 count - 1) and its children come
  // later.
  auto sweep = [&](uint32_t begin, uint32_t end) {
    for (uint32_t k = end; k-- > begin;) {
      const TreeLighting::Link& node = out.links[k];
      CutNode& hot = out.nodes[k];
      if (topology) {
        const TreeNode& full = tree.nodes[k];
        out.geometry[k] = MakeClusterGeometry(full);
        hot.first = full.first;
        hot.count = full.count;
        hot.left = full.left;
        hot.right = full.right;
        hot.leftCount = full.IsLeaf() ? 0 : tree.nodes[full.left].count;
      }
      uint32_t rep;
      Rgb intensity;
      if (node.left == kNoChild) {
        rep = node.first;
        intensity = leafIntensity[rep];
      } else {
        // (The children's hot lines were just written: read back from the cache.)
        const CutNode& l = out.nodes[node.left];
        const CutNode& r = out.nodes[node.right];
        intensity = l.intensity + r.intensity;
        const float ll = l.luminance, lr = r.luminance;
        const float p = ll + lr > 0 ? ll / (ll + lr) : 0.5f;
        rep = node.u < p ? l.representative : r.representative;
      }
      hot.intensity = intensity;
      hot.luminance = intensity.Luminance();
      hot.representative = rep;
      hot.repPosition = vplsInLeafOrder[rep].position;
      hot.repNormal = vplsInLeafOrder[rep].normal;
    }
  };
  // Subtrees of at most kGrain leaves in parallel, then the nodes above them (a few per subtree).
  constexpr uint32_t kGrain = 2048;
  std::vector<uint32_t> subtrees, above;
  for (std::vector<uint32_t> stack = {0}; !stack.empty();) {
    const uint32_t k = stack.back();
    stack.pop_back();
    if (tree.nodes[k].count <= kGrain || tree.nodes[k].IsLeaf()) {
      subtrees.push_back(k);
    } else {
      above.push_back(k);
      stack.push_back(tree.nodes[k].left);
      stack.push_back(tree.nodes[k].right);
    }
  }
  tbb::parallel_for(size_t{0}, subtrees.size(), [&](size_t i) {
    const uint32_t k = subtrees[i];
    sweep(k, k + 2 * tree.nodes[k].count - 1);
  });
  std::sort(above.begin(), above.end());
  for (size_t i = above.size(); i-- > 0;) sweep(above[i], above[i] + 1);
}

TreeLighting RefreshTree(const LightTree& tree, std::span<const Vpl> vplsInLeafOrder,
                         std::span<const Rgb> leafIntensity) {
  TreeLighting out;
  RefreshTree(tree, vplsInLeafOrder, leafIntensity, out);
  return out;
}

}  // namespace lcgi
