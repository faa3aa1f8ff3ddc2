// Stored light terms of exactly summed clusters, in an arena of address space.
#include "lcgi/runtime/exactterms.h"

#include <sys/mman.h>

#include <algorithm>

namespace lcgi {

ExactTermCache::~ExactTermCache() {
  if (arena_) munmap(arena_, budget_);
}

size_t ExactTermCache::bytes() const {
  return std::min(used_.load(std::memory_order_relaxed), budget_);
}

void ExactTermCache::Forget() {
  for (Table& g : groups_) {
    std::fill(g.slots.begin(), g.slots.end(), Slot{});
    g.size = 0;
  }
  used_.store(0, std::memory_order_relaxed);
  bestShare_ = 0;
}

void ExactTermCache::Clear() {
  Forget();
  if (arena_) madvise(arena_, budget_, MADV_DONTNEED);  // the pages back to the system, zeroed
}

bool ExactTermCache::EndFrame(uint64_t exactLights, uint64_t stored) {
  if (exactLights == 0) return false;
  const double share = static_cast<double>(stored) / static_cast<double>(exactLights);
  bestShare_ = std::max(bestShare_, share);
  if (!full() || share >= bestShare_ / 2) return false;
  Forget();
  return true;
}

void ExactTermCache::Bind(uint32_t groups, uint64_t key) {
  if (!arena_ && budget_ > 0) {
    void* p = mmap(nullptr, budget_, PROT_READ | PROT_WRITE,
                   MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
    if (p == MAP_FAILED) {
      budget_ = 0;  // no address space: every cluster is summed from the lights
    } else {
      arena_ = static_cast<std::byte*>(p);
    }
  }
  if (groups_.size() == groups && key_ == key) return;
  Clear();
  groups_.resize(groups);
  key_ = key;
}

size_t ExactTermCache::Probe(const std::vector<Slot>& slots, uint32_t node) {
  const size_t mask = slots.size() - 1;
  // From the home slot (Fibonacci hashing: the tree nodes of one cut are clustered in index).
  size_t h = static_cast<size_t>((uint64_t{node} * 0x9e3779b97f4a7c15ull) >> 32) & mask;
  while (slots[h].node != kEmpty && slots[h].node != node) h = (h + 1) & mask;
  return h;
}

std::span<const uint16_t> ExactTermCache::Find(uint32_t group, uint32_t node) const {
  const Table& g = groups_[group];
  if (g.slots.empty()) return {};
  const Slot& s = g.slots[Probe(g.slots, node)];
  return s.node == node ? std::span<const uint16_t>(s.terms, s.count) : std::span<const uint16_t>();
}

uint16_t* ExactTermCache::Insert(uint32_t group, uint32_t node, size_t count) {
  // used_ goes past the budget only here, when the arena is full: full() from then on.
  const size_t bytes = (count * sizeof(uint16_t) + 63) & ~size_t{63};  // cache-line aligned
  const size_t at = used_.fetch_add(bytes, std::memory_order_relaxed);
  if (!arena_ || at + bytes > budget_) return nullptr;  // used_ stays above: the arena is full
  auto* terms = reinterpret_cast<uint16_t*>(arena_ + at);
  Table& g = groups_[group];
  if (2 * (g.size + 1) > g.slots.size()) {  // grow to keep it at most half full
    std::vector<Slot> old(std::max<size_t>(16, 2 * g.slots.size()));
    old.swap(g.slots);
    for (const Slot& s : old)
      if (s.node != kEmpty) g.slots[Probe(g.slots, s.node)] = s;
  }
  Slot& s = g.slots[Probe(g.slots, node)];
  if (s.node == kEmpty) ++g.size;
  s = {node, static_cast<uint32_t>(count), terms};
  return terms;
}

}  // namespace lcgi
