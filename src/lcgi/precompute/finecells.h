// Where a scene's geometry is fine: a coarse grid over the scene's bounds whose cells are
// marked when many triangles lie in them (a finely tessellated mesh, such as the dragon or the
// Buddha). The visibility calculator asks it whether a bundle of shadow rays passes near fine
// geometry, where 16-ray packets trace slower than Embree's ray stream (their rays diverge deep
// in the BVH), while in coarse parts of a scene packets trace about twice as fast.
#pragma once

#include <cstdint>
#include <vector>

#include "lcgi/scene/scene.h"
#include "lcgi/util/math.h"

namespace lcgi {

struct FineCellsOptions {
  uint32_t cells = 16;         ///< cells per axis over the scene's bounding box
  uint32_t minTriangles = 16;  ///< triangles (by centroid) that make a cell fine
};

/// A grid of cells x cells x cells over the scene's bounding box; a cell is fine when the
/// centroids of at least minTriangles triangles lie in it. A 3D prefix sum of the fine cells
/// answers Touches() with 8 look-ups, whatever the box's size.
class FineCells {
 public:
  FineCells() = default;
  explicit FineCells(const Scene& scene, const FineCellsOptions& options = {});

  /// True when the box [lower, upper] overlaps a fine cell (a point outside the grid counts as
  /// in its nearest cell).
  [[nodiscard]] bool Touches(Vec3 lower, Vec3 upper) const {
    if (fine_ == 0) return false;
    const int x0 = Cell(lower.x, 0), y0 = Cell(lower.y, 1), z0 = Cell(lower.z, 2);
    const int x1 = Cell(upper.x, 0) + 1, y1 = Cell(upper.y, 1) + 1, z1 = Cell(upper.z, 2) + 1;
    return FineIn(x0, y0, z0, x1, y1, z1) != 0;
  }

  /// Cells per axis (0 for a scene without triangles).
  [[nodiscard]] uint32_t cells() const { return n_; }
  /// Number of fine cells.
  [[nodiscard]] uint32_t fine() const { return fine_; }
  /// Whether cell (x, y, z) is fine.
  [[nodiscard]] bool IsFine(uint32_t x, uint32_t y, uint32_t z) const;
  /// The cell holding p on axis a (0 = x, 1 = y, 2 = z), clamped to the grid.
  [[nodiscard]] int Cell(float p, int a) const {
    const float f = (p - lower_[a]) * scale_[a];
    return static_cast<int>(f > 0 ? (f < last_ ? f : last_) : 0.0f);  // NaN -> 0
  }

 private:
  /// Fine cells in [x0, x1) x [y0, y1) x [z0, z1) (inclusion-exclusion over the prefix sums).
  [[nodiscard]] uint32_t FineIn(int x0, int y0, int z0, int x1, int y1, int z1) const {
    return Sum(x1, y1, z1) - Sum(x0, y1, z1) - Sum(x1, y0, z1) - Sum(x1, y1, z0) + Sum(x0, y0, z1) +
           Sum(x0, y1, z0) + Sum(x1, y0, z0) - Sum(x0, y0, z0);
  }
  /// Fine cells in [0, x) x [0, y) x [0, z).
  [[nodiscard]] uint32_t Sum(int x, int y, int z) const {
    return sum_[(static_cast<size_t>(x) * (n_ + 1) + static_cast<size_t>(y)) * (n_ + 1) +
                static_cast<size_t>(z)];
  }

  uint32_t n_ = 0, fine_ = 0;
  float lower_[3] = {0, 0, 0}, scale_[3] = {0, 0, 0};  ///< cell = (p - lower) * scale
  float last_ = 0;                                     ///< n - 1
  std::vector<uint32_t> sum_;                          ///< (n + 1)^3 prefix sums
};

}  // namespace lcgi
