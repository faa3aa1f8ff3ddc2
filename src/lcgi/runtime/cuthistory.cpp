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
  // The small entry of node, or nullptr.
  const auto small = [&](uint32_t node) -> const Entry* {
    const auto it = std::lower_bound(cut.begin(), cut.end(), node,
                                     [](const Entry& e, uint32_t n) { return e.node < n; });
    return it != cut.end() && it->node == node && it->small ? &*it : nullptr;
  };
  GroupCut& out = cuts_[group];
  out.nodes.clear();
  out.at.clear();
  out.lanes.clear();
  out.bounds.swap(bounds);
  for (const Entry& e : cut) {
    const uint32_t p = e.node < parent_.size() ? parent_[e.node] : kNoChild;
    if (e.small && p != kNoChild) {
      // Pre-order: the left child is p + 1, before its sibling; the pair becomes p there.
      const bool left = e.node == p + 1;
      if (const Entry* right = left ? small(right_[p]) : nullptr) {
        out.nodes.push_back(p);
        out.at.push_back(kNoBound);  // computed when it is next evaluated
        // Its receivers see one of its lights where they see one of either child's (0 stays
        // unknown).
        out.lanes.push_back(e.lanes && right->lanes ? e.lanes | right->lanes : 0);
        continue;
      }
      if (!left && small(p + 1)) continue;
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
