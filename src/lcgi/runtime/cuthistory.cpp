// Receiver groups' cuts from frame to frame, coarsened one level per frame where they are small.
#include "lcgi/runtime/cuthistory.h"

#include <algorithm>

namespace lcgi {

void CutHistory::Bind(uint32_t groups, uint64_t key, const LightTree& tree) {
  if (cuts_.size() == groups && key_ == key && right_.size() == tree.nodes.size()) return;
  cuts_.assign(groups, {});
  key_ = key;
  right_.assign(tree.nodes.size(), kNoChild);
  for (uint32_t i = 0; i < tree.nodes.size(); ++i) {
    const TreeNode& n = tree.nodes[i];
    if (!n.IsLeaf()) right_[i] = n.right;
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
  return c.kept[i].at == kNoBound ? nullptr : &c.bounds[c.kept[i].at];
}

void CutHistory::Store(uint32_t group, std::span<Entry> cut, std::vector<float>& bounds) {
  if (group >= cuts_.size()) return;
  GroupCut& out = cuts_[group];
  out.nodes.clear();
  out.kept.clear();
  out.bounds.swap(bounds);
  // The small entries by node in an open-addressing table (entry index + 1; 0: empty). No sort:
  // the tree's arrays are larger than the caches, and sorting the cut, or looking up the parent
  // of every entry, took a sixth of the cut time.
  uint32_t bits = 6;
  while ((size_t{1} << bits) < 2 * cut.size()) ++bits;
  const uint32_t mask = (1u << bits) - 1;
  const auto home = [&](uint32_t node) { return (node * 0x9e3779b1u) >> (32 - bits); };
  // (Per thread, reused: an allocation per group cost more than the table's use.)
  thread_local std::vector<uint32_t> table, pair;
  table.assign(size_t{1} << bits, 0);
  for (size_t i = 0; i < cut.size(); ++i) {
    if (!cut[i].small) continue;
    uint32_t h = home(cut[i].node);
    while (table[h]) h = (h + 1) & mask;
    table[h] = static_cast<uint32_t>(i + 1);
  }
  const auto find = [&](uint32_t node) -> uint32_t {  // its entry index + 1, or 0
    for (uint32_t h = home(node);; h = (h + 1) & mask)
      if (!table[h] || cut[table[h] - 1].node == node) return table[h];
  };
  // In pre-order the left child of p is p + 1: a cut node x is a left child exactly when x - 1
  // has children (the node before a right child is the last of its left sibling's subtree, a
  // leaf). A small left child whose sibling is small too becomes their parent, at its place.
  constexpr uint32_t kMerged = 0xffffffffu;  // an entry's sibling took it along
  pair.assign(cut.size(), 0);                // per entry: its sibling's index + 1, or kMerged
  for (size_t i = 0; i < cut.size(); ++i) {
    const uint32_t x = cut[i].node;
    if (!cut[i].small || x == 0 || x > right_.size() || right_[x - 1] == kNoChild) continue;
    if (const uint32_t j = find(right_[x - 1])) {
      pair[i] = j;
      pair[j - 1] = kMerged;
    }
  }
  for (size_t i = 0; i < cut.size(); ++i) {
    const Entry& e = cut[i];
    if (pair[i] == kMerged) continue;
    if (pair[i]) {
      const Entry& right = cut[pair[i] - 1];
      out.nodes.push_back(e.node - 1);
      // Its bounds are computed when it is next evaluated; its receivers see one of its lights
      // where they see one of either child's (0 stays unknown).
      const auto lanes = static_cast<uint16_t>(e.lanes && right.lanes ? e.lanes | right.lanes : 0);
      out.kept.push_back({kNoBound, kNoRep, lanes, 0});
      continue;
    }
    out.nodes.push_back(e.node);
    out.kept.push_back({e.bound, e.rep, e.lanes, e.repLanes});
  }
}

size_t CutHistory::nodes() const {
  size_t n = 0;
  for (const auto& c : cuts_) n += c.nodes.size();
  return n;
}

}  // namespace lcgi
