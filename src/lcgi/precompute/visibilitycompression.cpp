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
    if (count > (bytes_.size() - pos_) / sizeof(T)) Need(count * sizeof(T), what);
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
// The thesis' scheme.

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
    hs = {std::max(1u, cols / 128), std::max(1u, cols / 64), std::max(1u, cols / 32),
          std::max(1u, cols / 16)};
  std::vector<uint32_t> bs = {b};
  if (!b) bs = {16, 32, 64};
  std::vector<CompressedVisibility> results(hs.size());
  tbb::parallel_for(size_t{0}, hs.size(), [&](size_t i) {
    const RowClustering clusters = ClusterRows(m, hs[i]);
    for (uint32_t block : bs) {
      CompressedVisibility v = Encode(m, clusters, hs[i], block);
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
  c.bases_.resize(size_t{c.baseCount_} * c.stride_);
  for (uint32_t b = 0; b < c.baseCount_; ++b)
    std::copy_n(RowOf(m, clusters.baseRows[b]), c.stride_, c.bases_.data() + size_t{b} * c.stride_);
  c.rowBase_ = clusters.rowBase;
  c.rowOffset_.assign(size_t{c.rows_} + 1, 0);
  BitWriter out(c.stream_);
  const uint32_t blocks = (c.cols_ + blockBits - 1) >> c.blockShift_;
  const uint64_t blockMask = blockBits == 64 ? ~uint64_t{0} : (uint64_t{1} << blockBits) - 1;
  const uint32_t perWord = 64 / blockBits;
  std::vector<uint64_t> delta(c.stride_);
  for (uint32_t r = 0; r < c.rows_; ++r) {
    c.rowOffset_[r] = out.bits();
    const uint64_t* row = RowOf(m, r);
    const uint64_t* base = c.bases_.data() + size_t{c.rowBase_[r]} * c.stride_;
    bool any = false;
    for (uint32_t w = 0; w < c.stride_; ++w) any |= (delta[w] = row[w] ^ base[w]) != 0;
    if (!any) continue;
    // Flags, then the flagged blocks' counts, then their positions.
    auto block = [&](uint32_t k) {
      return (delta[k / perWord] >> ((k % perWord) * blockBits)) & blockMask;
    };
    for (uint32_t k0 = 0; k0 < blocks; k0 += 64) {
      uint64_t flags = 0;
      const uint32_t n = std::min(64u, blocks - k0);
      for (uint32_t k = 0; k < n; ++k) flags |= uint64_t{block(k0 + k) != 0} << k;
      out.Put(flags, n);
    }
    for (uint32_t k = 0; k < blocks; ++k)
      if (const uint64_t x = block(k)) {
        out.Ones(static_cast<uint32_t>(std::popcount(x)) - 1);
        out.Put(0, 1);
      }
    for (uint32_t k = 0; k < blocks; ++k)
      for (uint64_t x = block(k); x; x &= x - 1)
        out.Put(static_cast<uint64_t>(std::countr_zero(x)), c.blockShift_);
  }
  c.rowOffset_[c.rows_] = out.bits();
  c.stream_.push_back(0);  // padding: Get64 may read one word past the last bit
  return c;
}

uint64_t CompressedVisibility::SizeInBytes() const {
  return bases_.size() * 8 + rowBase_.size() * 4 + rowOffset_.size() * 8 +
         (deltaBits() + 63) / 64 * 8;
}

namespace {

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

}  // namespace

bool CompressedVisibility::AnyInRange(uint32_t r, uint32_t begin, uint32_t end) const {
  end = std::min(end, cols_);
  if (begin >= end) return false;
  const uint64_t* base = bases_.data() + size_t{rowBase_[r]} * stride_;
  const uint64_t o0 = rowOffset_[r], o1 = rowOffset_[r + 1];
  if (o0 == o1) return BitRow(base, cols_).AnyInRange(begin, end);
  const uint64_t* s = stream_.data();
  const uint32_t shift = blockShift_;
  const uint32_t kb = begin >> shift, ke = (end - 1) >> shift;
  // Any flagged block overlapping the range? If not, the row equals its base there.
  bool flagged = false;
  for (uint32_t k = kb; k <= ke && !flagged; k += 64) {
    const uint32_t n = std::min(64u, ke + 1 - k);
    const uint64_t f = Get64(s, o0 + k);
    flagged = (n == 64 ? f : f & ((uint64_t{1} << n) - 1)) != 0;
  }
  if (!flagged) return BitRow(base, cols_).AnyInRange(begin, end);
  // The counts start after the flags, the positions after the counts (one count bit per one of
  // the delta: ones = (length - blocks) / (1 + shift)). Skip the counts of the flagged blocks
  // before the range (popcount of the flags, then the k-th zero of the counts); the positions
  // of the first block in the range start after as many positions as count bits were skipped.
  const uint32_t blocks = (cols_ + blockBits_ - 1) >> shift;
  const uint64_t counts = o0 + blocks;
  const uint64_t positions = counts + (o1 - counts) / (1 + shift);
  uint32_t before = 0;
  for (uint32_t k0 = 0; k0 < kb; k0 += 64) {
    const uint32_t n = std::min(64u, kb - k0);
    const uint64_t f = Get64(s, o0 + k0);
    before += static_cast<uint32_t>(std::popcount(n == 64 ? f : f & ((uint64_t{1} << n) - 1)));
  }
  uint64_t u = before ? SkipZeros(s, counts, before - 1) - counts : 0;
  // Walk the words of the range, XORing the delta's ones into the base's words as the flagged
  // blocks come; stop at the first non-zero word.
  uint32_t k0 = kb & ~63u;
  uint64_t f = Get64(s, o0 + k0) & (~uint64_t{0} << (kb - k0));
  if (blocks - k0 < 64) f &= (uint64_t{1} << (blocks - k0)) - 1;
  uint32_t left = 0;  // positions left in the current block
  uint32_t block = 0;
  uint64_t pos = 0;
  uint32_t next = 0xffffffffu;  // the next delta position, or none
  auto advance = [&] {
    while (left == 0) {
      while (f == 0) {
        k0 += 64;
        if (k0 > ke) return void(next = 0xffffffffu);
        f = Get64(s, o0 + k0);
        if (blocks - k0 < 64) f &= (uint64_t{1} << (blocks - k0)) - 1;
      }
      block = k0 + static_cast<uint32_t>(std::countr_zero(f));
      f &= f - 1;
      if (block > ke) return void(next = 0xffffffffu);
      left = static_cast<uint32_t>(std::countr_one(Get64(s, counts + u))) + 1;
      pos = positions + u * shift;
      u += left;
    }
    next = (block << shift) + static_cast<uint32_t>(Get(s, pos, shift));
    pos += shift;
    --left;
  };
  advance();
  while (next < begin) advance();
  const uint32_t w0 = begin >> 6, w1 = (end - 1) >> 6;
  for (uint32_t w = w0; w <= w1; ++w) {
    uint64_t word = base[w];
    for (; next < (w + 1) * 64; advance()) word ^= uint64_t{1} << (next & 63);
    if (w == w0) word &= ~uint64_t{0} << (begin & 63);
    if (w == w1) word &= ~uint64_t{0} >> (63 - ((end - 1) & 63));
    if (word) return true;
  }
  return false;
}

void CompressedVisibility::DecodeRow(uint32_t r, uint64_t* words) const {
  std::copy_n(bases_.data() + size_t{rowBase_[r]} * stride_, stride_, words);
  const uint64_t o0 = rowOffset_[r], o1 = rowOffset_[r + 1];
  if (o0 == o1) return;
  const uint64_t* s = stream_.data();
  const uint32_t shift = blockShift_;
  const uint32_t blocks = (cols_ + blockBits_ - 1) >> shift;
  const uint64_t counts = o0 + blocks;
  const uint64_t positions = counts + (o1 - counts) / (1 + shift);
  uint64_t u = 0;
  for (uint32_t k0 = 0; k0 < blocks; k0 += 64) {
    const uint32_t n = std::min(64u, blocks - k0);
    uint64_t f = Get64(s, o0 + k0);
    if (n < 64) f &= (uint64_t{1} << n) - 1;
    for (; f; f &= f - 1) {
      const uint32_t k = k0 + static_cast<uint32_t>(std::countr_zero(f));
      const uint32_t count = static_cast<uint32_t>(std::countr_one(Get64(s, counts + u))) + 1;
      uint64_t pos = positions + u * shift;
      u += count;
      for (uint32_t j = 0; j < count; ++j, pos += shift) {
        const uint32_t c = (k << shift) + static_cast<uint32_t>(Get(s, pos, shift));
        words[c >> 6] ^= uint64_t{1} << (c & 63);
      }
    }
  }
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
  for (uint32_t v : {rows_, cols_, maxDistance_, blockBits_, baseCount_, 0u}) Append(out, v);
  Append(out, streamWords);
  Append(out, bases_.data(), bases_.size());
  Append(out, rowBase_.data(), rowBase_.size());
  Append(out, rowOffset_.data(), rowOffset_.size());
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
  const auto reserved = in.Read<uint32_t>();
  const auto streamWords = in.Read<uint64_t>();
  const uint32_t b = c.blockBits_;
  if (b != 8 && b != 16 && b != 32 && b != 64)
    throw Error(where + ": block size " + std::to_string(b) + " is not 8, 16, 32 or 64");
  if (reserved != 0) throw Error(where + ": reserved field is not zero");
  if (c.cols_ > (1u << 30)) throw Error(where + ": " + std::to_string(c.cols_) + " columns");
  if (c.baseCount_ > c.rows_ || (c.rows_ > 0 && c.baseCount_ == 0))
    throw Error(where + ": " + std::to_string(c.baseCount_) + " base vectors for " +
                std::to_string(c.rows_) + " rows");
  c.blockShift_ = static_cast<uint32_t>(std::countr_zero(b));
  c.stride_ = (c.cols_ + 63) / 64;
  in.ReadArray(c.bases_, uint64_t{c.baseCount_} * c.stride_, "the base vectors");
  in.ReadArray(c.rowBase_, c.rows_, "the row bases");
  in.ReadArray(c.rowOffset_, uint64_t{c.rows_} + 1, "the row offsets");
  in.ReadArray(c.stream_, streamWords, "the delta streams");
  if (in.remaining() != 0)
    throw Error(where + ": " + std::to_string(in.remaining()) + " bytes after the delta streams");
  c.stream_.push_back(0);
  c.Validate(where);
  return c;
}

void CompressedVisibility::Validate(const std::string& where) const {
  const uint32_t tail = cols_ & 63;
  if (tail)
    for (uint32_t b = 0; b < baseCount_; ++b)
      if (bases_[size_t{b} * stride_ + stride_ - 1] >> tail)
        throw Error(where + ": base vector " + std::to_string(b) +
                    " has bits past the last column");
  for (uint32_t r = 0; r < rows_; ++r)
    if (rowBase_[r] >= baseCount_)
      throw Error(where + ": row " + std::to_string(r) + " refers to base " +
                  std::to_string(rowBase_[r]) + " of " + std::to_string(baseCount_));
  const uint64_t totalBits = (stream_.size() - 1) * 64;
  if (rowOffset_[0] != 0) throw Error(where + ": the first row's stream does not start at 0");
  if (rowOffset_[rows_] > totalBits || totalBits - rowOffset_[rows_] >= 64)
    throw Error(where + ": the delta streams' length does not match their offsets");
  for (uint32_t r = 0; r < rows_; ++r)  // so every offset is within the streams
    if (rowOffset_[r + 1] < rowOffset_[r])
      throw Error(where + ": row " + std::to_string(r) + ": stream offsets decrease");
  const uint64_t* s = stream_.data();
  const uint32_t shift = blockShift_;
  const uint32_t blocks = (cols_ + blockBits_ - 1) >> shift;
  for (uint32_t r = 0; r < rows_; ++r) {
    const uint64_t o0 = rowOffset_[r], o1 = rowOffset_[r + 1];
    const std::string row = where + ": row " + std::to_string(r) + ": ";
    if (o0 == o1) continue;
    if (o1 - o0 < blocks) throw Error(row + "stream shorter than its block flags");
    if ((o1 - o0 - blocks) % (1 + shift) != 0)
      throw Error(row + "stream length is not flags + (1 + log2 b) bits per one");
    const uint64_t counts = o0 + blocks, ones = (o1 - counts) / (1 + shift);
    const uint64_t positions = counts + ones;
    uint64_t u = 0;
    for (uint32_t k0 = 0; k0 < blocks; k0 += 64) {
      const uint32_t n = std::min(64u, blocks - k0);
      uint64_t f = Get64(s, o0 + k0);
      if (n < 64) f &= (uint64_t{1} << n) - 1;
      for (; f; f &= f - 1) {
        const uint32_t k = k0 + static_cast<uint32_t>(std::countr_zero(f));
        if (u >= ones) throw Error(row + "no count for block " + std::to_string(k));
        const uint32_t count = static_cast<uint32_t>(std::countr_one(Get64(s, counts + u))) + 1;
        if (count > blockBits_ || ones - u < count)
          throw Error(row + "block " + std::to_string(k) + " has a bad count");
        uint64_t pos = positions + u * shift;
        u += count;
        uint32_t previous = 0;
        for (uint32_t j = 0; j < count; ++j, pos += shift) {
          const auto i = static_cast<uint32_t>(Get(s, pos, shift));
          const uint32_t c = (k << shift) + i;
          if ((j > 0 && i <= previous) || c >= cols_)
            throw Error(row + "block " + std::to_string(k) + " has a bad position");
          previous = i;
        }
      }
    }
    if (u != ones) throw Error(row + "more counts than flagged blocks");
  }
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
