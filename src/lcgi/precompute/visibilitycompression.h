// Compressed visibility bit matrices with range queries on the compressed form.
//
// CompressedVisibility is the thesis' scheme (§3.5, "Compression"): the rows (one per point) are
// clustered around base vectors within Hamming distance h; each row is stored as a reference to
// its base plus the XOR delta, and the sparse deltas are bit-block compressed (BC, Johnson 1999
// via the thesis' Figure 3.6). RoaringVisibility stores the same matrix with CRoaring (Lemire et
// al.) for comparison, either row by row or as the same base + XOR delta with Roaring deltas.
#pragma once

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <vector>

#include "lcgi/util/bits.h"

struct roaring_bitmap_s;

namespace lcgi {

/// The clustering both schemes share (thesis §3.5): for each row in order, the nearest earlier
/// base vector within Hamming distance maxDistance, or a new base equal to the row. Returns the
/// base rows (indices of the rows that became bases) and each row's base index.
struct RowClustering {
  std::vector<uint32_t> baseRows;  ///< row index of each base
  std::vector<uint32_t> rowBase;   ///< base index of each row
};
[[nodiscard]] RowClustering ClusterRows(const BitMatrix& m, uint32_t maxDistance);

struct CompressionOptions {
  /// h: largest Hamming distance between a row and its base; 0 = automatic (the smallest result
  /// of the candidates cols / 256, cols / 128, cols / 64, cols / 32 and cols / 16).
  uint32_t maxDistance = 0;
  /// b: bits per block of the bit-block compression of the deltas: 8, 16, 32 or 64; 0 =
  /// automatic (the smallest result of 16, 32 and 64).
  uint32_t blockBits = 0;
};

/// The thesis' compressed visibility, with dictionary coded base vectors.
///
/// Bit-block (BC) stream of a bit vector (bits, least significant first, 64-bit little-endian
/// words): empty when the vector is zero; else the thesis' BC signature with its three parts
/// gathered, so that a range query can skip to the blocks it needs:
///   - K = ceil(cols / b) flag bits, bit k set when block k holds a one;
///   - for every flagged block in order, its count n of ones as n - 1 one bits and a zero;
///   - for every flagged block in order, the n positions in the block in increasing order,
///     log2(b) bits each.
/// The size is exactly that of the thesis' interleaved layout. A query counts the flags before
/// its range (popcount), skips as many counts (the k-th zero of the counts, PDEP), and the
/// positions start after as many positions as count bits were skipped.
///
/// Each row is stored as its base's index plus the BC stream of the XOR delta (thesis §3.5).
/// Variant on top of the thesis (which keeps the bases raw): a base vector is stored word by
/// word (64 columns). Two bits per base and word say whether the word is a dictionary word and,
/// if not, whether it is all zeros or all ones (a word within the columns); a dictionary word is
/// a fixed-width index into the sorted distinct words that occur at that word position in some
/// base (and are not constant). A base's indices are consecutive; the index of word w is found
/// by a popcount of the base's dictionary bits before w. So a query reads the base's word of its
/// range with at most three dependent loads (kind bit, index, dictionary word) and no loop.
/// Base indices are bit-packed; stream offsets are 64-bit per group of rows plus 32 bits per row.
///
/// Row(r) finds row r's base and delta stream once (packed base index, the base's first word
/// index, row offset anchor + relative offset); its AnyInRange then reads the range's base words
/// and the delta's flags of the range, as BitMatrix::Row(r) serves many queries on one row.
class CompressedVisibility {
 public:
  class RowView;

  CompressedVisibility() = default;

  /// Compresses m. Lossless: Decode() == m.
  [[nodiscard]] static CompressedVisibility Compress(const BitMatrix& m,
                                                     const CompressionOptions& options = {});

  /// The exact matrix.
  [[nodiscard]] BitMatrix Decode() const;
  /// Writes row r into words (stride() words).
  void DecodeRow(uint32_t r, uint64_t* words) const;
  /// Row r for range queries (r < rows()); valid while this object is alive and unchanged.
  [[nodiscard]] RowView Row(uint32_t r) const;
  /// True when any bit of row r in columns [begin, end) is set; no decompression of the row.
  /// Row(r).AnyInRange(begin, end): for many queries on one row, take the row view once.
  [[nodiscard]] bool AnyInRange(uint32_t r, uint32_t begin, uint32_t end) const;
  [[nodiscard]] bool Test(uint32_t r, uint32_t c) const { return AnyInRange(r, c, c + 1); }

  [[nodiscard]] uint32_t rows() const { return rows_; }
  [[nodiscard]] uint32_t cols() const { return cols_; }
  [[nodiscard]] uint32_t stride() const { return stride_; }
  [[nodiscard]] uint32_t baseCount() const { return baseCount_; }
  [[nodiscard]] uint32_t maxDistance() const { return maxDistance_; }
  /// b of the delta streams.
  [[nodiscard]] uint32_t blockBits() const { return blockBits_; }
  /// Distinct non-constant base words, over all word positions.
  [[nodiscard]] uint64_t dictionaryWords() const { return dict_.size(); }
  /// Base words that are dictionary words (the others are all zeros or all ones).
  [[nodiscard]] uint64_t dictionaryBaseWords() const {
    return baseIndexStart_.empty() ? 0 : baseIndexStart_.back();
  }
  /// Bits per dictionary index.
  [[nodiscard]] uint32_t wordIndexBits() const { return wordIndexBits_; }
  /// Bits of all delta streams.
  [[nodiscard]] uint64_t deltaBits() const { return RowOffset(rows_); }
  /// Bytes of the base vectors: dictionaries and their starts, word kinds, word indices and each
  /// base's first index.
  [[nodiscard]] uint64_t BaseBytes() const;
  /// Bytes of the compressed form: bases, packed base indices, stream offsets, delta streams.
  [[nodiscard]] uint64_t SizeInBytes() const;
  /// Bytes of the uncompressed matrix (rows x stride words).
  [[nodiscard]] uint64_t RawBytes() const { return uint64_t{rows_} * stride_ * 8; }

  /// Appends the serialised form (layout in docs/cache-format.md) to out.
  void Serialize(std::vector<uint8_t>& out) const;
  /// Reads the serialised form, checking every length, index and stream (it never reads out of
  /// bounds and the result decodes); throws Error("<where>: ...") when the bytes are invalid.
  [[nodiscard]] static CompressedVisibility Deserialize(std::span<const uint8_t> bytes,
                                                        const std::string& where);

  bool operator==(const CompressedVisibility&) const = default;

 private:
  /// The encoding of m for a clustering made with h, with b-bit delta blocks.
  [[nodiscard]] static CompressedVisibility Encode(const BitMatrix& m, const RowClustering& c,
                                                   uint32_t h, uint32_t blockBits);
  /// Throws Error("<where>: ...") unless every field and stream is well formed.
  void Validate(const std::string& where) const;
  [[nodiscard]] uint64_t RowOffset(uint32_t r) const {
    return anchor_.empty() ? 0 : anchor_[r >> groupShift_] + rowRel_[r];
  }
  [[nodiscard]] uint32_t RowBase(uint32_t r) const;
  /// Writes base b's words into words (stride() words).
  void DecodeBase(uint32_t b, uint64_t* words) const;

  uint32_t rows_ = 0, cols_ = 0, stride_ = 0;
  uint32_t maxDistance_ = 0, blockBits_ = 32, blockShift_ = 5;
  uint32_t baseCount_ = 0;
  uint32_t baseIndexBits_ = 0;       ///< bits per packed base index
  uint32_t groupShift_ = 6;          ///< rows per offset anchor: 1 << groupShift_
  uint32_t wordIndexBits_ = 0;       ///< bits per dictionary index
  std::vector<uint64_t> dictStart_;  ///< stride + 1: where each word position's dictionary starts
  std::vector<uint64_t> dict_;       ///< per word position, its distinct words in increasing order
  /// Bit b * stride + w: word w of base b is a dictionary word (plus one zero word of padding).
  std::vector<uint64_t> dictWordBits_;
  /// Bit b * stride + w: word w of base b is all ones (plus one zero word of padding).
  std::vector<uint64_t> onesWordBits_;
  std::vector<uint64_t> wordIndices_;     ///< packed dictionary indices, plus one padding word
  std::vector<uint64_t> baseIndexStart_;  ///< baseCount + 1: dictionary words before each base
  std::vector<uint64_t> rowBaseBits_;     ///< packed base indices, plus one zero word of padding
  std::vector<uint64_t> anchor_;          ///< (rows >> groupShift) + 1 bit offsets into stream_
  std::vector<uint32_t> rowRel_;          ///< rows + 1 offsets relative to their group's anchor
  std::vector<uint64_t> stream_;          ///< delta streams, plus one zero word of padding
};

/// One row of a CompressedVisibility: its base's first word kind bit and index, its delta stream
/// [o0, o1), with the geometry a query needs, copied so that a query reads nothing else.
class CompressedVisibility::RowView {
 public:
  RowView() = default;
  /// True when any bit in columns [begin, end) is set.
  [[nodiscard]] bool AnyInRange(uint32_t begin, uint32_t end) const {
    end = std::min(end, cols_);
    if (begin >= end) return false;
    // The usual query, kept small: one word of columns whose delta blocks hold no one is the
    // base's word.
    const uint32_t w = begin >> 6;
    if (w == (end - 1) >> 6) {
      const uint32_t dk0 = begin >> shift_, dk1 = (end - 1) >> shift_;
      const uint64_t dflags = o0_ == o1_ ? 0 : Peek(ds_, o0_ + dk0) & LowBits(dk1 - dk0 + 1);
      if (dflags == 0)
        return (BaseWord(w) & (~uint64_t{0} << (begin & 63)) &
                (~uint64_t{0} >> (63 - ((end - 1) & 63)))) != 0;
    }
    return AnyInRangeDecoding(begin, end);
  }
  [[nodiscard]] bool Test(uint32_t c) const { return AnyInRange(c, c + 1); }

 private:
  friend class CompressedVisibility;
  /// At least 57 bits of a bit string from bit pos (one unaligned load; the bits above 57 may
  /// be garbage). The padding words make the 8 bytes exist.
  static uint64_t Peek(const uint64_t* words, uint64_t pos) {
    uint64_t v;
    std::memcpy(&v, reinterpret_cast<const uint8_t*>(words) + (pos >> 3), 8);
    return v >> (pos & 7);
  }
  /// The low n bits set, 1 <= n <= 64.
  static uint64_t LowBits(uint32_t n) { return ~uint64_t{0} >> (64 - n); }
  /// The ones among the n bits of a bit string from bit pos.
  static uint32_t Rank(const uint64_t* words, uint64_t pos, uint32_t n) {
    uint32_t r = 0;
    for (; n >= 57; n -= 56, pos += 56)
      r += static_cast<uint32_t>(std::popcount(Peek(words, pos) & LowBits(56)));
    return n ? r + static_cast<uint32_t>(std::popcount(Peek(words, pos) & LowBits(n))) : r;
  }
  /// Word w of the base: a dictionary word, or all zeros or all ones (past the columns too).
  [[nodiscard]] uint64_t BaseWord(uint32_t w) const {
    const uint64_t kind = kb_ + w;
    if (Peek(dictBits_, kind) & 1) {
      const uint64_t i = ib_ + uint64_t{Rank(dictBits_, kb_, w)} * indexBits_;
      const uint64_t index = indexBits_ ? Peek(indices_, i) & LowBits(indexBits_) : 0;
      return dict_[dictStart_[w] + index];
    }
    return 0 - (Peek(onesBits_, kind) & 1);
  }
  /// AnyInRange past its base word answer, for 0 <= begin < end <= cols: with the delta's ones
  /// or over several words.
  [[gnu::noinline]] [[nodiscard]] bool AnyInRangeDecoding(uint32_t begin, uint32_t end) const;

  const uint64_t* dictBits_ = nullptr;   ///< dictionary word bits of all bases
  const uint64_t* onesBits_ = nullptr;   ///< all-ones word bits of all bases
  const uint64_t* indices_ = nullptr;    ///< dictionary indices of all bases
  const uint64_t* dict_ = nullptr;       ///< dictionaries
  const uint64_t* dictStart_ = nullptr;  ///< where each word position's dictionary starts
  const uint64_t* ds_ = nullptr;         ///< delta streams
  uint64_t kb_ = 0;                      ///< the base's first kind bit: base x stride
  uint64_t ib_ = 0;                      ///< the bit of the base's first dictionary index
  uint64_t o0_ = 0, o1_ = 0;             ///< the row's delta stream, bits of ds_
  uint32_t cols_ = 0;
  uint8_t shift_ = 5;      ///< log2 of the delta block size
  uint8_t indexBits_ = 0;  ///< bits per dictionary index
};

inline uint32_t CompressedVisibility::RowBase(uint32_t r) const {
  const uint64_t v = RowView::Peek(rowBaseBits_.data(), uint64_t{r} * baseIndexBits_);
  return baseIndexBits_ ? static_cast<uint32_t>(v & RowView::LowBits(baseIndexBits_)) : 0;
}

inline CompressedVisibility::RowView CompressedVisibility::Row(uint32_t r) const {
  RowView v;
  const uint32_t b = RowBase(r);
  v.dictBits_ = dictWordBits_.data();
  v.onesBits_ = onesWordBits_.data();
  v.indices_ = wordIndices_.data();
  v.dict_ = dict_.data();
  v.dictStart_ = dictStart_.data();
  v.ds_ = stream_.data();
  v.kb_ = uint64_t{b} * stride_;
  v.ib_ = baseIndexStart_[b] * wordIndexBits_;
  v.o0_ = RowOffset(r), v.o1_ = RowOffset(r + 1);
  v.cols_ = cols_;
  v.shift_ = static_cast<uint8_t>(blockShift_);
  v.indexBits_ = static_cast<uint8_t>(wordIndexBits_);
  return v;
}

inline bool CompressedVisibility::AnyInRange(uint32_t r, uint32_t begin, uint32_t end) const {
  return Row(r).AnyInRange(begin, end);
}

/// The same matrix with CRoaring bitmaps.
class RoaringVisibility {
 public:
  enum class Mode : uint8_t {
    kRows,    ///< one run-optimised Roaring bitmap per row
    kDeltas,  ///< the thesis' clustering (raw base vectors) with Roaring XOR deltas
  };

  RoaringVisibility() = default;
  ~RoaringVisibility();
  RoaringVisibility(RoaringVisibility&& other) noexcept;
  RoaringVisibility& operator=(RoaringVisibility&& other) noexcept;
  RoaringVisibility(const RoaringVisibility&) = delete;
  RoaringVisibility& operator=(const RoaringVisibility&) = delete;

  /// Compresses m (lossless). options are used by kDeltas for the clustering.
  [[nodiscard]] static RoaringVisibility Compress(const BitMatrix& m, Mode mode,
                                                  const CompressionOptions& options = {});
  [[nodiscard]] BitMatrix Decode() const;
  void DecodeRow(uint32_t r, uint64_t* words) const;
  [[nodiscard]] bool AnyInRange(uint32_t r, uint32_t begin, uint32_t end) const;

  [[nodiscard]] Mode mode() const { return mode_; }
  [[nodiscard]] uint32_t rows() const { return rows_; }
  [[nodiscard]] uint32_t cols() const { return cols_; }
  /// Bytes of the portable serialisation of all bitmaps, plus the bases and base indices.
  [[nodiscard]] uint64_t SizeInBytes() const;

 private:
  void Clear();
  Mode mode_ = Mode::kRows;
  uint32_t rows_ = 0, cols_ = 0, stride_ = 0;
  std::vector<roaring_bitmap_s*> bitmaps_;  ///< one per row (the row, or its delta)
  std::vector<uint64_t> bases_;             ///< kDeltas: base vectors
  std::vector<uint32_t> rowBase_;           ///< kDeltas: base of each row
};

}  // namespace lcgi
