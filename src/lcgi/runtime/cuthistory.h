// The shared cuts of Lightcuts' receiver groups, kept from frame to frame. With cut reuse each
// group of 16 neighbouring receivers refines one cut through the light tree from its root, and
// about half of the nodes it evaluates are the final cut's ancestors, evaluated only to be
// refined. When the lights move a little from one frame to the next the cuts change a little,
// so a group that starts from its last cut evaluates that cut's nodes and refines from there.
// The start cut follows the lights where they dim: where both children of a node are in the
// stored cut and both are small (a cluster whose bound, or a light whose term, is at most a
// quarter of tau times the estimate for every receiver of the group; a cluster no light of which
// reaches them), the next frame starts from the node instead, one level per frame.
// A cluster's bound of M G for a receiver depends on the tree and the receiver only (not on the
// lights), so the history also keeps, with each cluster of a stored cut, its bounds for the
// group's 16 receivers: the next frame multiplies them by the cluster's new intensity instead
// of computing them again (the same floats: the results do not change).
// The result obeys the same error criterion as a cut from the root (every cluster of each
// receiver's final cut has a bound of at most tau times its estimate) but is not the same cut:
// after the lights dimmed it may be finer, and more accurate, for some frames. A frame's result
// therefore depends on the frames before it; without the history it depends on its lights alone.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "lcgi/precompute/lighttree.h"

namespace lcgi {

/// Per receiver group, the cut of its last frame (after coarsening), as tree node indices.
/// Like ExactTermCache it belongs to one light tree and one set of receiver groups; Bind empties
/// it when handed others.
class CutHistory {
 public:
  /// A node of a group's final cut, whether it may merge with its sibling (see the file),
  /// where its 16 bounds are in Store's bounds (kNoBound: none, a single light), and the
  /// group's receivers that see one of its lights (bit k: receiver k; 0: not known).
  struct Entry {
    uint32_t node;
    bool small;
    uint32_t bound = kNoBound;
    uint16_t lanes = 0;
    uint16_t repLanes = 0;  ///< the receivers that see its representative light rep,
    uint32_t rep = kNoRep;  ///< or kNoRep: not known
  };
  static constexpr uint32_t kNoBound = 0xffffffffu;
  static constexpr uint32_t kNoRep = 0xffffffffu;

  /// For ComputeIrradiance (not thread-safe): empties the history when it was kept for another
  /// group count or key (ExactTermCache::Bind's key, the tree and the receivers sampled, with
  /// what the bounds depend on: the bound variant and the clamp), and takes the tree's right
  /// children.
  void Bind(uint32_t groups, uint64_t key, const LightTree& tree);
  /// Forgets every stored cut.
  void Clear();
  /// The cut the group starts from (empty: from the root). Thread-safe for different groups.
  [[nodiscard]] std::span<const uint32_t> Start(uint32_t group) const;
  /// The 16 bounds of Start(group)[i] as stored, or nullptr (a light, or a node that replaced
  /// its two children).
  [[nodiscard]] const float* Bounds(uint32_t group, size_t i) const;
  /// The visible receivers (Entry::lanes) of Start(group)[i], 0 when not known.
  [[nodiscard]] uint16_t Lanes(uint32_t group, size_t i) const {
    return cuts_[group].kept[i].lanes;
  }
  /// The receivers that see Start(group)[i]'s representative light, if it is still rep (the
  /// tree's choice of representative is stable from frame to frame, and visibility is static);
  /// -1 when not known.
  [[nodiscard]] int32_t RepLanes(uint32_t group, size_t i, uint32_t rep) const {
    const Kept& k = cuts_[group].kept[i];
    return k.rep == rep ? k.repLanes : -1;
  }
  /// Keeps group's final cut for its next frame, coarsened, in the cut's order (a merged pair
  /// at its left child's place); bounds holds 16 floats at each entry's Entry::bound and is
  /// taken (swapped with the group's old bounds, so that the caller reuses their memory).
  /// Thread-safe for different groups.
  void Store(uint32_t group, std::span<Entry> cut, std::vector<float>& bounds);
  /// Nodes stored over all groups.
  [[nodiscard]] size_t nodes() const;

 private:
  // What is kept of a node besides its index: one record, read and written as one stream.
  struct Kept {
    uint32_t at;        // its bounds' offset in bounds, or kNoBound
    uint32_t rep;       // Entry::rep
    uint16_t lanes;     // Entry::lanes
    uint16_t repLanes;  // Entry::repLanes
  };
  struct GroupCut {
    std::vector<uint32_t> nodes;
    std::vector<Kept> kept;     // per node
    std::vector<float> bounds;  // Store's bounds
  };
  std::vector<GroupCut> cuts_;
  std::vector<uint32_t> right_;  // per tree node: its right child (the left is node + 1)
  uint64_t key_ = 0;
};

}  // namespace lcgi
