// Visibility compression: the thesis' base vectors + XOR deltas + bit-block compression (§3.5,
// "Compression"; BC after Johnson 1999, "Performance measurements of compressed bitmap indices"),
// and CRoaring for comparison.
#include "lcgi/precompute/visibilitycompression.h"

#include <roaring/roaring.h>
#if defined(__BMI2__)
#include <immintrin.h>
#endif
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cstring>
#include <limits>

#include "lcgi/util/error.h"

namespace lcgi {

namespace {

constexpr uint32_t kNone = 0xffffffffu;

/// Row r's words (also for a matrix without columns, where BitMatrix::RowWords cannot be used).
inline const uint64_t* RowOf(const BitMatrix& m, uint32_t r) {
  return m.words().data() + size_t{r} * m.stride();
}
inline uint64_t* RowOf(BitMatrix& m, uint32_t r) {
  return m.words().data() + size_t{r} * m.stride();
}

/// Appends bit fields, least significant bit first, to 64-bit words.
class BitWriter {
 public:
  explicit BitWriter(std::vector<uint64_t>& words) : words_(words) {}
  /// Appends the low n bits of v (n <= 64).
  void Put(uint64_t v, uint32_t n) {
    if (n == 0) return;
    if (n < 64) v &= (uint64_t{1} << n) - 1;
    const uint32_t shift = static_cast<uint32_t>(bits_ & 63);
    if (shift == 0) words_.push_back(0);
    words_.back() |= v << shift;
    if (shift + n > 64) words_.push_back(v >> (64 - shift));
    bits_ += n;
  }
  /// n one bits (any n).
  void Ones(uint32_t n) {
    for (; n >= 64; n -= 64) Put(~uint64_t{0}, 64);
    Put(~uint64_t{0}, n);
  }
  [[nodiscard]] uint64_t bits() const { return bits_; }

 private:
  std::vector<uint64_t>& words_;
  uint64_t bits_ = 0;
};

/// 64 bits of a bit string starting at bit pos; the caller guarantees word (pos >> 6) + 1 exists.
inline uint64_t Get64(const uint64_t* words, uint64_t pos) {
  const uint64_t w = pos >> 6;
  const uint32_t s = static_cast<uint32_t>(pos & 63);
  return s ? (words[w] >> s) | (words[w + 1] << (64 - s)) : words[w];
}
/// At least 57 bits of a bit string from bit pos (one unaligned load; the bits above 57 may be
/// garbage): for short fields. The caller guarantees 8 bytes from byte pos / 8 exist.
inline uint64_t Peek(const uint64_t* words, uint64_t pos) {
  uint64_t v;
  std::memcpy(&v, reinterpret_cast<const uint8_t*>(words) + (pos >> 3), 8);
  return v >> (pos & 7);
}
/// The low n bits set, 1 <= n <= 64.
inline uint64_t LowBits(uint32_t n) {
  return ~uint64_t{0} >> (64 - n);
}
/// The low n bits set, 0 <= n <= 64.
inline uint64_t LowBits0(uint32_t n) {
#if defined(__BMI2__)
  return _bzhi_u64(~uint64_t{0}, n);
#else
  return n ? LowBits(n) : 0;
#endif
}
/// n bits (n < 64) at pos.
inline uint64_t Get(const uint64_t* words, uint64_t pos, uint32_t n) {
  return Get64(words, pos) & ((uint64_t{1} << n) - 1);
}

/// Hamming distance of two rows, or some value >= bound once it is reached.
uint32_t HammingBounded(const uint64_t* a, const uint64_t* b, uint32_t words, uint32_t bound) {
  uint32_t d = 0;
  uint32_t w = 0;
  for (; w + 8 <= words; w += 8) {
    for (uint32_t k = 0; k < 8; ++k) d += std::popcount(a[w + k] ^ b[w + k]);
    if (d >= bound) return d;
  }
  for (; w < words; ++w) d += std::popcount(a[w] ^ b[w]);
  return d;
}

constexpr uint32_t kSegments = 8;
using SegmentCounts = std::array<uint16_t, kSegments>;

/// Popcounts of kSegments slices of a row: sum |a_s - b_s| is a lower bound of the Hamming
/// distance, used to skip bases without comparing them.
SegmentCounts Segments(const uint64_t* row, uint32_t words) {
  SegmentCounts c{};
  for (uint32_t s = 0; s < kSegments; ++s) {
    const uint32_t w0 = words * s / kSegments, w1 = words * (s + 1) / kSegments;
    uint32_t n = 0;
    for (uint32_t w = w0; w < w1; ++w) n += std::popcount(row[w]);
    c[s] = static_cast<uint16_t>(std::min(n, 65535u));
  }
  return c;
}

/// The positions of the ones of a delta row (words), in order.
template <class F>
void ForEachOne(const uint64_t* words, uint32_t stride, F&& f) {
  for (uint32_t w = 0; w < stride; ++w)
    for (uint64_t x = words[w]; x; x &= x - 1)
      f(w * 64 + static_cast<uint32_t>(std::countr_zero(x)));
}

/// Reads with bounds checks for Deserialize.
class ByteReader {
 public:
  ByteReader(std::span<const uint8_t> bytes, const std::string& where)
      : bytes_(bytes), where_(where) {}
  template <class T>
  T Read() {
    T v;
    Need(sizeof(T), "a header field");
    std::memcpy(&v, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  template <class T>
  void ReadArray(std::vector<T>& out, uint64_t count, const char* what) {
    // count * sizeof(T) may overflow: compare in elements.
    if (count > (bytes_.size() - pos_) / sizeof(T))
      throw Error(where_ + ": " + what + " needs " + std::to_string(count) + " x " +
                  std::to_string(sizeof(T)) + " bytes, only " +
                  std::to_string(bytes_.size() - pos_) + " left");
    out.resize(count);
    if (count) std::memcpy(out.data(), bytes_.data() + pos_, count * sizeof(T));
    pos_ += count * sizeof(T);
  }
  [[nodiscard]] size_t remaining() const { return bytes_.size() - pos_; }

 private:
  void Need(uint64_t n, const char* what) const {
    if (n > bytes_.size() - pos_)
      throw Error(where_ + ": " + what + " needs " + std::to_string(n) + " bytes, only " +
                  std::to_string(bytes_.size() - pos_) + " left");
  }
  std::span<const uint8_t> bytes_;
  const std::string& where_;
  size_t pos_ = 0;
};

template <class T>
void Append(std::vector<uint8_t>& out, const T* data, size_t count) {
  const auto* p = reinterpret_cast<const uint8_t*>(data);
  out.insert(out.end(), p, p + count * sizeof(T));
}
template <class T>
void Append(std::vector<uint8_t>& out, T v) {
  Append(out, &v, 1);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Clustering (thesis §3.5): "For each bit-vector there is searched for a base vector with a
// Hamming distance of at most h. If it does not exist, a new base vector is created that is
// equal to the bit-vector." We take the nearest such base (not the first), scanning the newest
// bases first and skipping bases by a segment-popcount lower bound.

RowClustering ClusterRows(const BitMatrix& m, uint32_t maxDistance) {
  RowClustering c;
  const uint32_t stride = m.stride();
  c.rowBase.resize(m.rows());
  std::vector<SegmentCounts> baseSegments;
  for (uint32_t r = 0; r < m.rows(); ++r) {
    const uint64_t* row = RowOf(m, r);
    const SegmentCounts seg = Segments(row, stride);
    uint32_t best = kNone, bound = maxDistance + 1;
    for (uint32_t b = static_cast<uint32_t>(c.baseRows.size()); b-- > 0;) {
      const SegmentCounts& bs = baseSegments[b];
      uint32_t lower = 0;
      for (uint32_t s = 0; s < kSegments; ++s)
        lower += bs[s] > seg[s] ? bs[s] - seg[s] : seg[s] - bs[s];
      if (lower >= bound) continue;
      const uint32_t d = HammingBounded(row, RowOf(m, c.baseRows[b]), stride, bound);
      if (d < bound) {
        bound = d, best = b;
        if (d == 0) break;
      }
    }
    if (best == kNone) {
      best = static_cast<uint32_t>(c.baseRows.size());
      c.baseRows.push_back(r);
      baseSegments.push_back(seg);
    }
    c.rowBase[r] = best;
  }
  return c;
}

// ---------------------------------------------------------------------------------------------
// The thesis' scheme, with dictionary coded bases.

namespace {

/// Geometry of the BC streams of one block size.
struct BcShape {
  uint32_t bits = 32, shift = 5, blocks = 0;
  uint64_t header = 0;  ///< bits before the counts: K flags
  BcShape(uint32_t blockBits, uint32_t cols)
      : bits(blockBits),
        shift(static_cast<uint32_t>(std::countr_zero(blockBits))),
        blocks((cols + blockBits - 1) >> shift),
        header(blocks) {}
};

/// The columns' bits of word w of a row of cols columns (all ones but in the last word).
inline uint64_t ColumnMask(uint32_t cols, uint32_t w) {
  const uint32_t rest = cols - w * 64;
  return rest >= 64 ? ~uint64_t{0} : LowBits0(rest);
}

/// Flags of blocks [k0, min(k0 + 64, blocks)) of a stream starting at o0.
inline uint64_t Flags(const uint64_t* s, uint64_t o0, uint32_t k0, uint32_t blocks) {
  const uint64_t f = Get64(s, o0 + k0);
  return blocks - k0 < 64 ? f & ((uint64_t{1} << (blocks - k0)) - 1) : f;
}

/// Ones of a BC stream whose counts and positions take n bits: n / (1 + shift), by a constant
/// divisor (a division by a variable costs tens of cycles, more than the rest of a query).
inline uint64_t OnesOf(uint64_t n, uint32_t shift) {
  switch (shift) {
    case 3:
      return n / 4;
    case 4:
      return n / 5;
    case 5:
      return n / 6;
    default:
      return n / 7;
  }
}

/// Appends the BC stream of the vector words (stride words; nothing when it is zero).
void PutBc(BitWriter& out, const uint64_t* v, uint32_t stride, const BcShape& shape) {
  bool any = false;
  for (uint32_t w = 0; w < stride && !any; ++w) any = v[w] != 0;
  if (!any) return;
  const uint32_t b = shape.bits, perWord = 64 / b;
  const uint64_t mask = b == 64 ? ~uint64_t{0} : (uint64_t{1} << b) - 1;
  auto block = [&](uint32_t k) { return (v[k / perWord] >> ((k % perWord) * b)) & mask; };
  for (uint32_t k0 = 0; k0 < shape.blocks; k0 += 64) {
    uint64_t flags = 0;
    const uint32_t n = std::min(64u, shape.blocks - k0);
    for (uint32_t k = 0; k < n; ++k) flags |= uint64_t{block(k0 + k) != 0} << k;
    out.Put(flags, n);
  }
  for (uint32_t k = 0; k < shape.blocks; ++k)
    if (const uint64_t x = block(k)) {
      out.Ones(static_cast<uint32_t>(std::popcount(x)) - 1);
      out.Put(0, 1);
    }
  for (uint32_t k = 0; k < shape.blocks; ++k)
    for (uint64_t x = block(k); x; x &= x - 1)
      out.Put(static_cast<uint64_t>(std::countr_zero(x)), shape.shift);
}

/// Calls f(position) for each one of the BC stream [o0, o1), in increasing order.
template <class F>
void ForEachBcOne(const uint64_t* s, uint64_t o0, uint64_t o1, const BcShape& shape, F&& f) {
  if (o0 == o1) return;
  const uint64_t counts = o0 + shape.header;
  const uint64_t positions = counts + OnesOf(o1 - counts, shape.shift);
  uint64_t u = 0;
  for (uint32_t k0 = 0; k0 < shape.blocks; k0 += 64)
    for (uint64_t fl = Flags(s, o0, k0, shape.blocks); fl; fl &= fl - 1) {
      const uint32_t k = k0 + static_cast<uint32_t>(std::countr_zero(fl));
      const uint32_t count = static_cast<uint32_t>(std::countr_one(Get64(s, counts + u))) + 1;
      uint64_t pos = positions + u * shape.shift;
      u += count;
      for (uint32_t j = 0; j < count; ++j, pos += shape.shift)
        f((k << shape.shift) + static_cast<uint32_t>(Get(s, pos, shape.shift)));
    }
}

/// Bit offset, from pos, just past the k-th zero (k counted from 0) of a bit string: the start
/// of the (k + 1)-th unary count. The caller guarantees that many zeros exist.
inline uint64_t SkipZeros(const uint64_t* s, uint64_t pos, uint32_t k) {
  for (;; pos += 64) {
    const uint64_t zeros = ~Get64(s, pos);
    const auto z = static_cast<uint32_t>(std::popcount(zeros));
    if (k < z) {
#if defined(__BMI2__)
      const uint64_t bit = _pdep_u64(uint64_t{1} << k, zeros);
#else
      uint64_t x = zeros;
      for (uint32_t i = 0; i < k; ++i) x &= x - 1;
      const uint64_t bit = x & (~x + 1);
#endif
      return pos + static_cast<uint64_t>(std::countr_zero(bit)) + 1;
    }
    k -= z;
  }
}

/// The number of flagged blocks before block kb of the BC stream at o0: a popcount of the flags,
/// the first two words without a loop (the usual case: up to 128 blocks).
[[gnu::always_inline]] inline uint32_t FlaggedBefore(const uint64_t* s, uint64_t o0, uint32_t kb) {
  uint32_t before =
      static_cast<uint32_t>(std::popcount(Get64(s, o0) & LowBits0(std::min(64u, kb)))) +
      static_cast<uint32_t>(std::popcount(Get64(s, kb > 64 ? o0 + 64 : o0) &
                                          LowBits0(kb > 64 ? std::min(64u, kb - 64) : 0)));
  for (uint32_t k0 = 128; k0 < kb; k0 += 64)
    before +=
        static_cast<uint32_t>(std::popcount(Get64(s, o0 + k0) & LowBits(std::min(64u, kb - k0))));
  return before;
}

/// Bit offset, from pos, just past the k-th zero (k counted from 1) of a bit string; pos when k
/// is 0. Without a branch when the k zeros are within 64 bits.
[[gnu::always_inline]] inline uint64_t PastZeros(const uint64_t* s, uint64_t pos, uint32_t k) {
  uint64_t zeros = ~Get64(s, pos);
  for (auto z = static_cast<uint32_t>(std::popcount(zeros)); k > z;
       z = static_cast<uint32_t>(std::popcount(zeros))) {
    k -= z, pos += 64;
    zeros = ~Get64(s, pos);
  }
#if defined(__BMI2__)
  const uint64_t bits = _pdep_u64(LowBits0(k), zeros);
#else
  uint64_t bits = 0, x = zeros;
  for (uint32_t i = 0; i < k; ++i) bits |= x & (~x + 1), x &= x - 1;
#endif
  return pos + 64 - static_cast<uint64_t>(std::countl_zero(bits));
}

/// The ones of block k of the non-empty BC stream [o0, o1), as bits of the 64-bit word of
/// columns that holds the block (0 when the block is not flagged). Without a branch apart from
/// the skips over long flags and counts and blocks with more than 8 ones.
[[gnu::always_inline]] inline uint64_t BlockOnes(const uint64_t* s, uint64_t o0, uint64_t o1,
                                                 const BcShape shape, uint32_t k) {
  const uint64_t counts = o0 + shape.header;
  const uint64_t positions = counts + OnesOf(o1 - counts, shape.shift);
  const uint64_t u = PastZeros(s, counts, FlaggedBefore(s, o0, k)) - counts;
  const uint32_t flagged = static_cast<uint32_t>(Peek(s, o0 + k) & 1);
  const uint32_t n =
      (static_cast<uint32_t>(std::countr_one(Get64(s, counts + u))) + 1) & (0u - flagged);
  uint64_t pos = positions + u * shape.shift;
  const uint64_t p = Peek(s, pos);  // 8 positions of at most 6 bits
  const uint64_t field = shape.bits - 1;
  const uint32_t base = (k << shape.shift) & 63;
  uint64_t t = 0;
  for (uint32_t j = 0; j < 8; ++j)
    t |= (uint64_t{j < n} << base) << ((p >> (j * shape.shift)) & field);
  if (n > 8) [[unlikely]]
    for (uint32_t j = 8; j < n; ++j)
      t |= uint64_t{1} << ((base + Get(s, pos + j * shape.shift, shape.shift)) & 63);
  return t;
}

/// The ones of the BC stream [o0, o1) in its flagged blocks among [kb, kb + 64 / b): flags holds
/// their flag bits (bit i for block kb + i, at least one set). Returns them as bits of the
/// 64-bit word of columns that holds block kb.
[[gnu::always_inline]] inline uint64_t OnesInWord(const uint64_t* s, uint64_t o0, uint64_t o1,
                                                  const BcShape shape, uint32_t kb,
                                                  uint64_t flags) {
  // The counts of the flagged blocks before kb, skipped: u = the ones before block kb.
  const uint64_t counts = o0 + shape.header;
  const uint64_t positions = counts + OnesOf(o1 - counts, shape.shift);
  uint64_t u = PastZeros(s, counts, FlaggedBefore(s, o0, kb)) - counts;
  uint64_t t = 0;
  const uint32_t mask = 63;
  for (; flags; flags &= flags - 1) {
    const uint32_t k = kb + static_cast<uint32_t>(std::countr_zero(flags));
    const uint32_t n = static_cast<uint32_t>(std::countr_one(Get64(s, counts + u))) + 1;
    uint64_t pos = positions + u * shape.shift;
    u += n;
    for (uint32_t j = 0; j < n; ++j, pos += shape.shift)
      t |= uint64_t{1} << (((k << shape.shift) + Get(s, pos, shape.shift)) & mask);
  }
  return t;
}

/// Walks the ones of a BC stream from the start of block kb up to block ke: next is the next
/// position (kNone past block ke), ones_before the number of ones before block kb (when asked).
class BcCursor {
 public:
  [[gnu::always_inline]] BcCursor(const uint64_t* s, uint64_t o0, uint64_t o1, const BcShape& shape,
                                  uint32_t kb, uint32_t ke, bool rank)
      : s_(s), o0_(o0), shape_(shape), ke_(ke) {
    if (o0 == o1) return;
    // Any flagged block in [kb, ke]? If not, and no rank is asked, nothing to walk.
    bool flagged = false;
    for (uint32_t k = kb; k <= ke && !flagged; k += 64) {
      const uint32_t n = std::min(64u, ke + 1 - k);
      const uint64_t f = Get64(s, o0 + k);
      flagged = (n == 64 ? f : f & ((uint64_t{1} << n) - 1)) != 0;
    }
    if (!flagged && !rank) return;
    // The counts start after the flags, the positions after the counts (one count bit per one:
    // ones = (length - blocks) / (1 + shift)). Skip the counts of the flagged blocks before kb.
    counts_ = o0 + shape.header;
    positions_ = counts_ + OnesOf(o1 - counts_, shape.shift);
    uint32_t before = 0;
    for (uint32_t k0 = 0; k0 < kb; k0 += 64) {
      const uint32_t n = std::min(64u, kb - k0);
      const uint64_t f = Get64(s, o0 + k0);
      before += static_cast<uint32_t>(std::popcount(n == 64 ? f : f & ((uint64_t{1} << n) - 1)));
    }
    u_ = before ? SkipZeros(s, counts_, before - 1) - counts_ : 0;
    onesBefore = u_;
    if (!flagged) return;
    k0_ = kb & ~63u;
    f_ = Flags(s, o0, k0_, shape.blocks) & (~uint64_t{0} << (kb - k0_));
    Advance();
  }
  [[gnu::always_inline]] void Advance() {
    while (left_ == 0) {
      while (f_ == 0) {
        k0_ += 64;
        if (k0_ > ke_ || k0_ >= shape_.blocks) return void(next = kNone);
        f_ = Flags(s_, o0_, k0_, shape_.blocks);
      }
      block_ = k0_ + static_cast<uint32_t>(std::countr_zero(f_));
      f_ &= f_ - 1;
      if (block_ > ke_) return void(next = kNone);
      left_ = static_cast<uint32_t>(std::countr_one(Get64(s_, counts_ + u_))) + 1;
      pos_ = positions_ + u_ * shape_.shift;
      u_ += left_;
    }
    next = (block_ << shape_.shift) + static_cast<uint32_t>(Get(s_, pos_, shape_.shift));
    pos_ += shape_.shift;
    --left_;
  }

  uint32_t next = kNone;
  uint64_t onesBefore = 0;

 private:
  const uint64_t* s_;
  uint64_t o0_;
  BcShape shape_;
  uint32_t ke_;
  uint64_t counts_ = 0, positions_ = 0, u_ = 0, pos_ = 0, f_ = 0;
  uint32_t k0_ = 0, block_ = 0, left_ = 0;
};

/// Throws Error(row + "...") unless [o0, o1) is a well-formed BC stream of cols columns.
void ValidateBc(const uint64_t* s, uint64_t o0, uint64_t o1, const BcShape& shape, uint32_t cols,
                const std::string& row) {
  if (o0 == o1) return;
  if (o1 - o0 < shape.header) throw Error(row + "stream shorter than its block flags");
  if ((o1 - o0 - shape.header) % (1 + shape.shift) != 0)
    throw Error(row + "stream length is not flags + (1 + log2 b) bits per one");
  const uint64_t counts = o0 + shape.header, ones = (o1 - counts) / (1 + shape.shift);
  const uint64_t positions = counts + ones;
  uint64_t u = 0;
  for (uint32_t k0 = 0; k0 < shape.blocks; k0 += 64)
    for (uint64_t f = Flags(s, o0, k0, shape.blocks); f; f &= f - 1) {
      const uint32_t k = k0 + static_cast<uint32_t>(std::countr_zero(f));
      if (u >= ones) throw Error(row + "no count for block " + std::to_string(k));
      const uint32_t count = static_cast<uint32_t>(std::countr_one(Get64(s, counts + u))) + 1;
      if (count > shape.bits || ones - u < count)
        throw Error(row + "block " + std::to_string(k) + " has a bad count");
      uint64_t pos = positions + u * shape.shift;
      u += count;
      uint32_t previous = 0;
      for (uint32_t j = 0; j < count; ++j, pos += shape.shift) {
        const auto i = static_cast<uint32_t>(Get(s, pos, shape.shift));
        const uint32_t c = (k << shape.shift) + i;
        if ((j > 0 && i <= previous) || c >= cols)
          throw Error(row + "block " + std::to_string(k) + " has a bad position");
        previous = i;
      }
    }
  if (u != ones) throw Error(row + "more counts than flagged blocks");
}

inline uint32_t IndexBits(uint32_t count) {
  return count > 1 ? static_cast<uint32_t>(std::bit_width(count - 1)) : 0;
}

}  // namespace

CompressedVisibility CompressedVisibility::Compress(const BitMatrix& m,
                                                    const CompressionOptions& options) {
  const uint32_t b = options.blockBits;
  if (b != 0 && b != 8 && b != 16 && b != 32 && b != 64)
    throw Error("visibility compression: block size must be 8, 16, 32 or 64 bits, not " +
                std::to_string(b));
  // Automatic h and b: the smallest result of the candidates; one clustering per h (in
  // parallel), every block size encoded from it. Ties go to the earlier candidate.
  const uint32_t cols = std::max(1u, m.cols());
  std::vector<uint32_t> hs = {options.maxDistance};
  if (!options.maxDistance)
    hs = {std::max(1u, cols / 256), std::max(1u, cols / 128), std::max(1u, cols / 64),
          std::max(1u, cols / 32), std::max(1u, cols / 16)};
  std::vector<uint32_t> bs = {b};
  if (!b) bs = {16, 32, 64};
  std::vector<CompressedVisibility> results(hs.size());
  tbb::parallel_for(size_t{0}, hs.size(), [&](size_t i) {
    const RowClustering clustering = ClusterRows(m, hs[i]);
    for (uint32_t block : bs) {
      CompressedVisibility v = Encode(m, clustering, hs[i], block);
      if (block == bs.front() || v.SizeInBytes() < results[i].SizeInBytes())
        results[i] = std::move(v);
    }
  });
  size_t best = 0;
  for (size_t i = 1; i < results.size(); ++i)
    if (results[i].SizeInBytes() < results[best].SizeInBytes()) best = i;
  return std::move(results[best]);
}

CompressedVisibility CompressedVisibility::Encode(const BitMatrix& m, const RowClustering& clusters,
                                                  uint32_t h, uint32_t blockBits) {
  CompressedVisibility c;
  c.rows_ = m.rows();
  c.cols_ = m.cols();
  c.stride_ = m.stride();
  c.maxDistance_ = h;
  c.blockBits_ = blockBits;
  c.blockShift_ = static_cast<uint32_t>(std::countr_zero(blockBits));
  c.baseCount_ = static_cast<uint32_t>(clusters.baseRows.size());
  // Base indices, bit-packed.
  c.baseIndexBits_ = IndexBits(c.baseCount_);
  {
    BitWriter out(c.rowBaseBits_);
    for (uint32_t r = 0; r < c.rows_; ++r) out.Put(clusters.rowBase[r], c.baseIndexBits_);
    c.rowBaseBits_.push_back(0);
  }
  // Delta streams.
  const BcShape shape(blockBits, c.cols_);
  std::vector<uint64_t> offsets(size_t{c.rows_} + 1, 0);
  std::vector<uint64_t> delta(c.stride_);
  {
    BitWriter out(c.stream_);
    for (uint32_t r = 0; r < c.rows_; ++r) {
      offsets[r] = out.bits();
      const uint64_t* row = RowOf(m, r);
      const uint64_t* b = RowOf(m, clusters.baseRows[clusters.rowBase[r]]);
      for (uint32_t w = 0; w < c.stride_; ++w) delta[w] = row[w] ^ b[w];
      PutBc(out, delta.data(), c.stride_, shape);
    }
    offsets[c.rows_] = out.bits();
    c.stream_.push_back(0);
  }
  // Bases: per word position the sorted distinct words that are neither zero nor all ones.
  auto base = [&](uint32_t b) { return RowOf(m, clusters.baseRows[b]); };
  c.dictStart_.assign(size_t{c.stride_} + 1, 0);
  uint64_t largest = 0;
  for (uint32_t w = 0; w < c.stride_; ++w) {
    const uint64_t ones = ColumnMask(c.cols_, w);
    const size_t first = c.dict_.size();
    for (uint32_t b = 0; b < c.baseCount_; ++b)
      if (const uint64_t x = base(b)[w]; x != 0 && x != ones) c.dict_.push_back(x);
    std::sort(c.dict_.begin() + static_cast<std::ptrdiff_t>(first), c.dict_.end());
    c.dict_.erase(std::unique(c.dict_.begin() + static_cast<std::ptrdiff_t>(first), c.dict_.end()),
                  c.dict_.end());
    c.dictStart_[w + 1] = c.dict_.size();
    largest = std::max<uint64_t>(largest, c.dict_.size() - first);
  }
  if (largest > 0xffffffffu) throw Error("visibility compression: too many distinct base words");
  c.wordIndexBits_ = IndexBits(static_cast<uint32_t>(largest));
  // Word kinds (two bit planes) and the dictionary words' indices, base after base.
  c.baseIndexStart_.assign(size_t{c.baseCount_} + 1, 0);
  {
    BitWriter dictBits(c.dictWordBits_), onesBits(c.onesWordBits_), indices(c.wordIndices_);
    uint64_t count = 0;
    for (uint32_t b = 0; b < c.baseCount_; ++b) {
      c.baseIndexStart_[b] = count;
      for (uint32_t w = 0; w < c.stride_; ++w) {
        const uint64_t x = base(b)[w], ones = ColumnMask(c.cols_, w);
        const bool isDict = x != 0 && x != ones;
        dictBits.Put(isDict, 1);
        onesBits.Put(x != 0 && x == ones, 1);
        if (!isDict) continue;
        const auto* first = c.dict_.data() + c.dictStart_[w];
        const auto* last = c.dict_.data() + c.dictStart_[w + 1];
        indices.Put(static_cast<uint64_t>(std::lower_bound(first, last, x) - first),
                    c.wordIndexBits_);
        ++count;
      }
    }
    c.baseIndexStart_[c.baseCount_] = count;
  }
  c.dictWordBits_.push_back(0);
  c.onesWordBits_.push_back(0);
  c.wordIndices_.push_back(0);
  // Offsets: a 64-bit anchor per group of 1 << g rows and 32 bits per row; the largest g <= 6
  // whose groups all span fewer than 2^32 bits (g = 0 always fits: a row's relative offset is 0).
  for (c.groupShift_ = 6;; --c.groupShift_) {
    bool fits = true;
    for (uint64_t r = 0; r <= c.rows_ && fits; r += uint64_t{1} << c.groupShift_) {
      const uint64_t last = std::min<uint64_t>(c.rows_, r + (uint64_t{1} << c.groupShift_) - 1);
      fits = offsets[last] - offsets[r] <= 0xffffffffu;
    }
    if (fits || c.groupShift_ == 0) break;
  }
  c.anchor_.resize((size_t{c.rows_} >> c.groupShift_) + 1);
  c.rowRel_.resize(size_t{c.rows_} + 1);
  for (uint32_t r = 0; r <= c.rows_; ++r) {
    if ((r & ((1u << c.groupShift_) - 1)) == 0) c.anchor_[r >> c.groupShift_] = offsets[r];
    c.rowRel_[r] = static_cast<uint32_t>(offsets[r] - c.anchor_[r >> c.groupShift_]);
  }
  return c;
}

uint64_t CompressedVisibility::BaseBytes() const {
  const uint64_t kindWords = (uint64_t{baseCount_} * stride_ + 63) / 64;
  return (dictStart_.size() + dict_.size() + baseIndexStart_.size()) * 8 + 2 * kindWords * 8 +
         (dictionaryBaseWords() * wordIndexBits_ + 63) / 64 * 8;
}

uint64_t CompressedVisibility::SizeInBytes() const {
  return BaseBytes() + (rowBaseBits_.empty() ? 0 : (rowBaseBits_.size() - 1) * 8) +
         anchor_.size() * 8 + rowRel_.size() * 4 + (deltaBits() + 63) / 64 * 8;
}

bool CompressedVisibility::RowView::AnyInRangeDecoding(uint32_t begin, uint32_t end) const {
  const BcShape shape(1u << shift_, cols_);
  const uint64_t* ds = ds_;
  const uint64_t o0 = o0_, o1 = o1_;
  const uint32_t w0 = begin >> 6, w1 = (end - 1) >> 6;
  const uint64_t first = ~uint64_t{0} << (begin & 63);
  const uint64_t last = ~uint64_t{0} >> (63 - ((end - 1) & 63));
  const uint32_t dkb = begin >> shift_, dke = (end - 1) >> shift_;
  bool delta = false;  // any delta one in the blocks of the range?
  if (o0 != o1)
    for (uint32_t k = dkb; k <= dke && !delta; k += 64)
      delta = (Get64(ds, o0 + k) & LowBits(std::min(64u, dke + 1 - k))) != 0;
  if (!delta) {
    // The base alone: a whole word inside the range that is not zero answers true.
    if (w0 == w1) return (BaseWord(w0) & first & last) != 0;
    if (w1 - w0 > 1 &&
        (Rank(dictBits_, kb_ + w0 + 1, w1 - w0 - 1) || Rank(onesBits_, kb_ + w0 + 1, w1 - w0 - 1)))
      return true;
    return (BaseWord(w0) & first) != 0 || (BaseWord(w1) & last) != 0;
  }
  if (w0 == w1) {
    const uint64_t flags = Peek(ds, o0 + dkb) & LowBits(dke - dkb + 1);
    const uint64_t ones =
        dkb == dke ? BlockOnes(ds, o0, o1, shape, dkb) : OnesInWord(ds, o0, o1, shape, dkb, flags);
    return ((BaseWord(w0) ^ ones) & first & last) != 0;
  }
  // Word by word: the base's words (the dictionary indices in order from the first) xor the
  // delta's ones in the range.
  BcCursor dc(ds, o0, o1, shape, dkb, dke, false);
  while (dc.next < begin) dc.Advance();
  uint64_t index = ib_ + uint64_t{Rank(dictBits_, kb_, w0)} * indexBits_;
  const uint64_t indexMask = indexBits_ ? LowBits(indexBits_) : 0;
  for (uint32_t w = w0; w <= w1; ++w) {
    uint64_t word;
    if (Peek(dictBits_, kb_ + w) & 1) {
      word = dict_[dictStart_[w] + (Peek(indices_, index) & indexMask)];
      index += indexBits_;
    } else {
      word = 0 - (Peek(onesBits_, kb_ + w) & 1);
    }
    for (const uint32_t limit = (w + 1) * 64; dc.next < limit; dc.Advance())
      word ^= uint64_t{1} << (dc.next & 63);
    if (w == w0) word &= first;
    if (w == w1) word &= last;
    if (word) return true;
  }
  return false;
}

void CompressedVisibility::DecodeBase(uint32_t b, uint64_t* words) const {
  const uint64_t kb = uint64_t{b} * stride_;
  uint64_t index = baseIndexStart_[b] * wordIndexBits_;
  for (uint32_t w = 0; w < stride_; ++w) {
    if (Get(dictWordBits_.data(), kb + w, 1)) {
      words[w] = dict_[dictStart_[w] + Get(wordIndices_.data(), index, wordIndexBits_)];
      index += wordIndexBits_;
    } else {
      words[w] = Get(onesWordBits_.data(), kb + w, 1) ? ColumnMask(cols_, w) : 0;
    }
  }
}

void CompressedVisibility::DecodeRow(uint32_t r, uint64_t* words) const {
  DecodeBase(RowBase(r), words);
  ForEachBcOne(stream_.data(), RowOffset(r), RowOffset(r + 1), BcShape(blockBits_, cols_),
               [&](uint32_t c) { words[c >> 6] ^= uint64_t{1} << (c & 63); });
}

BitMatrix CompressedVisibility::Decode() const {
  BitMatrix m(rows_, cols_);
  tbb::parallel_for(tbb::blocked_range<uint32_t>(0, rows_, 256), [&](const auto& range) {
    for (uint32_t r = range.begin(); r < range.end(); ++r) DecodeRow(r, RowOf(m, r));
  });
  return m;
}

void CompressedVisibility::Serialize(std::vector<uint8_t>& out) const {
  const uint64_t streamWords = (deltaBits() + 63) / 64;
  for (uint32_t v : {rows_, cols_, maxDistance_, blockBits_, baseCount_, baseIndexBits_,
                     groupShift_, wordIndexBits_})
    Append(out, v);
  Append(out, uint64_t{dict_.size()});
  Append(out, uint64_t{wordIndices_.size() - 1});
  Append(out, streamWords);
  Append(out, dictStart_.data(), dictStart_.size());
  Append(out, dict_.data(), dict_.size());
  Append(out, dictWordBits_.data(), dictWordBits_.size() - 1);
  Append(out, onesWordBits_.data(), onesWordBits_.size() - 1);
  Append(out, wordIndices_.data(), wordIndices_.size() - 1);
  Append(out, rowBaseBits_.data(), rowBaseBits_.size() - 1);
  Append(out, anchor_.data(), anchor_.size());
  Append(out, rowRel_.data(), rowRel_.size());
  Append(out, stream_.data(), streamWords);
}

CompressedVisibility CompressedVisibility::Deserialize(std::span<const uint8_t> bytes,
                                                       const std::string& where) {
  ByteReader in(bytes, where);
  CompressedVisibility c;
  c.rows_ = in.Read<uint32_t>();
  c.cols_ = in.Read<uint32_t>();
  c.maxDistance_ = in.Read<uint32_t>();
  c.blockBits_ = in.Read<uint32_t>();
  c.baseCount_ = in.Read<uint32_t>();
  c.baseIndexBits_ = in.Read<uint32_t>();
  c.groupShift_ = in.Read<uint32_t>();
  c.wordIndexBits_ = in.Read<uint32_t>();
  const auto dictWords = in.Read<uint64_t>();
  const auto indexWords = in.Read<uint64_t>();
  const auto streamWords = in.Read<uint64_t>();
  if (c.blockBits_ != 8 && c.blockBits_ != 16 && c.blockBits_ != 32 && c.blockBits_ != 64)
    throw Error(where + ": delta block size " + std::to_string(c.blockBits_) +
                " is not 8, 16, 32 or 64");
  if (c.cols_ > (1u << 30)) throw Error(where + ": " + std::to_string(c.cols_) + " columns");
  if (c.baseCount_ > c.rows_ || (c.rows_ > 0 && c.baseCount_ == 0))
    throw Error(where + ": " + std::to_string(c.baseCount_) + " base vectors for " +
                std::to_string(c.rows_) + " rows");
  if (c.baseIndexBits_ != IndexBits(c.baseCount_))
    throw Error(where + ": " + std::to_string(c.baseIndexBits_) + "-bit base indices for " +
                std::to_string(c.baseCount_) + " bases");
  if (c.groupShift_ > 6)
    throw Error(where + ": offset groups of 2^" + std::to_string(c.groupShift_) + " rows");
  if (c.wordIndexBits_ > 32)
    throw Error(where + ": " + std::to_string(c.wordIndexBits_) + "-bit dictionary indices");
  c.blockShift_ = static_cast<uint32_t>(std::countr_zero(c.blockBits_));
  c.stride_ = (c.cols_ + 63) / 64;
  const uint64_t kindWords = (uint64_t{c.baseCount_} * c.stride_ + 63) / 64;
  in.ReadArray(c.dictStart_, uint64_t{c.stride_} + 1, "the dictionary starts");
  in.ReadArray(c.dict_, dictWords, "the dictionaries");
  in.ReadArray(c.dictWordBits_, kindWords, "the dictionary word bits");
  in.ReadArray(c.onesWordBits_, kindWords, "the all-ones word bits");
  in.ReadArray(c.wordIndices_, indexWords, "the dictionary indices");
  in.ReadArray(c.rowBaseBits_, (uint64_t{c.rows_} * c.baseIndexBits_ + 63) / 64, "the row bases");
  in.ReadArray(c.anchor_, (uint64_t{c.rows_} >> c.groupShift_) + 1, "the offset anchors");
  in.ReadArray(c.rowRel_, uint64_t{c.rows_} + 1, "the row offsets");
  in.ReadArray(c.stream_, streamWords, "the delta streams");
  if (in.remaining() != 0)
    throw Error(where + ": " + std::to_string(in.remaining()) + " bytes after the delta streams");
  c.dictWordBits_.push_back(0);
  c.onesWordBits_.push_back(0);
  c.wordIndices_.push_back(0);
  c.rowBaseBits_.push_back(0);
  c.stream_.push_back(0);
  // Each base's first dictionary index: the dictionary words before it.
  c.baseIndexStart_.assign(size_t{c.baseCount_} + 1, 0);
  for (uint32_t b = 0; b < c.baseCount_; ++b)
    c.baseIndexStart_[b + 1] =
        c.baseIndexStart_[b] +
        RowView::Rank(c.dictWordBits_.data(), uint64_t{b} * c.stride_, c.stride_);
  c.Validate(where);
  return c;
}

void CompressedVisibility::Validate(const std::string& where) const {
  // Dictionaries: each word position's words start where the previous one's end, increase
  // strictly, are within the columns and neither zero nor all ones.
  if (dictStart_[0] != 0) throw Error(where + ": the first dictionary does not start at 0");
  for (uint32_t w = 0; w < stride_; ++w) {
    const std::string at = where + ": dictionary of word " + std::to_string(w);
    if (dictStart_[w + 1] < dictStart_[w] || dictStart_[w + 1] > dict_.size())
      throw Error(at + ": its end " + std::to_string(dictStart_[w + 1]) + " is outside [" +
                  std::to_string(dictStart_[w]) + ", " + std::to_string(dict_.size()) + "]");
    if (dictStart_[w + 1] - dictStart_[w] > (uint64_t{1} << wordIndexBits_))
      throw Error(at + ": " + std::to_string(dictStart_[w + 1] - dictStart_[w]) + " words for " +
                  std::to_string(wordIndexBits_) + "-bit indices");
    const uint64_t ones = ColumnMask(cols_, w);
    for (uint64_t i = dictStart_[w]; i < dictStart_[w + 1]; ++i) {
      const uint64_t x = dict_[i];
      if (x == 0 || x == ones || (x & ~ones) != 0)
        throw Error(at + ": a word that is constant or past the columns");
      if (i > dictStart_[w] && x <= dict_[i - 1])
        throw Error(at + ": words not in increasing order");
    }
  }
  if (dictStart_[stride_] != dict_.size())
    throw Error(where + ": " + std::to_string(dict_.size() - dictStart_[stride_]) +
                " dictionary words after the last dictionary");
  uint64_t largest = 0;
  for (uint32_t w = 0; w < stride_; ++w)
    largest = std::max(largest, dictStart_[w + 1] - dictStart_[w]);
  if (largest > 0xffffffffu || wordIndexBits_ != IndexBits(static_cast<uint32_t>(largest)))
    throw Error(where + ": " + std::to_string(wordIndexBits_) + "-bit dictionary indices for " +
                std::to_string(largest) + " words");
  // Word kinds: no word is both a dictionary word and all ones; the bits past the last are zero.
  const uint64_t kinds = uint64_t{baseCount_} * stride_;
  for (size_t i = 0; i + 1 < dictWordBits_.size(); ++i)
    if (const uint64_t both = dictWordBits_[i] & onesWordBits_[i])
      throw Error(
          where + ": base " +
          std::to_string((i * 64 + static_cast<uint64_t>(std::countr_zero(both))) / stride_) +
          ": a word both a dictionary word and all ones");
  if ((kinds & 63) && ((dictWordBits_[kinds / 64] | onesWordBits_[kinds / 64]) >> (kinds & 63)))
    throw Error(where + ": bits after the last base word's kind");
  // Dictionary indices: one per dictionary word (baseIndexStart_ counts them), each within its
  // word position's dictionary.
  const uint64_t indexBits = dictionaryBaseWords() * wordIndexBits_;
  if (wordIndices_.size() - 1 != (indexBits + 63) / 64)
    throw Error(where + ": " + std::to_string(wordIndices_.size() - 1) +
                " words of dictionary indices for " + std::to_string(dictionaryBaseWords()) +
                " x " + std::to_string(wordIndexBits_) + " bits");
  if ((indexBits & 63) && wordIndices_[indexBits / 64] >> (indexBits & 63))
    throw Error(where + ": bits after the last dictionary index");
  for (uint32_t b = 0; b < baseCount_; ++b) {
    uint64_t n = baseIndexStart_[b];
    for (uint32_t w = 0; w < stride_; ++w) {
      if (!Get(dictWordBits_.data(), uint64_t{b} * stride_ + w, 1)) continue;
      const uint64_t i = Get(wordIndices_.data(), n++ * wordIndexBits_, wordIndexBits_);
      if (i >= dictStart_[w + 1] - dictStart_[w])
        throw Error(where + ": base " + std::to_string(b) + " word " + std::to_string(w) +
                    ": dictionary index " + std::to_string(i) + " is past its " +
                    std::to_string(dictStart_[w + 1] - dictStart_[w]) + " dictionary words");
    }
  }
  // Base indices; the bits past the last index are zero.
  const uint64_t baseIndexBits = uint64_t{rows_} * baseIndexBits_;
  if ((baseIndexBits & 63) && rowBaseBits_[baseIndexBits / 64] >> (baseIndexBits & 63))
    throw Error(where + ": bits after the last base index");
  for (uint32_t r = 0; r < rows_; ++r)
    if (RowBase(r) >= baseCount_)
      throw Error(where + ": row " + std::to_string(r) + " refers to base " +
                  std::to_string(RowBase(r)) + " of " + std::to_string(baseCount_));
  // Offsets: each group starts at its anchor, offsets never decrease, the last is the end.
  const uint64_t totalBits = (stream_.size() - 1) * 64;
  for (const uint64_t a : anchor_)
    if (a > totalBits) throw Error(where + ": an offset anchor is past the delta streams");
  const uint32_t group = (1u << groupShift_) - 1;
  for (uint32_t r = 0; r <= rows_; ++r)
    if ((r & group) == 0 && rowRel_[r] != 0)
      throw Error(where + ": row " + std::to_string(r) + " starts a group but has an offset");
  if (RowOffset(0) != 0) throw Error(where + ": the first row's stream does not start at 0");
  if (RowOffset(rows_) > totalBits || totalBits - RowOffset(rows_) >= 64)
    throw Error(where + ": the delta streams' length does not match their offsets");
  if ((deltaBits() & 63) && stream_[deltaBits() / 64] >> (deltaBits() & 63))
    throw Error(where + ": bits after the last delta stream");
  for (uint32_t r = 0; r < rows_; ++r)  // so every offset is within the streams
    if (RowOffset(r + 1) < RowOffset(r))
      throw Error(where + ": row " + std::to_string(r) + ": stream offsets decrease");
  const BcShape shape(blockBits_, cols_);
  for (uint32_t r = 0; r < rows_; ++r)
    ValidateBc(stream_.data(), RowOffset(r), RowOffset(r + 1), shape, cols_,
               where + ": row " + std::to_string(r) + ": ");
}

// ---------------------------------------------------------------------------------------------
// CRoaring.

RoaringVisibility::~RoaringVisibility() {
  Clear();
}

RoaringVisibility::RoaringVisibility(RoaringVisibility&& o) noexcept {
  *this = std::move(o);
}

RoaringVisibility& RoaringVisibility::operator=(RoaringVisibility&& o) noexcept {
  if (this == &o) return *this;
  Clear();
  mode_ = o.mode_;
  rows_ = o.rows_, cols_ = o.cols_, stride_ = o.stride_;
  bitmaps_ = std::move(o.bitmaps_);
  bases_ = std::move(o.bases_);
  rowBase_ = std::move(o.rowBase_);
  o.bitmaps_.clear();
  return *this;
}

void RoaringVisibility::Clear() {
  for (roaring_bitmap_t* b : bitmaps_) roaring_bitmap_free(b);
  bitmaps_.clear();
}

RoaringVisibility RoaringVisibility::Compress(const BitMatrix& m, Mode mode,
                                              const CompressionOptions& options) {
  RoaringVisibility v;
  v.mode_ = mode;
  v.rows_ = m.rows(), v.cols_ = m.cols(), v.stride_ = m.stride();
  if (mode == Mode::kDeltas) {
    const uint32_t h = options.maxDistance ? options.maxDistance : std::max(1u, m.cols() / 32);
    const RowClustering clusters = ClusterRows(m, h);
    v.rowBase_ = clusters.rowBase;
    v.bases_.resize(clusters.baseRows.size() * size_t{v.stride_});
    for (size_t b = 0; b < clusters.baseRows.size(); ++b)
      std::copy_n(RowOf(m, clusters.baseRows[b]), v.stride_, v.bases_.data() + b * v.stride_);
  }
  v.bitmaps_.assign(v.rows_, nullptr);
  tbb::parallel_for(tbb::blocked_range<uint32_t>(0, v.rows_, 64), [&](const auto& range) {
    std::vector<uint32_t> ones;
    std::vector<uint64_t> delta(v.stride_);
    for (uint32_t r = range.begin(); r < range.end(); ++r) {
      const uint64_t* row = RowOf(m, r);
      if (mode == Mode::kDeltas) {
        const uint64_t* base = v.bases_.data() + size_t{v.rowBase_[r]} * v.stride_;
        for (uint32_t w = 0; w < v.stride_; ++w) delta[w] = row[w] ^ base[w];
        row = delta.data();
      }
      ones.clear();
      ForEachOne(row, v.stride_, [&](uint32_t c) { ones.push_back(c); });
      roaring_bitmap_t* b = roaring_bitmap_create();
      roaring_bitmap_add_many(b, ones.size(), ones.data());
      roaring_bitmap_run_optimize(b);
      v.bitmaps_[r] = b;
    }
  });
  return v;
}

void RoaringVisibility::DecodeRow(uint32_t r, uint64_t* words) const {
  if (mode_ == Mode::kDeltas)
    std::copy_n(bases_.data() + size_t{rowBase_[r]} * stride_, stride_, words);
  else
    std::fill_n(words, stride_, 0);
  roaring_uint32_iterator_t it;
  roaring_init_iterator(bitmaps_[r], &it);
  std::array<uint32_t, 256> buffer;
  for (uint32_t n; (n = roaring_read_uint32_iterator(&it, buffer.data(), 256)) > 0;)
    for (uint32_t i = 0; i < n; ++i) words[buffer[i] >> 6] ^= uint64_t{1} << (buffer[i] & 63);
}

BitMatrix RoaringVisibility::Decode() const {
  BitMatrix m(rows_, cols_);
  tbb::parallel_for(tbb::blocked_range<uint32_t>(0, rows_, 256), [&](const auto& range) {
    for (uint32_t r = range.begin(); r < range.end(); ++r) DecodeRow(r, RowOf(m, r));
  });
  return m;
}

bool RoaringVisibility::AnyInRange(uint32_t r, uint32_t begin, uint32_t end) const {
  end = std::min(end, cols_);
  if (begin >= end) return false;
  roaring_uint32_iterator_t it;
  roaring_init_iterator(bitmaps_[r], &it);
  if (mode_ == Mode::kRows)
    return roaring_move_uint32_iterator_equalorlarger(&it, begin) && it.current_value < end;
  // Same rule as CompressedVisibility::AnyInRange.
  const BitRow base(bases_.data() + size_t{rowBase_[r]} * stride_, cols_);
  uint32_t turnedOff = 0;
  for (bool ok = roaring_move_uint32_iterator_equalorlarger(&it, begin);
       ok && it.current_value < end; ok = roaring_advance_uint32_iterator(&it)) {
    if (!base.Test(it.current_value)) return true;
    ++turnedOff;
  }
  return base.CountInRange(begin, end) > turnedOff;
}

uint64_t RoaringVisibility::SizeInBytes() const {
  uint64_t bytes = bases_.size() * 8 + rowBase_.size() * 4;
  for (const roaring_bitmap_t* b : bitmaps_) bytes += roaring_bitmap_portable_size_in_bytes(b);
  return bytes;
}

}  // namespace lcgi
