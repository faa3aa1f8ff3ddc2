// Uniform grid over points: counting sort of the points into cells.
#include "lcgi/runtime/pointgrid.h"

namespace lcgi {

PointGrid::PointGrid(std::span<const Vec3> points, float cellSize, size_t maxCells) {
  Bounds3 b;
  size_t finite = 0;
  for (const Vec3& p : points)
    if (IsFinite(p)) b.Extend(p), ++finite;
  start_.assign(2, 0);
  if (finite == 0) return;
  const Vec3 extent = b.Extent();
  const float diag = std::max(Length(extent), 1e-20f);
  if (!(cellSize > 0) || !std::isfinite(cellSize)) {
    // About four points per cell for points on surfaces: area ~ the sum of the box's face areas.
    const float area = std::max(extent.x * extent.y + extent.y * extent.z + extent.z * extent.x,
                                diag * diag * 1e-6f);
    cellSize = std::sqrt(4 * area / static_cast<float>(finite));
  }
  cellSize = std::max(cellSize, diag * 1e-6f);
  for (;;) {
    double cells = 1;
    for (int a = 0; a < 3; ++a) cells *= std::floor(extent[a] / cellSize) + 1;
    if (cells <= static_cast<double>(std::max<size_t>(maxCells, 1))) break;
    cellSize *= 1.25f;
  }
  cell_ = cellSize;
  inv_ = 1 / cellSize;
  origin_ = b.lower;
  for (int a = 0; a < 3; ++a) dims_[a] = static_cast<int>(std::floor(extent[a] * inv_)) + 1;
  const size_t numCells = static_cast<size_t>(dims_[0]) * dims_[1] * dims_[2];
  std::vector<uint32_t> cellOf(points.size(), 0);
  start_.assign(numCells + 1, 0);
  for (size_t i = 0; i < points.size(); ++i) {
    if (!IsFinite(points[i])) continue;
    int c[3];
    CellOf(points[i], c);
    cellOf[i] = static_cast<uint32_t>(CellIndex(c[0], c[1], c[2]));
    ++start_[cellOf[i] + 1];
  }
  for (size_t k = 0; k < numCells; ++k) start_[k + 1] += start_[k];
  position_.resize(finite);
  index_.resize(finite);
  std::vector<uint32_t> fill(start_.begin(), start_.end() - 1);
  for (size_t i = 0; i < points.size(); ++i) {
    if (!IsFinite(points[i])) continue;
    const uint32_t e = fill[cellOf[i]]++;
    position_[e] = points[i];
    index_[e] = static_cast<uint32_t>(i);
  }
}

}  // namespace lcgi
