// A uniform 3D grid over a static set of points with exact nearest-point queries (expanding
// shells of cells). Used by the point set (§3.3) and by the VPL energy update's escape handling.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "lcgi/util/math.h"

namespace lcgi {

/// Points bucketed into cubic cells (compressed rows, points copied in cell order). Queries are
/// const and thread-safe.
class PointGrid {
 public:
  PointGrid() = default;
  /// Builds over the points; cellSize <= 0 picks one from the bounds and the count (about four
  /// points per cell for points spread on surfaces). At most maxCells cells (the cell size
  /// grows to fit). Non-finite points are left out of every query.
  PointGrid(std::span<const Vec3> points, float cellSize, size_t maxCells = size_t{1} << 22);

  /// Index (into the build points) of the point nearest to q for which accept(index) is true
  /// and that lies within maxDistance of q, or -1 when there is none. Exact: ties aside, equals
  /// a brute-force search.
  template <typename Accept>
  [[nodiscard]] int Nearest(Vec3 q, Accept&& accept, float maxDistance = kInfinity) const;
  /// Index of the point nearest to q, or -1 for an empty grid.
  [[nodiscard]] int Nearest(Vec3 q) const {
    return Nearest(q, [](uint32_t) { return true; });
  }

  [[nodiscard]] float cellSize() const { return cell_; }
  [[nodiscard]] bool empty() const { return position_.empty(); }
  /// Cell coordinates of p, clamped to the grid.
  void CellOf(Vec3 p, int c[3]) const {
    for (int a = 0; a < 3; ++a) {  // clamped as a float: a far or NaN coordinate is no int
      const float t = std::floor((p[a] - origin_[a]) * inv_);
      c[a] = t > 0 ? static_cast<int>(std::min(t, static_cast<float>(dims_[a] - 1))) : 0;
    }
  }
  [[nodiscard]] const int* dims() const { return dims_; }
  [[nodiscard]] size_t CellIndex(int x, int y, int z) const {
    return (static_cast<size_t>(z) * dims_[1] + y) * dims_[0] + x;
  }
  /// The points of one cell: [begin, end) into positions()/indices().
  [[nodiscard]] uint32_t CellBegin(size_t cell) const { return start_[cell]; }
  [[nodiscard]] uint32_t CellEnd(size_t cell) const { return start_[cell + 1]; }
  [[nodiscard]] std::span<const Vec3> positions() const { return position_; }
  [[nodiscard]] std::span<const uint32_t> indices() const { return index_; }

 private:
  Vec3 origin_;
  float cell_ = 1, inv_ = 1;
  int dims_[3] = {1, 1, 1};
  std::vector<uint32_t> start_;  // per cell + 1
  std::vector<Vec3> position_;   // in cell order
  std::vector<uint32_t> index_;  // build index of each entry
};

template <typename Accept>
int PointGrid::Nearest(Vec3 q, Accept&& accept, float maxDistance) const {
  if (position_.empty() || !IsFinite(q)) return -1;
  int c[3];
  CellOf(q, c);
  float best = maxDistance < kInfinity ? maxDistance * maxDistance : kInfinity;
  int arg = -1;
  for (int k = 0;; ++k) {
    const int lo[3] = {std::max(c[0] - k, 0), std::max(c[1] - k, 0), std::max(c[2] - k, 0)};
    const int hi[3] = {std::min(c[0] + k, dims_[0] - 1), std::min(c[1] + k, dims_[1] - 1),
                       std::min(c[2] + k, dims_[2] - 1)};
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y) {
        const bool inner = std::abs(z - c[2]) < k && std::abs(y - c[1]) < k;
        for (int x = lo[0]; x <= hi[0]; ++x) {
          if (inner && std::abs(x - c[0]) < k) {
            x = std::min(hi[0], c[0] + k - 1);  // skip the already visited interior
            continue;
          }
          const size_t cell = CellIndex(x, y, z);
          for (uint32_t e = start_[cell]; e < start_[cell + 1]; ++e) {
            const float d2 = LengthSquared(position_[e] - q);
            if (d2 < best && accept(index_[e])) best = d2, arg = static_cast<int>(index_[e]);
          }
        }
      }
    // Every unvisited cell lies beyond one of the visited box's faces that is not a grid face.
    float bound = kInfinity;
    bool all = true;
    for (int a = 0; a < 3; ++a) {
      if (c[a] - k > 0) {
        bound = std::min(bound, q[a] - (origin_[a] + (c[a] - k) * cell_));
        all = false;
      }
      if (c[a] + k + 1 < dims_[a]) {
        bound = std::min(bound, origin_[a] + (c[a] + k + 1) * cell_ - q[a]);
        all = false;
      }
    }
    if (all || (bound > 0 && best <= bound * bound)) return arg;
  }
}

}  // namespace lcgi
