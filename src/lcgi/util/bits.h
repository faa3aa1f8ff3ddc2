// Bit vectors and bit matrices with range queries: "is any bit in [a, b) set" with word masks and
// no extra storage (thesis eq. 4.11 on leaf-ordered VPLs).
#pragma once

#include <bit>
#include <cstdint>
#include <span>
#include <vector>

namespace lcgi {

/// A read-only view of one row of bits (bit i is word i / 64, bit i % 64).
class BitRow {
 public:
  BitRow() = default;
  BitRow(const uint64_t* words, uint32_t bits) : words_(words), bits_(bits) {}

  [[nodiscard]] uint32_t size() const { return bits_; }
  [[nodiscard]] const uint64_t* words() const { return words_; }
  [[nodiscard]] bool Test(uint32_t i) const { return (words_[i >> 6] >> (i & 63)) & 1u; }
  /// True when any bit in [begin, end) is set.
  [[nodiscard]] bool AnyInRange(uint32_t begin, uint32_t end) const {
    if (begin >= end) return false;
    const uint32_t w0 = begin >> 6, w1 = (end - 1) >> 6;
    const uint64_t first = ~uint64_t{0} << (begin & 63);
    const uint64_t last = ~uint64_t{0} >> (63 - ((end - 1) & 63));
    if (w0 == w1) return (words_[w0] & first & last) != 0;
    if (words_[w0] & first) return true;
    for (uint32_t w = w0 + 1; w < w1; ++w)
      if (words_[w]) return true;
    return (words_[w1] & last) != 0;
  }
  /// Number of set bits in [begin, end).
  [[nodiscard]] uint32_t CountInRange(uint32_t begin, uint32_t end) const {
    if (begin >= end) return 0;
    const uint32_t w0 = begin >> 6, w1 = (end - 1) >> 6;
    const uint64_t first = ~uint64_t{0} << (begin & 63);
    const uint64_t last = ~uint64_t{0} >> (63 - ((end - 1) & 63));
    if (w0 == w1) return std::popcount(words_[w0] & first & last);
    uint32_t n = std::popcount(words_[w0] & first) + std::popcount(words_[w1] & last);
    for (uint32_t w = w0 + 1; w < w1; ++w) n += std::popcount(words_[w]);
    return n;
  }

 private:
  const uint64_t* words_ = nullptr;
  uint32_t bits_ = 0;
};

/// rows x cols bits, each row padded to whole 64-bit words.
class BitMatrix {
 public:
  BitMatrix() = default;
  BitMatrix(uint32_t rows, uint32_t cols)
      : rows_(rows), cols_(cols), stride_((cols + 63) / 64), words_(size_t{rows} * stride_, 0) {}

  [[nodiscard]] uint32_t rows() const { return rows_; }
  [[nodiscard]] uint32_t cols() const { return cols_; }
  /// 64-bit words per row.
  [[nodiscard]] uint32_t stride() const { return stride_; }
  [[nodiscard]] BitRow Row(uint32_t r) const { return {&words_[size_t{r} * stride_], cols_}; }
  [[nodiscard]] uint64_t* RowWords(uint32_t r) { return &words_[size_t{r} * stride_]; }
  [[nodiscard]] const uint64_t* RowWords(uint32_t r) const { return &words_[size_t{r} * stride_]; }
  void Set(uint32_t r, uint32_t c, bool value = true) {
    uint64_t& w = words_[size_t{r} * stride_ + (c >> 6)];
    const uint64_t m = uint64_t{1} << (c & 63);
    w = value ? (w | m) : (w & ~m);
  }
  [[nodiscard]] bool Test(uint32_t r, uint32_t c) const { return Row(r).Test(c); }
  [[nodiscard]] std::span<const uint64_t> words() const { return words_; }
  [[nodiscard]] std::span<uint64_t> words() { return words_; }
  bool operator==(const BitMatrix&) const = default;

 private:
  uint32_t rows_ = 0, cols_ = 0, stride_ = 0;
  std::vector<uint64_t> words_;
};

}  // namespace lcgi
