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
  for (auto& g : groups_) g.clear();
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

std::span<const uint16_t> ExactTermCache::Find(uint32_t group, uint32_t node) const {
  const auto& g = groups_[group];
  const auto it = g.find(node);
  return it == g.end() ? std::span<const uint16_t>() : it->second;
}

uint16_t* ExactTermCache::Insert(uint32_t group, uint32_t node, size_t count) {
  // used_ goes past the budget only here, when the arena is full: full() from then on.
  const size_t bytes = (count * sizeof(uint16_t) + 63) & ~size_t{63};  // cache-line aligned
  const size_t at = used_.fetch_add(bytes, std::memory_order_relaxed);
  if (!arena_ || at + bytes > budget_) return nullptr;  // used_ stays above: the arena is full
  auto* terms = reinterpret_cast<uint16_t*>(arena_ + at);
  groups_[group][node] = std::span<uint16_t>(terms, count);
  return terms;
}

}  // namespace lcgi
