// Receivers in Morton order, grouped by 16, with interleaved visibility rows.
#include "lcgi/runtime/receivergroups.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <string>

#include "lcgi/util/error.h"
#include "lcgi/util/math.h"

namespace lcgi {
namespace {

uint32_t Spread10(uint32_t v) {
  v &= 0x3ff;
  v = (v | (v << 16)) & 0x030000ff;
  v = (v | (v << 8)) & 0x0300f00f;
  v = (v | (v << 4)) & 0x030c30c3;
  v = (v | (v << 2)) & 0x09249249;
  return v;
}

}  // namespace

std::vector<uint32_t> MortonOrder(std::span<const SurfacePoint> receivers) {
  Bounds3 box;
  for (const SurfacePoint& p : receivers) box.Extend(p.position);
  const Vec3 ext = Max(box.Extent(), Vec3{1e-20f});
  std::vector<uint64_t> keys(receivers.size());
  for (size_t j = 0; j < receivers.size(); ++j) {
    const Vec3 u = (receivers[j].position - box.lower) *
                   Vec3{1023.0f / ext.x, 1023.0f / ext.y, 1023.0f / ext.z};
    const auto q = [](float f) { return static_cast<uint32_t>(std::clamp(f, 0.0f, 1023.0f)); };
    const uint32_t code = Spread10(q(u.x)) | (Spread10(q(u.y)) << 1) | (Spread10(q(u.z)) << 2);
    keys[j] = (uint64_t{code} << 32) | j;
  }
  std::sort(keys.begin(), keys.end());
  std::vector<uint32_t> order(receivers.size());
  for (size_t j = 0; j < order.size(); ++j) order[j] = static_cast<uint32_t>(keys[j]);
  return order;
}

ReceiverGroups::ReceiverGroups(std::span<const SurfacePoint> receivers, const BitMatrix& visibility,
                               bool interleave)
    : order_(MortonOrder(receivers)),
      stride_(visibility.stride()),
      cols_(visibility.cols()),
      interleaved_(interleave) {
  if (visibility.rows() != receivers.size())
    throw Error("ReceiverGroups: visibility has " + std::to_string(visibility.rows()) +
                " rows for " + std::to_string(receivers.size()) + " receivers");
  const uint32_t count = groups();
  if (!interleave || count == 0 || stride_ == 0) return;
  lines_.resize(size_t{count} * stride_);
  nonZero_.resize(size_t{count} * stride_);
  tbb::parallel_for(uint32_t{0}, count, [&](uint32_t g) {
    const std::span<const uint32_t> members = Members(g);
    const uint64_t* rows[kLanes];
    for (uint32_t k = 0; k < kLanes; ++k)
      rows[k] = visibility.RowWords(members[std::min<size_t>(k, members.size() - 1)]);
    WordLine* lines = &lines_[size_t{g} * stride_];
    uint16_t* nonZero = &nonZero_[size_t{g} * stride_];
    for (uint32_t w = 0; w < stride_; ++w) {
      uint32_t any = 0;
      for (uint32_t k = 0; k < kLanes; ++k) {
        lines[w].lane[k] = rows[k][w];
        any |= uint32_t{rows[k][w] != 0} << k;
      }
      nonZero[w] = static_cast<uint16_t>(any);
    }
  });
}

}  // namespace lcgi
