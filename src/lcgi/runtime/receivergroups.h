// The point set as the Lightcuts loop reads it: receivers in Morton order, in groups of 16
// spatial neighbours that share one cut, with each group's visibility rows interleaved word by
// word (the cut tests the same words again and again for all 16 receivers at once). Made once
// per point set and visibility matrix; the receivers and the visibility do not change per frame.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "lcgi/precompute/surfacepoint.h"
#include "lcgi/util/bits.h"

namespace lcgi {

/// The receivers' indices sorted by the Morton code of their positions (30 bits over the
/// receivers' bounding box), ties by index.
[[nodiscard]] std::vector<uint32_t> MortonOrder(std::span<const SurfacePoint> receivers);

class ReceiverGroups {
 public:
  static constexpr uint32_t kLanes = 16;
  /// Word w of the visibility rows of a group's 16 receivers (lane k = receiver k of the group;
  /// a partial last group repeats its last receiver).
  struct alignas(64) WordLine {
    uint64_t lane[kLanes];
  };

  ReceiverGroups() = default;
  /// visibility: rows = receivers. Builds in parallel (oneTBB). interleave = false makes the
  /// order alone (no Lines or NonZero: for a cut loop that reads the rows themselves, see
  /// ReadsInterleavedRows in lightcuts.h). Throws lcgi::Error when the visibility has another
  /// number of rows.
  ReceiverGroups(std::span<const SurfacePoint> receivers, const BitMatrix& visibility,
                 bool interleave = true);

  /// Receiver indices in processing order: group g is order()[16 g, min(16 g + 16, size)).
  [[nodiscard]] std::span<const uint32_t> order() const { return order_; }
  [[nodiscard]] uint32_t receivers() const { return static_cast<uint32_t>(order_.size()); }
  [[nodiscard]] uint32_t groups() const { return (receivers() + kLanes - 1) / kLanes; }
  /// The receivers of group g.
  [[nodiscard]] std::span<const uint32_t> Members(uint32_t g) const {
    const uint32_t begin = g * kLanes;
    return std::span(order_).subspan(begin, std::min(kLanes, receivers() - begin));
  }
  /// Words per visibility row, and the visibility's columns.
  [[nodiscard]] uint32_t stride() const { return stride_; }
  [[nodiscard]] uint32_t cols() const { return cols_; }
  /// Whether Lines and NonZero were made (interleave = true).
  [[nodiscard]] bool interleaved() const { return interleaved_; }
  /// Group g's rows interleaved: stride() lines.
  [[nodiscard]] const WordLine* Lines(uint32_t g) const { return &lines_[size_t{g} * stride_]; }
  /// For each word of group g, bit k set when lane k's word is not zero: stride() entries.
  [[nodiscard]] const uint16_t* NonZero(uint32_t g) const { return &nonZero_[size_t{g} * stride_]; }
  /// Bytes held.
  [[nodiscard]] uint64_t SizeInBytes() const {
    return lines_.size() * sizeof(WordLine) + nonZero_.size() * 2 + order_.size() * 4;
  }

 private:
  std::vector<uint32_t> order_;
  uint32_t stride_ = 0, cols_ = 0;
  bool interleaved_ = false;
  std::vector<WordLine> lines_;
  std::vector<uint16_t> nonZero_;
};

}  // namespace lcgi
