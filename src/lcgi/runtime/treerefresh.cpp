// Per-frame light tree update: cluster intensities and representatives, bottom-up.
#include "lcgi/runtime/treerefresh.h"

#include <cmath>
#include <string>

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
  for (uint32_t i = 0; i < n; ++i) {
    const Rgb& c = leafIntensity[i];
    if (!(c.r >= 0 && c.g >= 0 && c.b >= 0) || !std::isfinite(c.r + c.g + c.b))
      throw Error("RefreshTree: intensity[" + std::to_string(i) + "] is negative or not finite");
  }
  const size_t count = tree.nodes.size();
  out.intensity.resize(count);
  out.representative.resize(count);
  out.nodes.resize(count);
  // Children have larger indices than their parent (pre-order): one reverse sweep is bottom-up.
  for (size_t k = count; k-- > 0;) {
    const TreeNode& node = tree.nodes[k];
    CutNode& hot = out.nodes[k];
    hot.geometry = MakeClusterGeometry(node);
    hot.first = node.first;
    hot.count = node.count;
    hot.left = node.left;
    hot.right = node.right;
    uint32_t rep;
    Rgb intensity;
    if (node.IsLeaf()) {
      rep = node.first;
      intensity = leafIntensity[rep];
    } else {
      const Rgb l = out.intensity[node.left], r = out.intensity[node.right];
      intensity = l + r;
      const float ll = l.Luminance(), lr = r.Luminance();
      const float p = ll + lr > 0 ? ll / (ll + lr) : 0.5f;
      rep = node.u < p ? out.representative[node.left] : out.representative[node.right];
    }
    out.intensity[k] = intensity;
    out.representative[k] = rep;
    hot.intensity = intensity;
    hot.luminance = intensity.Luminance();
    hot.representative = rep;
    hot.repPosition = vplsInLeafOrder[rep].position;
    hot.repNormal = vplsInLeafOrder[rep].normal;
  }
}

TreeLighting RefreshTree(const LightTree& tree, std::span<const Vpl> vplsInLeafOrder,
                         std::span<const Rgb> leafIntensity) {
  TreeLighting out;
  RefreshTree(tree, vplsInLeafOrder, leafIntensity, out);
  return out;
}

}  // namespace lcgi
