// Receiver groups' cuts from frame to frame, coarsened one level per frame where they are small.
#include "lcgi/runtime/cuthistory.h"

#include <algorithm>

namespace lcgi {

void CutHistory::Bind(uint32_t groups, uint64_t key, const LightTree& tree) {
  if (cuts_.size() == groups && key_ == key && parent_.size() == tree.nodes.size()) return;
  cuts_.assign(groups, {});
  key_ = key;
  parent_.assign(tree.nodes.size(), kNoChild);
  right_.assign(tree.nodes.size(), kNoChild);
  for (uint32_t i = 0; i < tree.nodes.size(); ++i) {
    const TreeNode& n = tree.nodes[i];
    if (n.IsLeaf()) continue;
    parent_[n.left] = parent_[n.right] = i;
    right_[i] = n.right;
  }
}

void CutHistory::Clear() {
  for (auto& c : cuts_) c = {};
}

std::span<const uint32_t> CutHistory::Start(uint32_t group) const {
  return group < cuts_.size() ? std::span<const uint32_t>(cuts_[group].nodes)
                              : std::span<const uint32_t>();
}

const float* CutHistory::Bounds(uint32_t group, size_t i) const {
  const GroupCut& c = cuts_[group];
  return c.at[i] == kNoBound ? nullptr : &c.bounds[c.at[i]];
}

void CutHistory::Store(uint32_t group, std::span<Entry> cut, std::vector<float>& bounds) {
  if (group >= cuts_.size()) return;
  std::sort(cut.begin(), cut.end(), [](const Entry& a, const Entry& b) { return a.node < b.node; });
  GroupCut& out = cuts_[group];
  out.nodes.clear();
  out.at.clear();
  out.lanes.clear();
  out.bounds.swap(bounds);
  // In pre-order the left child of p is p + 1 and its subtree ends just before p's right child;
  // the cut's nodes cover disjoint subtrees, so when both children of p are in the sorted cut
  // they are neighbours in it. The pair becomes p at the left child's place.
  const auto node = [&](size_t i) { return i < cut.size() ? cut[i].node : kNoChild; };
  for (size_t i = 0; i < cut.size(); ++i) {
    const Entry& e = cut[i];
    const uint32_t p = e.node < parent_.size() ? parent_[e.node] : kNoChild;
    if (e.small && p != kNoChild && e.node == p + 1 && node(i + 1) == right_[p] &&
        cut[i + 1].small) {
      const Entry& right = cut[++i];
      out.nodes.push_back(p);
      out.at.push_back(kNoBound);  // computed when it is next evaluated
      // Its receivers see one of its lights where they see one of either child's (0 stays
      // unknown).
      out.lanes.push_back(e.lanes && right.lanes ? e.lanes | right.lanes : 0);
      continue;
    }
    out.nodes.push_back(e.node);
    out.at.push_back(e.bound);
    out.lanes.push_back(e.lanes);
  }
  // Ascending: a pair's parent takes its left child's place, and no node lies between them.
}

size_t CutHistory::nodes() const {
  size_t n = 0;
  for (const auto& c : cuts_) n += c.nodes.size();
  return n;
}

}  // namespace lcgi
