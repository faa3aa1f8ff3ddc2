// Voronoi cells one at a time, clipped by the bisectors of the nearby sites of a uniform grid
// (Rycroft 2009, Voro++), on the disc and, through the gnomonic projection, on the sphere.
#include "lcgi/runtime/voronoicells.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

#if defined(__AVX2__)
#include <immintrin.h>
#endif

namespace lcgi {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Vertices of a cell, at most: a site's cell can border many small cells (a VPL next to the
// silhouette samples of the VPL update: cornell at 300 VPLs had a cell of more than 64) and more
// than this is degenerate input.
constexpr int kMaxVertices = 256;
// Half-side of the initial square in the gnomonic plane: cells up to atan(8) = 83 degrees from
// their site along the axes.
constexpr double kGnomonicHalfSide = 8;

#if defined(__AVX512F__)
// Masks of the first m (<= 16) of two 8-lane registers.
inline __mmask8 LowMask(int m) {
  return static_cast<__mmask8>(m >= 8 ? 0xff : (1u << std::max(m, 0)) - 1);
}
// Whether a x_i + b y_i > c for some i < m (m <= 16): most candidate sites do not cut the
// cell, and this test (two masked 8-wide FMAs) is all they cost. An AVX2 form (four vertices per
// FMA) did not help on a Zen 1 machine, 65k disc cells in `lcgi_bench_cuts voronoi 0 0 65000`:
// with masked loads 148-154 ms of CPU against 111-115 without it, with whole loads 81-116
// against 122-127 (within that machine's noise); AVX2 builds use the scalar test in Clip.
inline bool AnyAbove(const double* x, const double* y, int m, double a, double b, double c) {
  const __m512d va = _mm512_set1_pd(a), vb = _mm512_set1_pd(b), vc = _mm512_set1_pd(c);
  const __mmask8 m0 = LowMask(m);
  const __m512d f0 = _mm512_fmadd_pd(va, _mm512_maskz_loadu_pd(m0, x),
                                     _mm512_mul_pd(vb, _mm512_maskz_loadu_pd(m0, y)));
  if (_mm512_mask_cmp_pd_mask(m0, f0, vc, _CMP_GT_OQ)) return true;
  if (m <= 8) return false;
  const __mmask8 m1 = LowMask(m - 8);
  const __m512d f1 = _mm512_fmadd_pd(va, _mm512_maskz_loadu_pd(m1, x + 8),
                                     _mm512_mul_pd(vb, _mm512_maskz_loadu_pd(m1, y + 8)));
  return _mm512_mask_cmp_pd_mask(m1, f1, vc, _CMP_GT_OQ) != 0;
}
#elif defined(__AVX2__)
// The same test four vertices at a time, over whole groups of four: CellPolygon keeps the slots
// after its last vertex filled with copies of its first.
inline bool AnyAbove(const double* x, const double* y, int m, double a, double b, double c) {
  const __m256d va = _mm256_set1_pd(a), vb = _mm256_set1_pd(b), vc = _mm256_set1_pd(c);
  for (int i = 0; i < m; i += 4) {
    const __m256d f =
        _mm256_fmadd_pd(va, _mm256_load_pd(x + i), _mm256_mul_pd(vb, _mm256_load_pd(y + i)));
    if (_mm256_movemask_pd(_mm256_cmp_pd(f, vc, _CMP_GT_OQ))) return true;
  }
  return false;
}
#endif

// A convex polygon in the local coordinates of a site (counter-clockwise), clipped in place.
// Two vertex buffers of kMaxVertices vertices: 8 KiB, on the stack of each worker.
class CellPolygon {
 public:
  void Square(double x0, double y0, double x1, double y1) {
    cur_ = 0, m_ = 4;
    double* x = buf_[0][0];
    double* y = buf_[0][1];
    x[0] = x0, y[0] = y0, x[1] = x1, y[1] = y0, x[2] = x1, y[2] = y1, x[3] = x0, y[3] = y1;
  }
  /// Keeps the part with a x + b y <= c: 1 when the polygon changed, 0 when it did not, -1 when
  /// the vertex buffer overflowed (Sutherland-Hodgman clipping of a convex polygon).
  int Clip(double a, double b, double c) {
    const double* x = buf_[cur_][0];
    const double* y = buf_[cur_][1];
#if defined(__AVX512F__)
    if (m_ <= 16 && !AnyAbove(x, y, m_, a, b, c)) return 0;
#elif defined(__AVX2__)
    if (!AnyAbove(x, y, m_, a, b, c)) return 0;
#endif
    double f[kMaxVertices];
    bool outside = false;
    for (int i = 0; i < m_; ++i) {
      f[i] = a * x[i] + b * y[i] - c;
      outside |= f[i] > 0;
    }
    if (!outside) return 0;
    double* nx = buf_[cur_ ^ 1][0];
    double* ny = buf_[cur_ ^ 1][1];
    int n = 0;
    for (int i = 0; i < m_; ++i) {
      const int j = i + 1 == m_ ? 0 : i + 1;
      const bool inI = f[i] <= 0, inJ = f[j] <= 0;
      if (n + 2 > kMaxVertices) return -1;
      if (inI) nx[n] = x[i], ny[n++] = y[i];
      if (inI != inJ) {
        const double t = f[i] / (f[i] - f[j]);
        nx[n] = x[i] + t * (x[j] - x[i]);
        ny[n++] = y[i] + t * (y[j] - y[i]);
      }
    }
    for (int i = n; i < n + 3 && n > 0; ++i) nx[i] = nx[0], ny[i] = ny[0];  // AnyAbove's padding
    cur_ ^= 1;
    m_ = n;
    return 1;
  }
  /// Largest squared distance of a vertex from the local origin (the site).
  [[nodiscard]] double MaxRadius2() const {
    double r2 = 0;
    for (int i = 0; i < m_; ++i) r2 = std::max(r2, x()[i] * x()[i] + y()[i] * y()[i]);
    return r2;
  }
  [[nodiscard]] int size() const {
    return m_;
  }
  [[nodiscard]] const double* x() const {
    return buf_[cur_][0];
  }
  [[nodiscard]] const double* y() const {
    return buf_[cur_][1];
  }

 private:
  alignas(64) double buf_[2][2][kMaxVertices + 4];  // + AnyAbove's padding
  int cur_ = 0, m_ = 0;
};

// Sites bucketed into cubic cells of a D-dimensional grid (counting sort; coordinates copied in
// cell order, x fastest, so that the sites of a run of cells along x are contiguous).
template <int D>
struct SiteGrid {
  double origin[D] = {};
  double h = 1, inv = 1;
  int dims[D] = {};
  std::vector<uint32_t> start;  // per cell + 1
  std::vector<double> pos;      // D per entry, in cell order
  std::vector<uint32_t> index;  // input index of each entry

  void CellOf(const double* p, int c[D]) const {
    for (int a = 0; a < D; ++a)
      c[a] = std::clamp(static_cast<int>(std::floor((p[a] - origin[a]) * inv)), 0, dims[a] - 1);
  }
  [[nodiscard]] size_t Row(int y, int z) const {
    return (static_cast<size_t>(z) * dims[1] + y) * dims[0];
  }

  // Over n points (D interleaved coordinates, finite): cells of side sqrt(perCell measure / n)
  // (measure: the area the points cover), at most maxCells cells.
  SiteGrid(std::span<const double> p, double measure, double perCell, size_t maxCells) {
    const size_t n = p.size() / D;
    double lo[D], hi[D];
    for (int a = 0; a < D; ++a) lo[a] = kInf, hi[a] = -kInf;
    for (size_t i = 0; i < n; ++i)
      for (int a = 0; a < D; ++a)
        lo[a] = std::min(lo[a], p[i * D + a]), hi[a] = std::max(hi[a], p[i * D + a]);
    double diag = 0;
    for (int a = 0; a < D; ++a) diag = std::max(diag, hi[a] - lo[a]);
    diag = std::max(diag, 1e-300);
    h = std::max(std::sqrt(perCell * measure / static_cast<double>(std::max<size_t>(n, 1))),
                 diag * 1e-6);
    for (;;) {
      double cells = 1;
      for (int a = 0; a < D; ++a) cells *= std::floor((hi[a] - lo[a]) / h) + 1;
      if (cells <= static_cast<double>(maxCells)) break;
      h *= 1.25;
    }
    inv = 1 / h;
    size_t numCells = 1;
    for (int a = 0; a < D; ++a) {
      origin[a] = lo[a];
      dims[a] = static_cast<int>(std::floor((hi[a] - lo[a]) * inv)) + 1;
      numCells *= static_cast<size_t>(dims[a]);
    }
    std::vector<uint32_t> cellOf(n);
    start.assign(numCells + 1, 0);
    for (size_t i = 0; i < n; ++i) {
      int c[D];
      CellOf(&p[i * D], c);
      size_t l = c[D - 1];
      for (int a = D - 2; a >= 0; --a) l = l * dims[a] + c[a];
      cellOf[i] = static_cast<uint32_t>(l);
      ++start[l + 1];
    }
    for (size_t k = 0; k < numCells; ++k) start[k + 1] += start[k];
    pos.resize(n * D);
    index.resize(n);
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (size_t i = 0; i < n; ++i) {
      const uint32_t e = fill[cellOf[i]]++;
      for (int a = 0; a < D; ++a) pos[e * D + a] = p[i * D + a];
      index[e] = static_cast<uint32_t>(i);
    }
  }

  // Cells [lo, hi] (clamped to the grid) of the box of half-width w about p.
  void BoxOf(const double* p, double w, int lo[D], int hi[D]) const {
    for (int a = 0; a < D; ++a) {
      const double l = std::floor((p[a] - w - origin[a]) * inv);
      const double u = std::floor((p[a] + w - origin[a]) * inv);
      lo[a] = static_cast<int>(std::clamp(l, 0.0, dims[a] - 1.0));
      hi[a] = static_cast<int>(std::clamp(u, 0.0, dims[a] - 1.0));
    }
  }

  // Calls visit(begin, end) for the entry ranges of the cells at Chebyshev distance exactly k
  // from cell c that lie in the cell box [lo, hi] (whole rows where the ring runs along x).
  template <typename Visit>
  void VisitRing(const int c[D], int k, const int lo[D], const int hi[D], Visit&& visit) const {
    const int x0 = std::max(c[0] - k, lo[0]), x1 = std::min(c[0] + k, hi[0]);
    auto row = [&](size_t base, bool full) {
      if (full) {
        if (x0 <= x1) visit(start[base + x0], start[base + x1 + 1]);
        return;
      }
      if (c[0] - k >= lo[0]) visit(start[base + c[0] - k], start[base + c[0] - k + 1]);
      if (k > 0 && c[0] + k <= hi[0]) visit(start[base + c[0] + k], start[base + c[0] + k + 1]);
    };
    const int y0 = std::max(c[1] - k, lo[1]), y1 = std::min(c[1] + k, hi[1]);
    if constexpr (D == 2) {
      for (int y = y0; y <= y1; ++y) row(Row(y, 0), std::abs(y - c[1]) == k);
    } else {
      const int z0 = std::max(c[2] - k, lo[2]), z1 = std::min(c[2] + k, hi[2]);
      for (int z = z0; z <= z1; ++z) {
        const bool zEdge = std::abs(z - c[2]) == k;
        for (int y = y0; y <= y1; ++y) row(Row(y, z), zEdge || std::abs(y - c[1]) == k);
      }
    }
  }

  // A distance from p within which every site lies in the rings 0..k around cell c (the
  // distance to the nearest face of their box that is not a face of the grid); infinity when
  // the rings cover the grid.
  [[nodiscard]] double RingBound(const double* p, const int c[D], int k) const {
    double b = kInf;
    for (int a = 0; a < D; ++a) {
      if (c[a] - k > 0) b = std::min(b, p[a] - (origin[a] + (c[a] - k) * h));
      if (c[a] + k + 1 < dims[a]) b = std::min(b, origin[a] + (c[a] + k + 1) * h - p[a]);
    }
    return b < kInf ? b - 1e-9 * h : kInf;  // rounding of the cell assignment
  }
};

// The neighbour search of one cell: rings k = 0, 1, ... of grid cells around the site's cell,
// each restricted to the box of half-width 2 sqrt(q()) about the site (q() = the squared
// distance, in the grid's metric, within which a site can still cut the cell, divided by 4:
// R^2 in the plane, sin^2 of the largest vertex angle on the sphere; it only shrinks).
// half(f) = |p_f - p|^2 / 2; a site with half(f) > 2 q() cannot cut the cell.
// consider(f, half) clips with entry f and returns false to stop (overflow, or the cell is
// owned by a duplicate). Stops when no unvisited site can lie within that distance. (Sorting
// rings 0 and 1 nearest first was measured: the sort costs more than the clips it saves.)
// Returns the last ring visited, or -1 when stopped by consider.
template <int D, typename Q, typename Half, typename Consider>
int SearchNeighbours(const SiteGrid<D>& grid, const double* p, Q&& q, Half&& half,
                     Consider&& consider) {
  int c[D];
  grid.CellOf(p, c);
  for (int k = 0;; ++k) {
    const double reach = 2 * std::sqrt(q()) * (1 + 1e-9) + 1e-9 * grid.h;
    int lo[D], hi[D];
    grid.BoxOf(p, reach, lo, hi);
    bool stop = false;
    grid.VisitRing(c, k, lo, hi, [&](uint32_t b, uint32_t end) {
      for (uint32_t f = b; f < end && !stop; ++f) {
        const double h = half(f);
        if (h <= 2 * q()) stop = !consider(f, h);
      }
    });
    if (stop) return -1;
    // Done when the next ring lies wholly outside the box (or beyond the distance bound).
    bool outside = true;
    for (int a = 0; a < D; ++a) outside &= c[a] - k - 1 < lo[a] && c[a] + k + 1 > hi[a];
    if (outside) return k;
    const double bound = grid.RingBound(p, c, k);
    if (bound == kInf || 0.25 * bound * bound >= q()) return k;
  }
}

// Runs cell(entry, out) for every grid entry in parallel (grid order for locality); false
// when any cell failed.
template <int D, typename CellFn>
bool ForEachCell(const SiteGrid<D>& grid, size_t needed, std::vector<double>& area, CellFn&& cell) {
  std::atomic<bool> failed = false;
  const size_t n = grid.index.size();
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 128), [&](const auto& r) {
    if (failed.load(std::memory_order_relaxed)) return;
    CellPolygon poly;
    for (size_t e = r.begin(); e < r.end(); ++e) {
      if (grid.index[e] >= needed) continue;
      double a = 0;
      if (!cell(e, poly, a)) {
        failed = true;
        return;
      }
      area[grid.index[e]] = a;
    }
  });
  return !failed;
}

// Some unit vector perpendicular to unit a.
void Perpendicular(const double* a, double* t) {
  double u[3] = {0, 0, 0};
  u[std::abs(a[0]) < 0.6 ? 0 : (std::abs(a[1]) < 0.6 ? 1 : 2)] = 1;
  t[0] = a[1] * u[2] - a[2] * u[1];
  t[1] = a[2] * u[0] - a[0] * u[2];
  t[2] = a[0] * u[1] - a[1] * u[0];
  const double inv = 1 / std::sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
  for (int k = 0; k < 3; ++k) t[k] *= inv;
}

}  // namespace

bool ClipDiscCells(std::span<const Point2> points, double radius, std::vector<double>& area,
                   size_t needed) {
  const size_t n = points.size();
  area.assign(n, 0.0);
  if (n == 0) return true;
  std::vector<double> p(2 * n);
  for (size_t i = 0; i < n; ++i) p[2 * i] = points[i].x, p[2 * i + 1] = points[i].y;
  // About 0.7 sites per cell over their bounding box: the ring search then visits the near
  // sites about in order of distance. One thread, cells ms per frame with 0.7 / 2 sites per cell:
  // colourful 65611 VPLs (26474 sites) 26.6 / 30.0, maze 30k (4499) 5.9 / 7.3; 20000 uniform
  // random sites 17.6 / 18.5 (a Zen 1 machine, before the tangent cut; 0.15-0.7 made no
  // difference on Zen 3 after it).
  double lo[2] = {kInf, kInf}, hi[2] = {-kInf, -kInf};
  for (size_t i = 0; i < n; ++i)
    for (int a = 0; a < 2; ++a)
      lo[a] = std::min(lo[a], p[2 * i + a]), hi[a] = std::max(hi[a], p[2 * i + a]);
  const double measure = std::max((hi[0] - lo[0]) * (hi[1] - lo[1]), 1e-12 * radius * radius);
  const SiteGrid<2> grid(p, measure, 0.7, size_t{1} << 22);
  const double r2 = radius * radius;
  return ForEachCell(grid, needed, area, [&](size_t e, CellPolygon& poly, double& out) {
    const double sx = grid.pos[2 * e], sy = grid.pos[2 * e + 1];
    const uint32_t self = grid.index[e];
    // The square around the disc, relative to the site, cut by the disc's tangent at the site's
    // direction (x.u <= radius for the unit u towards the site: a half-plane that holds the disc,
    // so the area inside the disc is the same). Near the rim the cell would otherwise reach out
    // to the square's sides: a large polygon, and every site within twice its reach examined.
    poly.Square(-radius - sx, -radius - sy, radius - sx, radius - sy);
    if (const double d = std::sqrt(sx * sx + sy * sy); d > 0) poly.Clip(sx / d, sy / d, radius - d);
    double q = poly.MaxRadius2();  // R^2: a site farther than 2R cannot cut the polygon
    bool owned = true, overflow = false;
    SearchNeighbours(
        grid, &grid.pos[2 * e], [&] { return q; },
        [&](uint32_t f) {
          const double dx = grid.pos[2 * f] - sx, dy = grid.pos[2 * f + 1] - sy;
          return 0.5 * (dx * dx + dy * dy);
        },
        [&](uint32_t f, double half) {  // bisector: p.d <= |d|^2 / 2
          if (f == e) return true;
          const double dx = grid.pos[2 * f] - sx, dy = grid.pos[2 * f + 1] - sy;
          if (half == 0) {
            owned = grid.index[f] > self;  // an earlier duplicate owns the cell
            return owned;
          }
          const int changed = poly.Clip(dx, dy, half);
          if (changed < 0) return !(overflow = true);
          if (changed > 0) q = poly.size() >= 3 ? poly.MaxRadius2() : 0;
          return true;
        });
    if (overflow) return false;
    out = 0;
    if (!owned || poly.size() < 3) return true;
    const int m = poly.size();
    const double* x = poly.x();
    const double* y = poly.y();
    bool inside = true;
    for (int i = 0; i < m && inside; ++i)
      inside = (sx + x[i]) * (sx + x[i]) + (sy + y[i]) * (sy + y[i]) <= r2;
    if (inside) {
      double twice = 0;  // shoelace
      for (int i = 0; i < m; ++i) {
        const int j = i + 1 == m ? 0 : i + 1;
        twice += x[i] * y[j] - x[j] * y[i];
      }
      out = 0.5 * std::abs(twice);
      return true;
    }
    Point2 abs[kMaxVertices];
    for (int i = 0; i < m; ++i) abs[i] = {sx + x[i], sy + y[i]};
    out = CirclePolygonArea(std::span<const Point2>(abs, m), radius);
    return true;
  });
}

bool ClipSphereCells(std::span<const double> unitXyz, std::vector<double>& area, size_t needed) {
  const size_t n = unitXyz.size() / 3;
  area.assign(n, 0.0);
  if (n == 0) return true;
  // About 1.5 sites per cell of the grid that the sphere crosses (one thread, cornell 65k VPLs,
  // 47892 sites: 59 ms of cells per frame, 65 ms with 3 sites per cell, 61 ms with 0.75).
  const SiteGrid<3> grid(unitXyz, 4 * 3.14159265358979323846, 1.5, size_t{1} << 22);
  constexpr double L = kGnomonicHalfSide;
  return ForEachCell(grid, needed, area, [&](size_t e, CellPolygon& poly, double& out) {
    const double* s = &grid.pos[3 * e];
    const uint32_t self = grid.index[e];
    double t1[3], t2[3];
    Perpendicular(s, t1);
    t2[0] = s[1] * t1[2] - s[2] * t1[1];
    t2[1] = s[2] * t1[0] - s[0] * t1[2];
    t2[2] = s[0] * t1[1] - s[1] * t1[0];
    poly.Square(-L, -L, L, L);
    // sin^2 of the largest angle of a vertex from the site: rho^2 / (1 + rho^2) in the
    // gnomonic plane. A site t at chord |t - s| cuts the cell only if |t - s| / 2 <= sin of it.
    auto sin2 = [&] {
      const double r2 = poly.MaxRadius2();
      return r2 / (1 + r2);
    };
    double q = sin2();
    bool owned = true, overflow = false, tooLarge = false;
    auto touchesSquare = [&] {
      for (int i = 0; i < poly.size(); ++i)
        if (std::max(std::abs(poly.x()[i]), std::abs(poly.y()[i])) >= L * (1 - 1e-9)) return true;
      return false;
    };
    int visited = 0;  // candidates examined: a cell still unbounded after many is too large
    SearchNeighbours(
        grid, s, [&] { return q; },
        [&](uint32_t f) {
          const double* t = &grid.pos[3 * f];
          const double d[3] = {t[0] - s[0], t[1] - s[1], t[2] - s[2]};
          return 0.5 * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);  // 1 - s.t
        },
        [&](uint32_t f, double half) {
          if (f == e) return true;
          if (++visited == 4096 && touchesSquare()) return !(tooLarge = true);
          const double* t = &grid.pos[3 * f];
          const double d[3] = {t[0] - s[0], t[1] - s[1], t[2] - s[2]};
          if (half == 0) {
            owned = grid.index[f] > self;  // an earlier duplicate owns the cell
            return owned;
          }
          // x.s >= x.t for x = s + u t1 + v t2: u (t1.d) + v (t2.d) <= 1 - s.t.
          const double a = t1[0] * d[0] + t1[1] * d[1] + t1[2] * d[2];
          const double bb = t2[0] * d[0] + t2[1] * d[1] + t2[2] * d[2];
          const int changed = poly.Clip(a, bb, half);
          if (changed < 0) return !(overflow = true);
          if (changed > 0) q = sin2();
          return true;
        });
    if (overflow || tooLarge) return false;
    out = 0;
    if (!owned) return true;
    if (touchesSquare()) return false;
    // Fan of spherical triangles (s, x_i, x_j): tan(E / 2) = num / den with, for x = (u, v, 1)
    // / w and w = |(u, v, 1)|, num = u_i v_j - v_i u_j and den = w_i w_j + w_i + w_j + u_i u_j +
    // v_i v_j + 1 (both scaled by w_i w_j > 0). The half angles add up as the argument of the
    // product of the complex numbers den + i num (the cell lies in the site's hemisphere, so
    // the sum stays below pi).
    const int m = poly.size();
    const double* x = poly.x();
    const double* y = poly.y();
    double w[kMaxVertices];
    for (int i = 0; i < m; ++i) w[i] = std::sqrt(1 + x[i] * x[i] + y[i] * y[i]);
    double zr = 1, zi = 0;
    for (int i = 0; i < m; ++i) {
      const int j = i + 1 == m ? 0 : i + 1;
      const double num = x[i] * y[j] - y[i] * x[j];
      const double den = w[i] * w[j] + w[i] + w[j] + x[i] * x[j] + y[i] * y[j] + 1;
      const double r = zr * den - zi * num;
      zi = zr * num + zi * den;
      zr = r;
    }
    out = 2 * std::atan2(zi, zr);
    return true;
  });
}

}  // namespace lcgi
