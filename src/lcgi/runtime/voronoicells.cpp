// Voronoi cells one at a time, clipped by the bisectors of the nearby sites of a uniform grid
// (Rycroft 2009, Voro++), on the disc and, through the gnomonic projection, on the sphere.
#include "lcgi/runtime/voronoicells.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>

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
// The id of a polygon edge that lies on no site's bisector (the starting square, the disc's
// tangent).
constexpr uint32_t kDomainLine = 0x3fffffffu;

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
    for (int i = 0; i < 4; ++i) id_[0][i] = kDomainLine;
  }
  /// Keeps the part with a x + b y <= c: 1 when the polygon changed, 0 when it did not, -1 when
  /// the vertex buffer overflowed (Sutherland-Hodgman clipping of a convex polygon). The new
  /// edge on the line gets the given id (the site whose bisector it is).
  /// Test first: most lines do not cut (the search's candidates); a line that most likely cuts
  /// (a hint) skips the vector test, whose wide loads would also wait for the scalar stores of
  /// the clip before.
  template <bool kTestFirst = true>
  int Clip(double a, double b, double c, uint32_t line = kDomainLine) {
    const double* x = buf_[cur_][0];
    const double* y = buf_[cur_][1];
#if defined(__AVX512F__)
    if (kTestFirst && m_ <= 16 && !AnyAbove(x, y, m_, a, b, c)) return 0;
#elif defined(__AVX2__)
    if (kTestFirst && !AnyAbove(x, y, m_, a, b, c)) return 0;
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
    const uint32_t* id = id_[cur_];
    uint32_t* nid = id_[cur_ ^ 1];
    int n = 0;
    for (int i = 0; i < m_; ++i) {
      const int j = i + 1 == m_ ? 0 : i + 1;
      const bool inI = f[i] <= 0, inJ = f[j] <= 0;
      if (n + 2 > kMaxVertices) return -1;
      if (inI) nx[n] = x[i], ny[n] = y[i], nid[n++] = id[i];
      if (inI != inJ) {  // leaving: on along the new line; entering: on along edge i
        const double t = f[i] / (f[i] - f[j]);
        nx[n] = x[i] + t * (x[j] - x[i]);
        ny[n] = y[i] + t * (y[j] - y[i]);
        nid[n++] = inI ? line : id[i];
      }
    }
    for (int i = n; i < n + 3 && n > 0; ++i) nx[i] = nx[0], ny[i] = ny[0];  // AnyAbove's padding
    cur_ ^= 1;
    m_ = n;
    return 1;
  }
  /// Sets the polygon to the given vertices and edge ids (m <= kMaxVertices).
  void Set(const double* x, const double* y, const uint32_t* ids, int m) {
    cur_ = 0, m_ = m;
    for (int i = 0; i < m; ++i) buf_[0][0][i] = x[i], buf_[0][1][i] = y[i], id_[0][i] = ids[i];
    for (int i = m; i < m + 3 && m > 0; ++i) buf_[0][0][i] = x[0], buf_[0][1][i] = y[0];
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
  /// The line of edge i (from vertex i to vertex i + 1): a site's id, or kDomainLine.
  [[nodiscard]] const uint32_t* ids() const {
    return id_[cur_];
  }

 private:
  alignas(64) double buf_[2][2][kMaxVertices + 4];  // + AnyAbove's padding
  uint32_t id_[2][kMaxVertices];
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

// A site's bisector with another, in the site's local frame: a x + b y <= c.
struct Line {
  double a = 0, b = 0, c = 0;
};

// The starting polygon of a site's cell: the square of the first four of its domain lines (x,
// -x, y, -y <= c), clipped by the others.
template <class Sites>
void Start(const Sites& sites, const typename Sites::Local& s, CellPolygon& poly) {
  Line domain[5];
  const int lines = sites.DomainLines(s, domain);
  poly.Square(-domain[1].c, -domain[3].c, domain[0].c, domain[2].c);
  for (int k = 4; k < lines; ++k)
    if (domain[k].c < kInf) poly.Clip(domain[k].a, domain[k].b, domain[k].c);
}

// The disc's cells: sites as interleaved xy, their grid (about 0.7 sites per cell over their
// bounding box: the ring search then visits the near sites about in order of distance; one
// thread, cells ms per frame with 0.7 / 2 sites per cell: colourful 65611 VPLs (26474 sites)
// 26.6 / 30.0, maze 30k (4499) 5.9 / 7.3; 20000 uniform random sites 17.6 / 18.5 (a Zen 1
// machine, before the tangent cut; 0.15-0.7 made no difference on Zen 3 after it).
// Sites are numbered by their grid entry (grid order: neighbours have near numbers). The local
// frame of a site is the plane shifted to it.
struct DiscSites {
  std::vector<double> p;  // 2 per input site
  double radius = 1;
  SiteGrid<2> grid;
  const double* pos = nullptr;  // grid.pos: 2 per entry

  struct Local {
    double x = 0, y = 0;
  };

  static std::vector<double> Interleave(std::span<const Point2> points) {
    std::vector<double> p(2 * points.size());
    for (size_t i = 0; i < points.size(); ++i) p[2 * i] = points[i].x, p[2 * i + 1] = points[i].y;
    return p;
  }
  static double Measure(const std::vector<double>& p, double radius) {
    double lo[2] = {kInf, kInf}, hi[2] = {-kInf, -kInf};
    for (size_t i = 0; i < p.size() / 2; ++i)
      for (int a = 0; a < 2; ++a)
        lo[a] = std::min(lo[a], p[2 * i + a]), hi[a] = std::max(hi[a], p[2 * i + a]);
    return std::max((hi[0] - lo[0]) * (hi[1] - lo[1]), 1e-12 * radius * radius);
  }
  DiscSites(std::span<const Point2> points, double r)
      : p(Interleave(points)),
        radius(r),
        grid(p, Measure(p, r), 0.7, size_t{1} << 22),
        pos(grid.pos.data()) {}

  [[nodiscard]] size_t size() const { return grid.index.size(); }
  [[nodiscard]] double Total() const { return std::numbers::pi * radius * radius; }
  [[nodiscard]] Local LocalOf(size_t e) const { return {pos[2 * e], pos[2 * e + 1]}; }
  [[nodiscard]] Line Bisector(const Local& s, uint32_t f) const {
    const double dx = pos[2 * f] - s.x, dy = pos[2 * f + 1] - s.y;
    return {dx, dy, 0.5 * (dx * dx + dy * dy)};  // p.d <= |d|^2 / 2
  }
  // The starting polygon: the square around the disc, relative to the site, cut by the disc's
  // tangent at the site's direction (x.u <= radius for the unit u towards the site: a
  // half-plane that holds the disc, so the area inside the disc is the same). Near the rim the
  // cell would otherwise reach out to the square's sides: a large polygon, and every site within
  // twice its reach examined. Its lines into out (5; the square's first); returns their count.
  int DomainLines(const Local& s, Line* out) const {
    const double d = std::sqrt(s.x * s.x + s.y * s.y);
    out[0] = {1, 0, radius - s.x}, out[1] = {-1, 0, radius + s.x};
    out[2] = {0, 1, radius - s.y}, out[3] = {0, -1, radius + s.y};
    out[4] = d > 0 ? Line{s.x / d, s.y / d, radius - d} : Line{0, 0, kInf};
    return 5;
  }
  // Whether a cell clipped from hints can stand (any cell can in the disc).
  [[nodiscard]] bool Acceptable(const CellPolygon& poly) const { return poly.size() >= 3; }

  // Cell of site e, searched in the grid (edges' ids: site numbers). False on overflow; *owned
  // false when an earlier exact duplicate (by input index) owns the cell.
  bool Search(size_t e, CellPolygon& poly, bool* owned) const {
    const size_t self = grid.index[e];
    const Local s = LocalOf(e);
    Start(*this, s, poly);
    double q = poly.MaxRadius2();  // R^2: a site farther than 2R cannot cut the polygon
    bool overflow = false;
    *owned = true;
    SearchNeighbours(
        grid, &grid.pos[2 * e], [&] { return q; },
        [&](uint32_t f) {
          const double dx = grid.pos[2 * f] - s.x, dy = grid.pos[2 * f + 1] - s.y;
          return 0.5 * (dx * dx + dy * dy);
        },
        [&](uint32_t f, double half) {
          if (f == e) return true;
          if (half == 0) {
            *owned = grid.index[f] > self;  // an earlier duplicate owns the cell
            return *owned;
          }
          const Line l = Bisector(s, f);
          const int changed = poly.Clip(l.a, l.b, half, f);
          if (changed < 0) return !(overflow = true);
          if (changed > 0) q = poly.size() >= 3 ? poly.MaxRadius2() : 0;
          return true;
        });
    return !overflow;
  }

  // Area of site e's cell (poly, relative to the site) inside the disc.
  [[nodiscard]] double Area(size_t e, const CellPolygon& poly) const {
    if (poly.size() < 3) return 0;
    const Local s = LocalOf(e);
    const double r2 = radius * radius;
    const int m = poly.size();
    const double* x = poly.x();
    const double* y = poly.y();
    bool inside = true;
    for (int k = 0; k < m && inside; ++k)
      inside = (s.x + x[k]) * (s.x + x[k]) + (s.y + y[k]) * (s.y + y[k]) <= r2;
    if (inside) {
      double twice = 0;  // shoelace
      for (int k = 0; k < m; ++k) {
        const int l = k + 1 == m ? 0 : k + 1;
        twice += x[k] * y[l] - x[l] * y[k];
      }
      return 0.5 * std::abs(twice);
    }
    Point2 abs[kMaxVertices];
    for (int k = 0; k < m; ++k) abs[k] = {s.x + x[k], s.y + y[k]};
    return CirclePolygonArea(std::span<const Point2>(abs, m), radius);
  }

  // For the check: whether vertex k lies inside the disc, and whether edge k (from vertex k)
  // crosses the disc with both ends outside it.
  void EdgeFlags(size_t e, const CellPolygon& poly, int k, bool* inside, bool* chord) const {
    const Local s = LocalOf(e);
    const int m = poly.size(), l = k + 1 == m ? 0 : k + 1;
    const double r2 = radius * radius;
    const double ax = s.x + poly.x()[k], ay = s.y + poly.y()[k];
    const double bx = s.x + poly.x()[l], by = s.y + poly.y()[l];
    const bool aIn = ax * ax + ay * ay < r2, bIn = bx * bx + by * by < r2;
    *inside = aIn;
    *chord = false;
    if (!aIn && !bIn && poly.ids()[k] != kDomainLine) {
      // Nearest point of the segment to the disc's centre.
      const double dx = bx - ax, dy = by - ay, len2 = dx * dx + dy * dy;
      const double t = len2 > 0 ? std::clamp(-(ax * dx + ay * dy) / len2, 0.0, 1.0) : 0.0;
      const double cx = ax + t * dx, cy = ay + t * dy;
      *chord = cx * cx + cy * cy < r2;
    }
  }
};

// The sphere's cells, in the gnomonic projection onto the tangent plane of each site (frame
// t1, t2): great circles map to lines, the bisector plane of unit sites s and t is the line
// u (t1.d) + v (t2.d) <= |d|^2 / 2 with d = t - s. About 1.5 sites per cell of the grid that the
// sphere crosses (one thread, cornell 65k VPLs, 47892 sites: 59 ms of cells per frame, 65 ms
// with 3 sites per cell, 61 ms with 0.75). A cell that reaches the starting square (83 degrees
// from its site along the axes) cannot be represented.
struct SphereSites {
  SiteGrid<3> grid;
  const double* pos = nullptr;  // grid.pos: 3 per entry

  struct Local {
    double s[3], t1[3], t2[3];
  };

  explicit SphereSites(std::span<const double> unitXyz)
      : grid(unitXyz, 4 * std::numbers::pi, 1.5, size_t{1} << 22), pos(grid.pos.data()) {}

  [[nodiscard]] size_t size() const { return grid.index.size(); }
  [[nodiscard]] static double Total() { return 4 * std::numbers::pi; }
  [[nodiscard]] Local LocalOf(size_t e) const {
    Local l;
    for (int k = 0; k < 3; ++k) l.s[k] = pos[3 * e + k];
    Perpendicular(l.s, l.t1);
    l.t2[0] = l.s[1] * l.t1[2] - l.s[2] * l.t1[1];
    l.t2[1] = l.s[2] * l.t1[0] - l.s[0] * l.t1[2];
    l.t2[2] = l.s[0] * l.t1[1] - l.s[1] * l.t1[0];
    return l;
  }
  [[nodiscard]] Line Bisector(const Local& l, uint32_t f) const {
    const double* t = &pos[3 * f];
    const double d[3] = {t[0] - l.s[0], t[1] - l.s[1], t[2] - l.s[2]};
    // x.s >= x.t for x = s + u t1 + v t2: u (t1.d) + v (t2.d) <= 1 - s.t = |d|^2 / 2.
    return {l.t1[0] * d[0] + l.t1[1] * d[1] + l.t1[2] * d[2],
            l.t2[0] * d[0] + l.t2[1] * d[1] + l.t2[2] * d[2],
            0.5 * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2])};
  }
  // The starting polygon: the square of half-side kGnomonicHalfSide.
  static int DomainLines(const Local&, Line* out) {
    constexpr double L = kGnomonicHalfSide;
    out[0] = {1, 0, L}, out[1] = {-1, 0, L}, out[2] = {0, 1, L}, out[3] = {0, -1, L};
    return 4;
  }
  static bool TouchesSquare(const CellPolygon& poly) {
    constexpr double L = kGnomonicHalfSide;
    for (int i = 0; i < poly.size(); ++i)
      if (std::max(std::abs(poly.x()[i]), std::abs(poly.y()[i])) >= L * (1 - 1e-9)) return true;
    return false;
  }
  [[nodiscard]] static bool Acceptable(const CellPolygon& poly) {
    return poly.size() >= 3 && !TouchesSquare(poly);
  }

  // Cell of site e, searched in the grid. False on overflow or when the cell is too large for
  // the projection (the whole computation then fails); *owned as for the disc.
  bool Search(size_t e, CellPolygon& poly, bool* owned) const {
    const Local l = LocalOf(e);
    const uint32_t self = grid.index[e];
    Start(*this, l, poly);
    // sin^2 of the largest angle of a vertex from the site: rho^2 / (1 + rho^2) in the
    // gnomonic plane. A site t at chord |t - s| cuts the cell only if |t - s| / 2 <= sin of it.
    auto sin2 = [&] {
      const double r2 = poly.MaxRadius2();
      return r2 / (1 + r2);
    };
    double q = sin2();
    bool overflow = false, tooLarge = false;
    *owned = true;
    int visited = 0;  // candidates examined: a cell still unbounded after many is too large
    SearchNeighbours(
        grid, l.s, [&] { return q; },
        [&](uint32_t f) {
          const double* t = &pos[3 * f];
          const double d[3] = {t[0] - l.s[0], t[1] - l.s[1], t[2] - l.s[2]};
          return 0.5 * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);  // 1 - s.t
        },
        [&](uint32_t f, double half) {
          if (f == e) return true;
          if (++visited == 4096 && TouchesSquare(poly)) return !(tooLarge = true);
          if (half == 0) {
            *owned = grid.index[f] > self;  // an earlier duplicate owns the cell
            return *owned;
          }
          const Line b = Bisector(l, f);
          const int changed = poly.Clip(b.a, b.b, half, f);
          if (changed < 0) return !(overflow = true);
          if (changed > 0) q = sin2();
          return true;
        });
    return !overflow && !tooLarge && !(*owned && TouchesSquare(poly));
  }

  // Fan of spherical triangles (s, x_i, x_j): tan(E / 2) = num / den with, for x = (u, v, 1)
  // / w and w = |(u, v, 1)|, num = u_i v_j - v_i u_j and den = w_i w_j + w_i + w_j + u_i u_j +
  // v_i v_j + 1 (both scaled by w_i w_j > 0). The half angles add up as the argument of the
  // product of the complex numbers den + i num (the cell lies in the site's hemisphere, so
  // the sum stays below pi).
  [[nodiscard]] static double Area(size_t, const CellPolygon& poly) {
    const int m = poly.size();
    if (m < 3) return 0;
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
    return 2 * std::atan2(zi, zr);
  }

  // Every vertex is inside the domain (the whole sphere), no edge is a chord.
  static void EdgeFlags(size_t, const CellPolygon&, int, bool* inside, bool* chord) {
    *inside = true, *chord = false;
  }
};

// Cell of site e when the bisectors of the given sites are exactly its edges, in
// counter-clockwise order (its last frame's neighbours, none of them changed): vertex k where
// the lines of hints k - 1 and k meet. Accepted when the lines turn left (by less than half a
// turn) at every vertex, every edge runs forward along its line (a line that no longer bounds
// the cell gives an edge of negative length), the edges' directions wind once around, and
// every vertex keeps to the starting domain: the polygon is then convex with every edge on its
// line, so it is the intersection of those half-planes (and inside the domain). False
// otherwise (the caller clips instead): O(m), against m clips of O(m) each.
template <class Sites>
bool FromEdges(const Sites& sites, size_t e, std::span<const uint32_t> hints, CellPolygon& poly) {
  constexpr int kLines = 32;
  const int m = static_cast<int>(hints.size());
  if (m < 3 || m + 5 > kLines) return false;
  const typename Sites::Local s = sites.LocalOf(e);
  alignas(64) double a[kLines], b[kLines], c[kLines];
  for (int k = 0; k < m; ++k) {
    const Line l = sites.Bisector(s, hints[k]);
    if (!(l.c > 0)) return false;  // a duplicate
    a[k] = l.a, b[k] = l.b, c[k] = l.c;
  }
  Line domain[5];
  const int lines = m + sites.DomainLines(s, domain);
  for (int k = m; k < lines; ++k)
    a[k] = domain[k - m].a, b[k] = domain[k - m].b, c[k] = domain[k - m].c;
  double x[kLines], y[kLines];
  for (int k = 0; k < m; ++k) {
    const int p = k == 0 ? m - 1 : k - 1;
    const double det = a[p] * b[k] - b[p] * a[k];  // > 0: a left turn from line p to line k
    if (!(det > 0)) return false;
    x[k] = (c[p] * b[k] - c[k] * b[p]) / det;
    y[k] = (a[p] * c[k] - a[k] * c[p]) / det;
  }
  // Edge k, from vertex k to vertex k + 1 on line k, runs along (-b, a): the cell (a x + b y <=
  // c) on its left. Each turn is less than half a turn, so the directions wind once around when
  // they cross the +x direction (a going from < 0 to >= 0) once.
  int crossings = 0;
  double worst = -kInf;
  for (int k = 0; k < m; ++k) {
    const int p = k == 0 ? m - 1 : k - 1, q = k + 1 == m ? 0 : k + 1;
    const double along = (y[q] - y[k]) * a[k] - (x[q] - x[k]) * b[k];
    if (!(along > 0)) return false;
    crossings += a[p] < 0 && a[k] >= 0;
    for (int j = m; j < lines; ++j) worst = std::max(worst, a[j] * x[k] + b[j] * y[k] - c[j]);
  }
  if (crossings != 1 || worst > 0) return false;
  poly.Set(x, y, hints.data(), m);
  return sites.Acceptable(poly);
}

// Cell of site e clipped only by the bisectors of the given sites (a superset of its cell);
// hints from index `likely` on are tested first (they seldom cut). False when a clip
// overflowed, a hint duplicates the site or the cell cannot stand: it must then be searched.
template <class Sites>
bool ClipHints(const Sites& sites, size_t e, std::span<const uint32_t> hints, CellPolygon& poly,
               size_t likely = SIZE_MAX) {
  const typename Sites::Local s = sites.LocalOf(e);
  Start(sites, s, poly);
  for (size_t k = 0; k < hints.size(); ++k) {
    const Line l = sites.Bisector(s, hints[k]);
    if (!(l.c > 0)) return false;
    const int changed = k < likely ? poly.Clip<false>(l.a, l.b, l.c, hints[k])
                                   : poly.Clip<true>(l.a, l.b, l.c, hints[k]);
    if (changed < 0) return false;
  }
  return sites.Acceptable(poly);
}

// The cells' edges for the check of CellHistory: per cell the line ids of its edges in order (a
// row of kSlots, one cache line; larger cells beside), the vertices that lie inside the domain
// (bit k: the first vertex of edge k) and the edges that cross the disc with both ends outside
// it (bit 16 + k).
class CellEdges {
 public:
  static constexpr int kSlots = 16;
  explicit CellEdges(size_t n) : ids_(n * kSlots), flags_(n), count_(n), large_(n) {}

  // Site i's cell, poly in the site's local frame.
  template <class Sites>
  void Set(const Sites& sites, size_t i, const CellPolygon& poly) {
    const int m = poly.size();
    count_[i] = m;
    std::vector<uint32_t>& large = large_[i];
    large.clear();
    uint32_t flags = 0;
    for (int k = 0; k < m; ++k) {
      const uint32_t id = poly.ids()[k];
      bool inside = false, chord = false;
      sites.EdgeFlags(i, poly, k, &inside, &chord);
      if (m <= kSlots) {
        ids_[i * kSlots + k] = id;
        flags |= (inside ? 1u << k : 0u) | (chord ? 1u << (16 + k) : 0u);
      } else {
        large.push_back(id | (inside ? kLargeInside : 0u) | (chord ? kLargeChord : 0u));
      }
    }
    flags_[i] = flags;
  }
  void SetEmpty(size_t i) {
    count_[i] = 0;
    large_[i].clear();
  }

  [[nodiscard]] int Count(size_t i) const { return count_[i]; }
  /// A cell of at most kSlots edges: its ids and flags.
  [[nodiscard]] const uint32_t* Row(size_t i) const { return &ids_[i * kSlots]; }
  [[nodiscard]] uint32_t Flags(size_t i) const { return flags_[i]; }
  [[nodiscard]] uint32_t Id(size_t i, int k) const {
    return count_[i] <= kSlots ? ids_[i * kSlots + k] : large_[i][k] & kIdMask;
  }
  [[nodiscard]] bool Inside(size_t i, int k) const {
    return count_[i] <= kSlots ? (flags_[i] >> k) & 1 : (large_[i][k] & kLargeInside) != 0;
  }
  [[nodiscard]] bool Chord(size_t i, int k) const {
    return count_[i] <= kSlots ? (flags_[i] >> (16 + k)) & 1 : (large_[i][k] & kLargeChord) != 0;
  }

  // Whether lines a and b are consecutive edges of cell c (either order, cyclically).
  [[nodiscard]] bool Adjacent(size_t c, uint32_t a, uint32_t b) const {
    const int m = count_[c];
#if defined(__AVX512F__)
    if (m <= kSlots) {
      if (m < 2) return false;
      const __m512i v = _mm512_loadu_si512(&ids_[c * kSlots]);
      const auto valid = static_cast<__mmask16>((1u << m) - 1);
      const uint32_t ma = _mm512_mask_cmpeq_epi32_mask(valid, v, _mm512_set1_epi32(int(a)));
      const uint32_t mb = _mm512_mask_cmpeq_epi32_mask(valid, v, _mm512_set1_epi32(int(b)));
      // Bit k of Next(x): bit k + 1 of x, cyclically.
      auto next = [m](uint32_t x) { return (x >> 1) | ((x & 1) << (m - 1)); };
      return ((ma & next(mb)) | (mb & next(ma))) != 0;
    }
#endif
    for (int k = 0; k < m; ++k) {
      const uint32_t x = Id(c, k), y = Id(c, k + 1 == m ? 0 : k + 1);
      if ((x == a && y == b) || (x == b && y == a)) return true;
    }
    return false;
  }
  // Whether line a is an edge of cell c.
  [[nodiscard]] bool HasEdge(size_t c, uint32_t a) const {
    const int m = count_[c];
    for (int k = 0; k < m; ++k)
      if (Id(c, k) == a) return true;
    return false;
  }

 private:
  static constexpr uint32_t kIdMask = 0x3fffffffu;  // the line id of a large cell's entry
  static constexpr uint32_t kLargeInside = 1u << 30, kLargeChord = 1u << 31;
  std::vector<uint32_t> ids_;
  std::vector<uint32_t> flags_;
  std::vector<int> count_;
  std::vector<std::vector<uint32_t>> large_;  // cells of more than kSlots edges: id | flags
};

}  // namespace

bool ClipDiscCells(std::span<const Point2> points, double radius, std::vector<double>& area,
                   size_t needed) {
  const size_t n = points.size();
  area.assign(n, 0.0);
  if (n == 0) return true;
  const DiscSites sites(points, radius);
  return ForEachCell(sites.grid, needed, area, [&](size_t e, CellPolygon& poly, double& out) {
    bool owned = true;
    if (!sites.Search(e, poly, &owned)) return false;
    out = owned ? sites.Area(e, poly) : 0;
    return true;
  });
}

// The history's storage, for KeptCells.
struct CellHistoryAccess {
  static std::vector<uint32_t>& Begin(CellHistory& h) { return h.begin_; }
  static std::vector<uint32_t>& Count(CellHistory& h) { return h.count_; }
  static std::vector<uint32_t>& Neighbours(CellHistory& h) { return h.neighbours_; }
  static CellHistory::Stats& Stats(CellHistory& h) { return h.stats_; }
};

namespace {

enum class KeptResult { kDone, kFailed, kKeysNotUnique };

// Why the check suffices. Every cell C_i computed here contains the site's true cell V_i (it is
// clipped by some of the bisectors), and the true cells cover the disc. Suppose that, inside
// the open disc, every vertex of every C_i where the bisectors of j and k meet is also a vertex
// of C_j (between its edges on the bisectors of i and k) and of C_k, and that every edge of C_i
// on the bisector of j that crosses the disc with both ends outside it is an edge of C_j. Then
// the cells meet edge to edge and vertex to vertex inside the disc, so every point of the disc
// away from the edges lies in the same number m of cells; m >= 1 as the C_i contain the V_i,
// and the areas sum to m times the disc's (checked: m = 1). With m = 1 no C_i can hold a point
// of another V_j, so C_i = V_i. (A cell with disc area but no vertex or edge in the disc holds
// the whole disc: m = 2 unless it is the only site, so such a clipped cell is redone at once.)
// A searched cell is exact by itself. A failed check marks the clipped cells of its vertex or
// edge, which are clipped again by their edges and their edges' edges (after one flip of a
// diagonal the new neighbour is among them) and searched if they fail once more. The check of
// a cell depends on its own edges and those of its edges' cells only, so after a round only the
// redone cells, the cells of their old and new edges and the cells whose check failed (a redone
// cell may still lack the site that found it wrong) are checked again.
template <class Sites>
class KeptCells {
 public:
  KeptCells(const Sites& sites, CellHistory& history)
      : sites_(sites),
        history_(history),
        n_(sites.size()),
        edges_(n_),
        cellArea_(n_, 0.0),
        searched_(n_, 0),
        redo_(n_),
        recheck_(n_),
        failedBefore_(n_, 0) {}

  // The cells' areas (in input order) and the new neighbours in the history.
  KeptResult Run(std::span<const uint32_t> keys, std::vector<double>& area) {
    if (!TableKeys(keys)) {  // keys not unique: nothing to keep
      history_.Clear();
      return KeptResult::kKeysNotUnique;
    }
    std::vector<uint32_t> all(n_);
    for (size_t e = 0; e < n_; ++e) all[e] = static_cast<uint32_t>(e);
    if (history_.Empty()) {
      Compute(all, Mode::kSearch);
    } else {
      Compute(all, Mode::kHistory);
      Repair(std::move(all));
    }
    if (failed_) {
      history_.Clear();
      return KeptResult::kFailed;
    }
    for (size_t e = 0; e < n_; ++e) {
      area[sites_.grid.index[e]] = cellArea_[e];
      (searched_[e] ? stats_.searched : stats_.clipped) += 1;
    }
    StoreNeighbours();
    CellHistoryAccess::Stats(history_) = stats_;
    return KeptResult::kDone;
  }

 private:
  // How Compute finds a cell: from the last call's neighbours, from the ring hints gathered for
  // it (ringHints_: kRingSlots per site of the list, its own edges first, ringOwn_ of them), or
  // searched.
  enum class Mode { kHistory, kRing, kSearch };
  static constexpr int kRingSlots = 64;
  static constexpr int kMaxRounds = 8;

  // keyOf_ and siteOfKey_ (sites numbered by grid entry from here on); false when two sites
  // share a key.
  bool TableKeys(std::span<const uint32_t> keys) {
    keyOf_.resize(n_);
    for (size_t e = 0; e < n_; ++e) {
      keyOf_[e] = keys[sites_.grid.index[e]];
      maxKey_ = std::max(maxKey_, keyOf_[e]);
    }
    siteOfKey_.assign(static_cast<size_t>(maxKey_) + 1, UINT32_MAX);
    for (size_t e = 0; e < n_; ++e) {
      if (siteOfKey_[keyOf_[e]] != UINT32_MAX) return false;
      siteOfKey_[keyOf_[e]] = static_cast<uint32_t>(e);
    }
    return true;
  }

  // Computes the cells of the listed sites (ascending).
  void Compute(const std::vector<uint32_t>& list, Mode mode) {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, list.size(), 128), [&](const auto& r) {
      if (failed_.load(std::memory_order_relaxed)) return;
      CellPolygon poly;
      uint32_t hints[kMaxVertices];
      for (size_t t = r.begin(); t < r.end(); ++t) {
        const uint32_t e = list[t];
        bool clipped = false;
        if (mode == Mode::kHistory) {
          int count = 0;
          for (const uint32_t key : history_.Neighbours(keyOf_[e]))
            if (key <= maxKey_ && siteOfKey_[key] != UINT32_MAX && count < kMaxVertices)
              hints[count++] = siteOfKey_[key];
          const std::span<const uint32_t> h(hints, count);
          clipped = count > 0 && (FromEdges(sites_, e, h, poly) || ClipHints(sites_, e, h, poly));
        } else if (mode == Mode::kRing) {
          const std::span<const uint32_t> h(&ringHints_[t * kRingSlots], ringCount_[t]);
          clipped = !h.empty() && ClipHints(sites_, e, h, poly, ringOwn_[t]);
        }
        bool owned = true;
        if (!clipped) {
          if (!sites_.Search(e, poly, &owned)) {
            failed_ = true;
            return;
          }
          searched_[e] = 1;
        }
        cellArea_[e] = owned ? sites_.Area(e, poly) : 0;
        if (owned) {
          edges_.Set(sites_, e, poly);
        } else {
          edges_.SetEmpty(e);
        }
      }
    });
  }

  // Marks e to be redone; true when e is a clipped cell (an exact one is not redone).
  bool Mark(uint32_t e) {
    if (e >= n_ || searched_[e]) return false;
    redo_[e].store(1, std::memory_order_relaxed);
    return true;
  }

  // Whether a site of the edges of cell prev or cur (other than i, prev and cur) is nearer than
  // those three to the point of cell i's vertex where the bisectors of prev and cur meet: then
  // that point is no vertex of the diagram, and i's cell lacks a neighbour.
  [[nodiscard]] bool NearerSite(uint32_t i, uint32_t prev, uint32_t cur) const {
    const typename Sites::Local s = sites_.LocalOf(i);
    const Line p = sites_.Bisector(s, prev), c = sites_.Bisector(s, cur);
    const double det = p.a * c.b - p.b * c.a;
    if (!(std::abs(det) > 0)) return false;
    const double x = (p.c * c.b - c.c * p.b) / det, y = (p.a * c.c - c.a * p.c) / det;
    for (const uint32_t o : {prev, cur}) {
      for (int k = 0; k < edges_.Count(o); ++k) {
        const uint32_t f = edges_.Id(o, k);
        if (f >= n_ || f == i || f == prev || f == cur) continue;
        const Line l = sites_.Bisector(s, f);  // f is nearer where a x + b y > c
        if (l.a * x + l.b * y - l.c > 1e-9 * l.c) return true;
      }
    }
    return false;
  }

  // Checks cell i's vertices and chords inside the disc; marks the clipped cells involved in a
  // failure (and i to be checked again). True when something was marked. At a vertex of i
  // missing from prev's or cur's cell, only the cells found wrong are marked the first time i
  // fails: i when a nearer site shows that its vertex is none of the diagram's (after a flip
  // of the diagonal between four cells, the two that gained a neighbour), else those of prev
  // and cur that lack it. When i fails again, all three are.
  bool CheckCell(uint32_t i) {
    const int m = edges_.Count(i);
    const bool again = failedBefore_[i] != 0;
    bool failedHere = false, marked = false, features = false;
    auto visit = [&](uint32_t prev, uint32_t cur, bool inside, bool chord) {
      if (cur == kDomainLine) return;
      if (inside) {
        features = true;
        if (prev != kDomainLine) {
          const bool inPrev = edges_.Adjacent(prev, i, cur), inCur = edges_.Adjacent(cur, i, prev);
          if (!inPrev || !inCur) {
            failedHere = true;
            bool found = false;  // a wrong cell marked
            if (!again) {
              if (NearerSite(i, prev, cur)) {
                found = Mark(i);
              } else {
                if (!inPrev) found = Mark(prev);
                if (!inCur && Mark(cur)) found = true;
              }
            }
            if (!found) {
              found = Mark(prev);
              if (Mark(i)) found = true;
              if (Mark(cur)) found = true;
            }
            marked |= found;
            return;
          }
        }
      }
      if (chord) {
        features = true;
        if (!edges_.HasEdge(cur, i)) {
          failedHere = true;
          marked |= Mark(i);
          marked |= Mark(cur);
        }
      }
    };
    if (m <= CellEdges::kSlots) {  // the row and its flags read once
      const uint32_t* row = edges_.Row(i);
      const uint32_t flags = edges_.Flags(i);
      for (int k = 0; k < m; ++k)
        visit(row[k == 0 ? m - 1 : k - 1], row[k], (flags >> k) & 1, (flags >> (16 + k)) & 1);
    } else {
      for (int k = 0; k < m; ++k)
        visit(edges_.Id(i, k == 0 ? m - 1 : k - 1), edges_.Id(i, k), edges_.Inside(i, k),
              edges_.Chord(i, k));
    }
    // A cell with disc area but no vertex or edge inside the disc holds all of it: wrong
    // unless it is the only site.
    if (!features && n_ > 1 && cellArea_[i] > 0) failedHere = true, marked |= Mark(i);
    // A failure marks clipped cells only; the cell that found it is checked again once they
    // are redone (they may come back still wrong, and only its check can tell).
    if (failedHere) recheck_[i].store(1, std::memory_order_relaxed), failedBefore_[i] = 1;
    return marked;
  }
  // CheckCell for the listed cells; true when nothing was marked.
  bool Check(const std::vector<uint32_t>& list) {
    std::atomic<bool> clean = true;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, list.size(), 256), [&](const auto& r) {
      bool marked = false;
      for (size_t t = r.begin(); t < r.end(); ++t) marked |= CheckCell(list[t]);
      if (marked) clean = false;
    });
    return clean.load();
  }

  // The ring hints of the cells of ringList_: their edges, then their edges' edges.
  void GatherRings() {
    ringHints_.assign(ringList_.size() * kRingSlots, 0);
    ringCount_.assign(ringList_.size(), 0), ringOwn_.assign(ringList_.size(), 0);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, ringList_.size(), 64), [&](const auto& r) {
      std::vector<uint32_t>& stamp = stamps_.local();
      stamp.resize(n_, 0);
      for (size_t t = r.begin(); t < r.end(); ++t) {
        const uint32_t e = ringList_[t];
        uint32_t* h = &ringHints_[t * kRingSlots];
        int count = 0;
        const auto id = static_cast<uint32_t>(stampBase_ + t + 1);  // this gather's stamp
        stamp[e] = id;
        auto add = [&](uint32_t c) {
          if (c < n_ && stamp[c] != id && count < kRingSlots) stamp[c] = id, h[count++] = c;
        };
        for (int k = 0; k < edges_.Count(e); ++k) add(edges_.Id(e, k));
        ringOwn_[t] = static_cast<uint8_t>(count);
        for (int k = 0; k < ringOwn_[t]; ++k)
          for (int l = 0; l < edges_.Count(h[k]); ++l) add(edges_.Id(h[k], l));
        ringCount_[t] = static_cast<uint8_t>(count);
        repaired_[e] = 1;
      }
    });
    stampBase_ += ringList_.size();
  }

  // Rounds of checking the cells of toCheck and redoing the cells that fail, until every cell
  // passes and the areas sum to the domain's once.
  void Repair(std::vector<uint32_t> toCheck) {
    std::vector<uint32_t> list;
    std::vector<uint8_t> listed(n_, 0);
    repaired_.assign(n_, 0);
    for (int round = 0; !failed_; ++round) {
      list.clear();
      if (round == kMaxRounds) {  // give up on the hints
        for (size_t e = 0; e < n_; ++e)
          if (!searched_[e]) list.push_back(static_cast<uint32_t>(e)), repaired_[e] = 1;
      } else if (!Check(toCheck)) {
        for (size_t e = 0; e < n_; ++e)  // (plain loads: an exchange locks the bus)
          if (redo_[e].load(std::memory_order_relaxed))
            redo_[e].store(0, std::memory_order_relaxed), list.push_back(static_cast<uint32_t>(e));
      } else {
        // Consistent: the areas must sum to the disc's once (m = 1 above), else search them all.
        double sum = 0;
        for (const double a : cellArea_) sum += a;
        if (sum <= sites_.Total() * (1 + 1e-9)) break;
        ++stats_.overlaps;
        for (size_t e = 0; e < n_; ++e)
          if (!searched_[e]) list.push_back(static_cast<uint32_t>(e)), repaired_[e] = 1;
      }
      if (list.empty()) break;
      // To check again: the redone cells and the cells of their old and new edges.
      toCheck.clear();
      auto addEdges = [&] {
        for (const uint32_t r : list) {
          for (int k = -1; k < edges_.Count(r); ++k) {
            const uint32_t c = k < 0 ? r : edges_.Id(r, k);
            if (c < n_ && !listed[c]) listed[c] = 1, toCheck.push_back(c);
          }
        }
      };
      addEdges();
      // A cell is first clipped again by its edges and theirs (after a flip of the diagonal of
      // two cells the new neighbour is a neighbour's neighbour), then searched if it fails
      // again. When most cells failed (the light jumped), their rings are no better hints.
      ringList_.clear(), searchList_.clear();
      const bool rings = list.size() <= n_ / 4;
      for (const uint32_t e : list) (repaired_[e] || !rings ? searchList_ : ringList_).push_back(e);
      GatherRings();
      Compute(ringList_, Mode::kRing);
      Compute(searchList_, Mode::kSearch);
      addEdges();
      for (size_t e = 0; e < n_; ++e) {
        if (!recheck_[e].load(std::memory_order_relaxed)) continue;
        recheck_[e].store(0, std::memory_order_relaxed);
        if (!listed[e]) listed[e] = 1, toCheck.push_back(static_cast<uint32_t>(e));
      }
      for (const uint32_t c : toCheck) listed[c] = 0;
      std::sort(toCheck.begin(), toCheck.end());
      stats_.rounds = round + 1;
    }
  }

  // The neighbours' keys of every cell, in this call's grid order, found by key (into the
  // history's own vectors: the last call's neighbours are no longer read).
  void StoreNeighbours() {
    std::vector<uint32_t> offset(n_ + 1, 0);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n_, 1024), [&](const auto& r) {
      for (size_t e = r.begin(); e < r.end(); ++e) {
        uint32_t c = 0;
        for (int k = 0; k < edges_.Count(e); ++k) c += edges_.Id(e, k) != kDomainLine;
        offset[e + 1] = c;
      }
    });
    for (size_t e = 0; e < n_; ++e) offset[e + 1] += offset[e];
    std::vector<uint32_t>& begin = CellHistoryAccess::Begin(history_);
    std::vector<uint32_t>& count = CellHistoryAccess::Count(history_);
    std::vector<uint32_t>& neighbours = CellHistoryAccess::Neighbours(history_);
    begin.assign(static_cast<size_t>(maxKey_) + 1, 0);
    count.assign(begin.size(), 0);
    neighbours.resize(offset[n_]);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n_, 1024), [&](const auto& r) {
      for (size_t e = r.begin(); e < r.end(); ++e) {
        begin[keyOf_[e]] = offset[e];  // keys are unique
        count[keyOf_[e]] = offset[e + 1] - offset[e];
        uint32_t at = offset[e];
        for (int k = 0; k < edges_.Count(e); ++k)
          if (const uint32_t id = edges_.Id(e, k); id != kDomainLine) neighbours[at++] = keyOf_[id];
      }
    });
  }

  const Sites& sites_;
  CellHistory& history_;
  const size_t n_;
  CellHistory::Stats stats_;
  std::vector<uint32_t> keyOf_, siteOfKey_;  // grid entry -> key -> grid entry
  uint32_t maxKey_ = 0;
  CellEdges edges_;
  std::vector<double> cellArea_;
  std::vector<uint8_t> searched_;  // exact (no hints)
  std::vector<std::atomic<uint8_t>> redo_, recheck_;
  std::vector<uint8_t> failedBefore_;  // its check failed (written by its own check only)
  std::atomic<bool> failed_ = false;
  std::vector<uint8_t> repaired_;  // clipped again once already: searched if it fails again
  std::vector<uint32_t> ringList_, searchList_;
  std::vector<uint32_t> ringHints_;
  std::vector<uint8_t> ringCount_, ringOwn_;
  size_t stampBase_ = 0;
  tbb::enumerable_thread_specific<std::vector<uint32_t>> stamps_;  // per thread, per site
};

}  // namespace

bool ClipDiscCells(std::span<const Point2> points, std::span<const uint32_t> keys, double radius,
                   std::vector<double>& area, CellHistory& history) {
  const size_t n = points.size();
  area.assign(n, 0.0);
  if (n == 0 || keys.size() != n) {
    history.Clear();
    return keys.size() == n;
  }
  const DiscSites sites(points, radius);
  const KeptResult r = KeptCells(sites, history).Run(keys, area);
  if (r == KeptResult::kKeysNotUnique) return ClipDiscCells(points, radius, area);
  return r == KeptResult::kDone;
}

bool ClipSphereCells(std::span<const double> unitXyz, std::vector<double>& area, size_t needed) {
  const size_t n = unitXyz.size() / 3;
  area.assign(n, 0.0);
  if (n == 0) return true;
  const SphereSites sites(unitXyz);
  return ForEachCell(sites.grid, needed, area, [&](size_t e, CellPolygon& poly, double& out) {
    bool owned = true;
    if (!sites.Search(e, poly, &owned)) return false;
    out = owned ? sites.Area(e, poly) : 0;
    return true;
  });
}

bool ClipSphereCells(std::span<const double> unitXyz, std::span<const uint32_t> keys,
                     std::vector<double>& area, CellHistory& history) {
  const size_t n = unitXyz.size() / 3;
  area.assign(n, 0.0);
  if (n == 0 || keys.size() != n) {
    history.Clear();
    return keys.size() == n;
  }
  const SphereSites sites(unitXyz);
  const KeptResult r = KeptCells(sites, history).Run(keys, area);
  if (r == KeptResult::kKeysNotUnique) return ClipSphereCells(unitXyz, area);
  return r == KeptResult::kDone;
}

}  // namespace lcgi
