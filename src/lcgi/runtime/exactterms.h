// The light terms of Lightcuts' exactly summed clusters, kept from frame to frame. With cut
// reuse, a small cluster whose bound is too large for a receiver group is summed exactly over
// its lights (CutOptions::exactLeaves): sixteen receivers times up to a few hundred lights,
// most of the cut's time. A term M G V of a receiver and a light depends on their positions,
// normals and visibility, which the pre-process fixes; only the lights' intensities change
// from frame to frame. The cache keeps a cluster's terms for its group as half floats (vplsoa.h:
// kTermScale), and a later frame's exact sum of that cluster is a dot product of the stored
// terms with the new intensities instead of the terms' computation.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace lcgi {

/// Stored terms of exactly summed clusters, per receiver group and tree node. It belongs to one
/// light tree, one set of receiver groups (ReceiverGroups) and their visibility, like the groups
/// themselves; ComputeIrradiance empties it when it is handed another: another group count, or
/// another key, which folds the clamp, the tree's size and a sample of its nodes, receivers and
/// visibility words (so the sphere and the box tree of one VPL set, alike in size, differ). The
/// terms live in one arena of budget() bytes of address space, taken from memory as they are first
/// written; once it is full, further clusters are summed from the lights as without a cache, until
/// the frames' clusters have moved on (EndFrame): then the cache starts over in the same memory.
class ExactTermCache {
 public:
  explicit ExactTermCache(size_t budgetBytes) : budget_(budgetBytes) {}
  ~ExactTermCache();
  ExactTermCache(const ExactTermCache&) = delete;
  ExactTermCache& operator=(const ExactTermCache&) = delete;

  /// Bytes of stored terms.
  [[nodiscard]] size_t bytes() const;
  [[nodiscard]] size_t budget() const { return budget_; }
  /// Whether an insertion found the budget spent (until the cache is emptied or starts over).
  [[nodiscard]] bool full() const { return used_.load(std::memory_order_relaxed) > budget_; }
  /// Forgets every stored term (and gives their memory back).
  void Clear();

  /// For ComputeIrradiance (not thread-safe): empties the cache when it was filled for another
  /// group count or key (what the terms depend on besides the intensities, see the class).
  void Bind(uint32_t groups, uint64_t key);
  /// The stored terms of node for group (as many half floats as Insert made room for), or an
  /// empty span. Thread-safe for different groups.
  [[nodiscard]] std::span<const uint16_t> Find(uint32_t group, uint32_t node) const;
  /// Room for count half floats of node's terms for group (not stored yet), or nullptr when the
  /// budget is spent. Thread-safe for different groups.
  uint16_t* Insert(uint32_t group, uint32_t node, size_t count);
  /// For ComputeIrradiance, after a frame that summed exactLights lights exactly, stored of them
  /// from stored terms: when the budget is spent and the stored share has fallen below half of
  /// the best share since the cache last started (the light moved and the cuts with it, so the
  /// kept terms are of clusters no longer summed), the terms are forgotten and the next frames
  /// store their own in the memory already taken. True when it started over.
  bool EndFrame(uint64_t exactLights, uint64_t stored);

 private:
  size_t budget_;
  std::byte* arena_ = nullptr;  // budget_ bytes of address space, mapped on first use
  std::atomic<size_t> used_{0};
  // Per group: node -> its terms, an open-addressing table (linear probing, at most half full):
  // a lookup reads one or two cache lines of its group's table, where a node-based map missed
  // the cache twice.
  struct Slot {
    uint32_t node = kEmpty;
    uint32_t count = 0;  // half floats
    uint16_t* terms = nullptr;
  };
  static constexpr uint32_t kEmpty = 0xffffffffu;
  struct Table {
    std::vector<Slot> slots;  // a power of two, or none
    size_t size = 0;
  };
  std::vector<Table> groups_;
  // The slot of slots (a power of two in size, not full) that holds node, or the empty slot
  // where it would go.
  static size_t Probe(const std::vector<Slot>& slots, uint32_t node);
  uint64_t key_ = 0;
  double bestShare_ = 0;  // the largest stored share of a frame since the cache (re)started

  void Forget();  // drops every term, keeps the arena's memory
};

}  // namespace lcgi
