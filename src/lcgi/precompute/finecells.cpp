#include "lcgi/precompute/finecells.h"

namespace lcgi {

FineCells::FineCells(const Scene& scene, const FineCellsOptions& options) {
  const Bounds3 b = scene.Bounds();
  if (scene.triangles.empty() || b.Empty() || options.cells == 0) return;
  n_ = options.cells;
  last_ = static_cast<float>(n_ - 1);
  const Vec3 extent = b.Extent();
  for (int a = 0; a < 3; ++a) {
    lower_[a] = b.lower[a];
    scale_[a] = extent[a] > 0 ? static_cast<float>(n_) / extent[a] : 0.0f;
  }
  // Triangles per cell, by centroid.
  std::vector<uint32_t> count(size_t{n_} * n_ * n_, 0);
  for (const Triangle& t : scene.triangles) {
    const Vec3 c =
        (scene.positions[t.v[0]] + scene.positions[t.v[1]] + scene.positions[t.v[2]]) / 3.0f;
    ++count[(static_cast<size_t>(Cell(c.x, 0)) * n_ + static_cast<size_t>(Cell(c.y, 1))) * n_ +
            static_cast<size_t>(Cell(c.z, 2))];
  }
  // sum_[x][y][z] = fine cells in [0, x) x [0, y) x [0, z) (inclusion-exclusion).
  const size_t m = n_ + 1;
  sum_.assign(m * m * m, 0);
  auto at = [&](size_t x, size_t y, size_t z) -> uint32_t& { return sum_[(x * m + y) * m + z]; };
  for (size_t x = 1; x <= n_; ++x)
    for (size_t y = 1; y <= n_; ++y)
      for (size_t z = 1; z <= n_; ++z) {
        const uint32_t f = count[((x - 1) * n_ + (y - 1)) * n_ + (z - 1)] >= options.minTriangles;
        fine_ += f;
        at(x, y, z) = f + at(x - 1, y, z) + at(x, y - 1, z) + at(x, y, z - 1) -
                      at(x - 1, y - 1, z) - at(x - 1, y, z - 1) - at(x, y - 1, z - 1) +
                      at(x - 1, y - 1, z - 1);
      }
}

bool FineCells::IsFine(uint32_t x, uint32_t y, uint32_t z) const {
  if (x >= n_ || y >= n_ || z >= n_) return false;
  const int i = static_cast<int>(x), j = static_cast<int>(y), k = static_cast<int>(z);
  return FineIn(i, j, k, i + 1, j + 1, k + 1) != 0;
}

}  // namespace lcgi
