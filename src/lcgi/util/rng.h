// Deterministic random numbers: PCG32 (O'Neill 2014) and a stateless hash for per-item streams.
#pragma once

#include <cstddef>
#include <cstdint>

namespace lcgi {

/// SplitMix64 finaliser: a good 64-bit mix, used to derive independent seeds per item.
constexpr uint64_t Mix64(uint64_t z) {
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

/// FNV-1a over the bytes, continuing from h, then the SplitMix finaliser (content hashes of the
/// scene for the cache).
inline uint64_t HashBytes(uint64_t h, const void* data, size_t size) {
  const auto* bytes = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < size; ++i) h = (h ^ bytes[i]) * 0x100000001b3ull;
  return Mix64(h);
}

/// PCG32 (XSH RR): small, fast, statistically good; one stream per seed/sequence pair.
class Rng {
 public:
  explicit Rng(uint64_t seed = 0x853c49e6748fea9bull, uint64_t sequence = 0xda3e39cb94b95bdbull) {
    inc_ = (sequence << 1u) | 1u;
    state_ = 0;
    NextU32();
    state_ += seed;
    NextU32();
  }
  uint32_t NextU32() {
    const uint64_t old = state_;
    state_ = old * 6364136223846793005ull + inc_;
    const auto xorshifted = static_cast<uint32_t>(((old >> 18u) ^ old) >> 27u);
    const auto rot = static_cast<uint32_t>(old >> 59u);
    return (xorshifted >> rot) | (xorshifted << ((-rot) & 31u));
  }
  /// Uniform in [0, 1).
  float NextFloat() { return static_cast<float>(NextU32() >> 8) * 0x1p-24f; }
  /// Uniform integer in [0, n).
  uint32_t NextBelow(uint32_t n) { return static_cast<uint32_t>((uint64_t{NextU32()} * n) >> 32); }

 private:
  uint64_t state_ = 0;
  uint64_t inc_ = 0;
};

}  // namespace lcgi
