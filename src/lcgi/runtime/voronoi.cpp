// Voronoi cell areas on the sphere and in the disc with Qhull or by cell clipping (thesis §3.4,
// Laine et al. 2007).
#include "lcgi/runtime/voronoi.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <numbers>
#include <numeric>
#include <string>

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

#include "lcgi/runtime/voronoicells.h"

namespace lcgi {

namespace {

constexpr double kPiD = std::numbers::pi;

// ---- Double precision 3-vectors ---------------------------------------------------------------
struct D3 {
  double x = 0, y = 0, z = 0;
};
D3 operator-(D3 a, D3 b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
D3 operator*(D3 a, double s) {
  return {a.x * s, a.y * s, a.z * s};
}
double Dot(D3 a, D3 b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
D3 Cross(D3 a, D3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
double Norm(D3 a) {
  return std::sqrt(Dot(a, a));
}
// Some unit vector perpendicular to unit a.
D3 Perpendicular(D3 a) {
  const D3 t =
      std::abs(a.x) < 0.6 ? D3{1, 0, 0} : (std::abs(a.y) < 0.6 ? D3{0, 1, 0} : D3{0, 0, 1});
  const D3 p = Cross(a, t);
  return p * (1 / Norm(p));
}

// Signed solid angle of the spherical triangle (a, b, c) of unit vectors: Van Oosterom and
// Strackee (1983), tan(E / 2) = a.(b x c) / (1 + a.b + b.c + c.a).
double SphericalTriangleArea(D3 a, D3 b, D3 c) {
  const double num = Dot(a, Cross(b, c));
  const double den = 1 + Dot(a, b) + Dot(b, c) + Dot(c, a);
  return 2 * std::atan2(num, den);
}

// ---- Qhull --------------------------------------------------------------------------------------
// Qhull prints diagnostics of failed runs; they go nowhere (a failure is handled by the caller).
FILE* QhullErrorFile() {
  static FILE* const file = [] {
    FILE* f = std::fopen("/dev/null", "w");
    return f ? f : stderr;
  }();
  return file;
}

// One Qhull run, freed on destruction. Only the data structures are read after the run (no
// Qhull calls that could longjmp once qh_new_qhull has returned).
class QhullRun {
 public:
  QhullRun() { qh_zero(&qh_, QhullErrorFile()); }
  ~QhullRun() {
    qh_freeqhull(&qh_, !qh_ALL);
    int curlong = 0, totlong = 0;
    qh_memfreeshort(&qh_, &curlong, &totlong);
  }
  QhullRun(const QhullRun&) = delete;
  QhullRun& operator=(const QhullRun&) = delete;

  /// Runs Qhull on a copy of the coordinates; true on success.
  /// Adds the CPU time spent in Qhull to *clockNs.
  bool Run(int dim, std::vector<double> coords, const char* command,
           std::atomic<int64_t>* clockNs) {
    coords_ = std::move(coords);
    std::string cmd = command;
    const int n = static_cast<int>(coords_.size()) / dim;
    timespec t0, t1;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t0);
    const int code =
        qh_new_qhull(&qh_, dim, n, coords_.data(), False, cmd.data(), nullptr, QhullErrorFile());
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t1);
    *clockNs += (t1.tv_sec - t0.tv_sec) * int64_t{1000000000} + (t1.tv_nsec - t0.tv_nsec);
    return code == 0;
  }
  qhT* qh() { return &qh_; }

 private:
  qhT qh_;
  std::vector<double> coords_;
};

// Facet-to-site incidences gathered from a finished Qhull run, as compressed rows per site.
struct Incidence {
  std::vector<uint32_t> offset;  // per site + 1
  std::vector<uint32_t> facets;  // facet numbers (in the order of the facet arrays below)
};

template <typename FacetFn>
Incidence GatherIncidence(qhT* qh, int numSites, FacetFn&& acceptFacet) {
  // Counting sort of (site, facet) pairs.
  std::vector<std::pair<uint32_t, uint32_t>> pairs;
  uint32_t f = 0;
  for (facetT* facet = qh->facet_list; facet && facet->next; facet = facet->next) {
    if (!acceptFacet(facet, f)) continue;
    vertexT *vertex, **vertexp;
    FOREACHsetelement_(vertexT, facet->vertices, vertex) {
      const int id = qh_pointid(qh, vertex->point);
      if (id >= 0 && id < numSites) pairs.emplace_back(static_cast<uint32_t>(id), f);
    }
    ++f;
  }
  Incidence inc;
  inc.offset.assign(static_cast<size_t>(numSites) + 1, 0);
  for (const auto& p : pairs) ++inc.offset[p.first + 1];
  for (int i = 0; i < numSites; ++i) inc.offset[i + 1] += inc.offset[i];
  inc.facets.resize(pairs.size());
  std::vector<uint32_t> fill(inc.offset.begin(), inc.offset.end() - 1);
  for (const auto& p : pairs) inc.facets[fill[p.first]++] = p.second;
  return inc;
}

bool AreasValid(const std::vector<double>& area, double total) {
  double sum = 0;
  for (double a : area) {
    if (!std::isfinite(a) || a < -1e-9 * total) return false;
    sum += a;
  }
  return std::abs(sum - total) <= 1e-6 * total;
}

// Areas from clipping: all of them as AreasValid; only the first `needed` computed: finite,
// non-negative and not more than the total.
bool ClippedAreasValid(const std::vector<double>& area, size_t needed, double total) {
  if (needed >= area.size()) return AreasValid(area, total);
  double sum = 0;
  for (size_t k = 0; k < needed; ++k) {
    if (!std::isfinite(area[k]) || area[k] < 0) return false;
    sum += area[k];
  }
  return sum <= total * (1 + 1e-9);
}

// The cells' history keys (VoronoiOptions::keys) of the valid sites, in their order.
std::vector<uint32_t> KeysOf(const VoronoiOptions& options, const std::vector<int>& valid) {
  std::vector<uint32_t> keys(valid.size());
  for (size_t k = 0; k < valid.size(); ++k) keys[k] = options.keys[valid[k]];
  return keys;
}

// Whether the cells start from the history's neighbours (ClipDiscCells and ClipSphereCells with
// a CellHistory): that computes every valid site's cell, where a search computes only the
// needed ones. When fewer than VoronoiOptions::keptMinNeeded of them are needed the search is
// cheaper (on the maze at 6.5k VPLs the kept cells took 2.4-2.7 times the search's CPU): the
// history is then emptied, since the next frame would start from a stale one.
bool KeepsCells(const VoronoiOptions& options, size_t inputs, size_t needed, size_t valid) {
  if (!options.history || options.keys.size() != inputs) return false;
  if (static_cast<double>(needed) >= options.keptMinNeeded * static_cast<double>(valid))
    return true;
  options.history->Clear();
  return false;
}

// Clamps tiny negatives and rescales so the areas sum to exactly total.
void Normalise(std::vector<double>& area, double total) {
  double sum = 0;
  for (double& a : area) {
    a = std::max(0.0, a);
    sum += a;
  }
  if (sum > 0)
    for (double& a : area) a *= total / sum;
}

int SampleCount(const VoronoiOptions& options, size_t sites) {
  const double cap = 2e8 / static_cast<double>(std::max<size_t>(sites, 1));
  return static_cast<int>(std::clamp<double>(cap, 4096, std::max(4096, options.fallbackSamples)));
}

// ---- Sphere -------------------------------------------------------------------------------------

// All sites on one circle of the sphere (always true for two or three sites): the cells are lunes
// between the two poles of the circle's plane; a lune of dihedral angle t has area 2 t, and the
// dihedral angle of a site's lune is half the sum of its two angular gaps around the circle.
// Returns false when the sites are not on one circle.
bool CocircularSphereAreas(std::span<const D3> s, std::span<const int> valid,
                           std::vector<double>& area) {
  const D3 p0 = s[valid[0]];
  int i1 = valid[0];
  for (int i : valid)
    if (Dot(s[i] - p0, s[i] - p0) > Dot(s[i1] - p0, s[i1] - p0)) i1 = i;
  D3 axis;
  const D3 e1 = s[i1] - p0;
  int i2 = valid[0];
  double best = 0;
  for (int i : valid) {
    const double c = Norm(Cross(e1, s[i] - p0));
    if (c > best) best = c, i2 = i;
  }
  if (best > 1e-12) {
    axis = Cross(e1, s[i2] - p0);
    axis = axis * (1 / Norm(axis));
    for (int i : valid)
      if (std::abs(Dot(axis, s[i] - p0)) > 1e-10) return false;
  } else {
    // At most two distinct directions: any great circle through them.
    const D3 c = Cross(p0, s[i1]);
    axis = Norm(c) > 1e-12 ? c * (1 / Norm(c)) : Perpendicular(p0);
  }
  const D3 u = Perpendicular(axis), v = Cross(axis, u);
  std::vector<std::pair<double, int>> angle;
  angle.reserve(valid.size());
  for (int i : valid) angle.emplace_back(std::atan2(Dot(s[i], v), Dot(s[i], u)), i);
  std::sort(angle.begin(), angle.end());
  const size_t n = angle.size();
  for (size_t k = 0; k < n; ++k) {
    const double prev = k == 0 ? angle[0].first - angle[n - 1].first + 2 * kPiD
                               : angle[k].first - angle[k - 1].first;
    const double next = k + 1 == n ? angle[0].first + 2 * kPiD - angle[k].first
                                   : angle[k + 1].first - angle[k].first;
    area[angle[k].second] = n == 1 ? 4 * kPiD : prev + next;
  }
  return true;
}

// A slab of the domain for one of several parallel Qhull runs: the sites whose coordinate
// (z on the sphere, x in the disc) lies in [lo, hi) are its core; the run also sees the sites
// within the margin m beyond it. A core site's cell from the run is exact when no empty circle
// (cap) of its Voronoi vertices reaches beyond [lo - m, hi + m]: every point of the cell is
// then nearer to the site than to any site outside the run (the test is linear in the point,
// so the cell's vertices suffice). The default slab is everything.
struct Slab {
  double lo = -kInfinity, hi = kInfinity, margin = 0;
  [[nodiscard]] bool Bounded() const { return lo > -kInfinity || hi < kInfinity; }
  [[nodiscard]] bool Sees(double c) const { return c >= lo - margin && c < hi + margin; }
  [[nodiscard]] bool Core(double c) const { return c >= lo && c < hi; }
};

enum class RunStatus { kOk, kFailed, kUncovered };

// Spherical cells of the core sites of one slab (over all valid sites when unbounded) into
// area[] (indexed like s).
RunStatus QhullSphereAreas(std::span<const D3> s, std::span<const int> valid, const Slab& slab,
                           const char* command, std::atomic<int64_t>* clockNs,
                           std::vector<double>& area) {
  std::vector<int> subset;
  std::vector<double> coords;
  for (int i : valid)
    if (slab.Sees(s[i].z)) {
      subset.push_back(i);
      coords.insert(coords.end(), {s[i].x, s[i].y, s[i].z});
    }
  if (subset.size() < 4) return RunStatus::kFailed;
  QhullRun run;
  if (!run.Run(3, std::move(coords), command, clockNs)) return RunStatus::kFailed;
  qhT* qh = run.qh();
  // Voronoi vertex of a hull facet = centre of its empty spherical cap = its outward normal.
  std::vector<D3> vertex;
  const int n = static_cast<int>(subset.size());
  const Incidence inc = GatherIncidence(qh, n, [&](facetT* facet, uint32_t) {
    if (!facet->normal) return false;
    vertex.push_back({facet->normal[0], facet->normal[1], facet->normal[2]});
    return true;
  });
  // Polar angles bounding the caps: theta in [thetaMin, thetaMax] is z in [lo - m, hi + m].
  const double zlo = slab.lo - slab.margin, zhi = slab.hi + slab.margin;
  const double thetaMax = zlo > -1 ? std::acos(std::min(zlo, 1.0)) : kInfinity;
  const double thetaMin = zhi < 1 ? std::acos(std::max(zhi, -1.0)) : -kInfinity;
  std::atomic<bool> uncovered = false;
  tbb::parallel_for(tbb::blocked_range<int>(0, n, 256), [&](const tbb::blocked_range<int>& r) {
    std::vector<std::pair<double, D3>> ring;
    for (int k = r.begin(); k < r.end(); ++k) {
      const D3 site = s[subset[k]];
      if (!slab.Core(site.z)) continue;
      area[subset[k]] = 0;
      const uint32_t b = inc.offset[k], e = inc.offset[k + 1];
      if (e - b < 3) continue;  // not a hull vertex (duplicate or coplanar point): no cell
      const D3 t1 = Perpendicular(site), t2 = Cross(site, t1);
      ring.clear();
      for (uint32_t j = b; j < e; ++j) {
        const D3 w = vertex[inc.facets[j]];
        ring.emplace_back(std::atan2(Dot(w, t2), Dot(w, t1)), w);
        if (slab.Bounded()) {
          const double rho = std::acos(std::clamp(Dot(w, site), -1.0, 1.0));
          const double theta = std::acos(std::clamp(w.z, -1.0, 1.0));
          if (theta + rho > thetaMax || theta - rho < thetaMin) uncovered = true;
        }
      }
      std::sort(ring.begin(), ring.end(),
                [](const auto& a, const auto& c) { return a.first < c.first; });
      double sum = 0;
      for (size_t j = 0; j < ring.size(); ++j)
        sum += SphericalTriangleArea(site, ring[j].second, ring[(j + 1) % ring.size()].second);
      area[subset[k]] = sum;
    }
  });
  return uncovered ? RunStatus::kUncovered : RunStatus::kOk;
}

// Number of slabs for n sites: parallel Qhull runs pay off from some ten thousand sites.
int SlabCount(size_t n, const VoronoiOptions& options) {
  if (options.slabs > 0)
    return static_cast<int>(std::min<size_t>(options.slabs, std::max<size_t>(n / 1000, 1)));
  const int threads = tbb::this_task_arena::max_concurrency();
  return static_cast<int>(std::clamp<size_t>(n / 10000, 1, std::max(1, threads)));
}

// Slabs at quantiles of the coordinate, with a margin of `spacings` mean site spacings.
std::vector<Slab> MakeSlabs(std::vector<double> coord, int count, double domainArea,
                            double spacings) {
  std::vector<Slab> slabs(count);
  const double margin = spacings * std::sqrt(domainArea / static_cast<double>(coord.size()));
  for (int k = 1; k < count; ++k) {
    auto it = coord.begin() + static_cast<std::ptrdiff_t>(coord.size() * k / count);
    std::nth_element(coord.begin(), it, coord.end());
    slabs[k - 1].hi = slabs[k].lo = *it;
  }
  for (Slab& slab : slabs) slab.margin = margin;
  return slabs;
}

// All cells, by parallel slab runs when there are many sites (falling back to one run when a
// slab's cells are not covered), else by one run.
bool QhullSphereAll(std::span<const D3> s, std::span<const int> valid, const char* command,
                    const VoronoiOptions& options, std::atomic<int64_t>* clockNs,
                    std::vector<double>& area, int& slabsUsed) {
  slabsUsed = 1;
  const int count = SlabCount(valid.size(), options);
  if (count > 1) {
    std::vector<double> z;
    for (int i : valid) z.push_back(s[i].z);
    const std::vector<Slab> slabs = MakeSlabs(std::move(z), count, 4 * kPiD, 6);
    std::vector<RunStatus> status(count);
    tbb::parallel_for(0, count, [&](int k) {
      // A slab whose cells reach beyond its margin (large cells: sparse sites) is redone with
      // a doubled margin, twice at most, before giving up on the slabs.
      Slab slab = slabs[k];
      for (int attempt = 0; attempt < 3; ++attempt, slab.margin *= 2) {
        status[k] = QhullSphereAreas(s, valid, slab, command, clockNs, area);
        if (status[k] != RunStatus::kUncovered) break;
      }
    });
    if (std::all_of(status.begin(), status.end(),
                    [](RunStatus st) { return st == RunStatus::kOk; })) {
      std::vector<double> local;
      for (int i : valid) local.push_back(area[i]);
      if (AreasValid(local, 4 * kPiD)) {
        slabsUsed = count;
        return true;
      }
    }
    for (int i : valid) area[i] = 0;
  }
  if (QhullSphereAreas(s, valid, Slab{}, command, clockNs, area) != RunStatus::kOk) return false;
  std::vector<double> local;
  for (int i : valid) local.push_back(area[i]);
  return AreasValid(local, 4 * kPiD);
}

void SampledSphereAreas(std::span<const D3> s, std::span<const int> valid,
                        const VoronoiOptions& options, std::vector<double>& area) {
  const int m = SampleCount(options, valid.size());
  std::vector<uint32_t> owner(m);
  tbb::parallel_for(tbb::blocked_range<int>(0, m, 64), [&](const tbb::blocked_range<int>& r) {
    for (int j = r.begin(); j < r.end(); ++j) {
      const Vec3 d = FibonacciSphere(j, m);
      const D3 w{d.x, d.y, d.z};
      double best = -2;
      uint32_t arg = 0;
      for (size_t k = 0; k < valid.size(); ++k) {
        const double c = Dot(w, s[valid[k]]);
        if (c > best) best = c, arg = static_cast<uint32_t>(k);
      }
      owner[j] = arg;
    }
  });
  for (int j = 0; j < m; ++j) area[valid[owner[j]]] += 4 * kPiD / m;
}

// ---- Disc ---------------------------------------------------------------------------------------

Point2 Circumcentre(Point2 a, Point2 b, Point2 c) {
  const double bx = b.x - a.x, by = b.y - a.y, cx = c.x - a.x, cy = c.y - a.y;
  const double d = 2 * (bx * cy - by * cx);
  const double b2 = bx * bx + by * by, c2 = cx * cx + cy * cy;
  return {a.x + (cy * b2 - by * c2) / d, a.y + (bx * c2 - cx * b2) / d};
}

// Circumcentre of a (possibly merged, co-circular) Delaunay facet from its three best-spread
// vertices; false when they are collinear.
bool FacetCircumcentre(std::span<const Point2> p, std::span<const int> ids, Point2& centre) {
  auto dist2 = [&](int a, int b) {
    const double dx = p[a].x - p[b].x, dy = p[a].y - p[b].y;
    return dx * dx + dy * dy;
  };
  const int a = ids[0];
  int b = ids[0];
  for (int i : ids)
    if (dist2(a, i) > dist2(a, b)) b = i;
  int c = ids[0];
  double best = 0;
  for (int i : ids) {
    const double cr =
        std::abs((p[b].x - p[a].x) * (p[i].y - p[a].y) - (p[b].y - p[a].y) * (p[i].x - p[a].x));
    if (cr > best) best = cr, c = i;
  }
  if (!(best > 0)) return false;
  centre = Circumcentre(p[a], p[b], p[c]);
  return std::isfinite(centre.x) && std::isfinite(centre.y);
}

// Sutherland-Hodgman clip of a convex polygon to the regular 32-gon circumscribing the disc
// of radius r (its corners lie within 0.5% of r outside the circle).
std::vector<Point2> ClipToDiscPolygon(std::vector<Point2> poly, double r) {
  constexpr int kSides = 32;
  for (int side = 0; side < kSides && !poly.empty(); ++side) {
    const double phi = 2 * kPiD * side / kSides;
    const double ux = std::cos(phi), uy = std::sin(phi);  // outward normal; keep u.q <= r
    auto dist = [&](Point2 q) { return ux * q.x + uy * q.y - r; };
    std::vector<Point2> out;
    for (size_t k = 0; k < poly.size(); ++k) {
      const Point2 a = poly[k], b = poly[(k + 1) % poly.size()];
      const double da = dist(a), db = dist(b);
      if (da <= 0) out.push_back(a);
      if ((da <= 0) != (db <= 0)) {
        const double t = da / (da - db);
        out.push_back({a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)});
      }
    }
    poly = std::move(out);
  }
  return poly;
}

// Clipped cells of the core real sites of one slab into area[] (indexed like all[0, numReal));
// the ghosts (all[numReal, ...)) take part in every run.
RunStatus QhullDiscAreas(std::span<const Point2> all, int numReal, double radius, const Slab& slab,
                         const char* command, std::atomic<int64_t>* clockNs,
                         std::vector<double>& area) {
  std::vector<int> subset;
  std::vector<double> coords;
  for (int i = 0; i < static_cast<int>(all.size()); ++i)
    if (i >= numReal || slab.Sees(all[i].x)) {
      subset.push_back(i);
      coords.insert(coords.end(), {all[i].x, all[i].y});
    }
  QhullRun run;
  if (!run.Run(2, std::move(coords), command, clockNs)) return RunStatus::kFailed;
  qhT* qh = run.qh();
  std::vector<Point2> vertex;
  bool ok = true;
  std::vector<int> ids;
  const int n = static_cast<int>(subset.size());
  std::vector<Point2> points(n);
  for (int k = 0; k < n; ++k) points[k] = all[subset[k]];
  const Incidence inc = GatherIncidence(qh, n, [&](facetT* facet, uint32_t) {
    if (facet->upperdelaunay) return false;
    ids.clear();
    vertexT *v, **vp;
    FOREACHsetelement_(vertexT, facet->vertices, v) ids.push_back(qh_pointid(qh, v->point));
    Point2 c;
    for (int id : ids)
      if (id < 0 || id >= n) ok = false;
    if (!ok || !FacetCircumcentre(points, ids, c)) {
      ok = false;
      c = {};
    }
    vertex.push_back(c);
    return true;
  });
  if (!ok) return RunStatus::kFailed;
  const double xlo = slab.lo - slab.margin, xhi = slab.hi + slab.margin;
  std::atomic<bool> uncovered = false;
  tbb::parallel_for(tbb::blocked_range<int>(0, n, 256), [&](const tbb::blocked_range<int>& r) {
    std::vector<std::pair<double, Point2>> ring;
    std::vector<Point2> polygon;
    for (int k = r.begin(); k < r.end(); ++k) {
      if (subset[k] >= numReal) continue;  // a ghost
      const Point2 site = points[k];
      if (!slab.Core(site.x)) continue;
      area[subset[k]] = 0;
      const uint32_t b = inc.offset[k], e = inc.offset[k + 1];
      if (e - b < 3) continue;  // not a vertex of the triangulation (duplicate point): no cell
      ring.clear();
      for (uint32_t j = b; j < e; ++j) {
        const Point2 w = vertex[inc.facets[j]];
        ring.emplace_back(std::atan2(w.y - site.y, w.x - site.x), w);
      }
      std::sort(ring.begin(), ring.end(),
                [](const auto& a, const auto& c) { return a.first < c.first; });
      polygon.clear();
      for (const auto& [angle, w] : ring) polygon.push_back(w);
      area[subset[k]] = CirclePolygonArea(polygon, radius);
      if (slab.Bounded()) {
        // Only the part in the disc matters: check the vertices of the cell clipped to a
        // polygon just containing the disc.
        for (const Point2& q : ClipToDiscPolygon(polygon, radius)) {
          const double rho = std::hypot(q.x - site.x, q.y - site.y);
          if (q.x - rho < xlo || q.x + rho > xhi) uncovered = true;
        }
      }
    }
  });
  return uncovered ? RunStatus::kUncovered : RunStatus::kOk;
}

bool QhullDiscAll(std::span<const Point2> all, int numReal, double radius, const char* command,
                  const VoronoiOptions& options, std::atomic<int64_t>* clockNs,
                  std::vector<double>& area, int& slabsUsed) {
  slabsUsed = 1;
  const double total = kPiD * radius * radius;
  area.assign(numReal, 0.0);
  const int count = SlabCount(static_cast<size_t>(numReal), options);
  if (count > 1) {
    std::vector<double> x;
    for (int i = 0; i < numReal; ++i) x.push_back(all[i].x);
    const std::vector<Slab> slabs = MakeSlabs(std::move(x), count, total, 6);
    std::vector<RunStatus> status(count);
    tbb::parallel_for(0, count, [&](int k) {
      Slab slab = slabs[k];  // redone with a doubled margin when not covered, as on the sphere
      for (int attempt = 0; attempt < 3; ++attempt, slab.margin *= 2) {
        status[k] = QhullDiscAreas(all, numReal, radius, slab, command, clockNs, area);
        if (status[k] != RunStatus::kUncovered) break;
      }
    });
    if (std::all_of(status.begin(), status.end(),
                    [](RunStatus st) { return st == RunStatus::kOk; }) &&
        AreasValid(area, total)) {
      slabsUsed = count;
      return true;
    }
    area.assign(numReal, 0.0);
  }
  return QhullDiscAreas(all, numReal, radius, Slab{}, command, clockNs, area) == RunStatus::kOk &&
         AreasValid(area, total);
}

void SampledDiscAreas(std::span<const Point2> p, std::span<const int> valid, double radius,
                      const VoronoiOptions& options, std::vector<double>& area) {
  const int m = SampleCount(options, valid.size());
  std::vector<uint32_t> owner(m);
  tbb::parallel_for(tbb::blocked_range<int>(0, m, 64), [&](const tbb::blocked_range<int>& r) {
    for (int j = r.begin(); j < r.end(); ++j) {
      const Point2 q = SunflowerDisc(j, m, radius);
      double best = kInfinity;
      uint32_t arg = 0;
      for (size_t k = 0; k < valid.size(); ++k) {
        const double dx = q.x - p[valid[k]].x, dy = q.y - p[valid[k]].y;
        const double d2 = dx * dx + dy * dy;
        if (d2 < best) best = d2, arg = static_cast<uint32_t>(k);
      }
      owner[j] = arg;
    }
  });
  for (int j = 0; j < m; ++j) area[valid[owner[j]]] += kPiD * radius * radius / m;
}

}  // namespace

Vec3 FibonacciSphere(int i, int n) {
  // z uniform in (-1, 1) at the centres of n equal bands; azimuth by the golden angle.
  const double z = 1 - (2 * i + 1) / static_cast<double>(n);
  const double r = std::sqrt(std::max(0.0, 1 - z * z));
  const double phi = i * (kPiD * (3 - std::sqrt(5.0)));
  return {static_cast<float>(r * std::cos(phi)), static_cast<float>(r * std::sin(phi)),
          static_cast<float>(z)};
}

Point2 SunflowerDisc(int i, int n, double radius) {
  const double r = radius * std::sqrt((i + 0.5) / n);
  const double phi = i * (kPiD * (3 - std::sqrt(5.0)));
  return {r * std::cos(phi), r * std::sin(phi)};
}

double CirclePolygonArea(std::span<const Point2> polygon, double radius) {
  // Sum over the edges of the signed area of (disc ∩ triangle(origin, a, b)): the parts of the
  // edge inside the disc contribute a triangle, the parts outside a circular sector.
  const double r2 = radius * radius;
  auto sector = [&](Point2 u, Point2 v) {
    return 0.5 * r2 * std::atan2(u.x * v.y - u.y * v.x, u.x * v.x + u.y * v.y);
  };
  double sum = 0;
  const size_t n = polygon.size();
  for (size_t k = 0; k < n; ++k) {
    const Point2 a = polygon[k], b = polygon[(k + 1) % n];
    const double dx = b.x - a.x, dy = b.y - a.y;
    const double qa = dx * dx + dy * dy;
    if (qa == 0) continue;
    const double qb = a.x * dx + a.y * dy, qc = a.x * a.x + a.y * a.y - r2;
    const double disc = qb * qb - qa * qc;
    if (disc <= 0) {
      sum += sector(a, b);
      continue;
    }
    const double sq = std::sqrt(disc);
    const double t1 = (-qb - sq) / qa, t2 = (-qb + sq) / qa;
    if (t2 <= 0 || t1 >= 1) {
      sum += sector(a, b);
      continue;
    }
    const double s1 = std::max(t1, 0.0), s2 = std::min(t2, 1.0);
    const Point2 p1{a.x + s1 * dx, a.y + s1 * dy}, p2{a.x + s2 * dx, a.y + s2 * dy};
    sum += sector(a, p1) + 0.5 * (p1.x * p2.y - p1.y * p2.x) + sector(p2, b);
  }
  return std::abs(sum);
}

VoronoiAreas SphereVoronoiAreas(std::span<const Vec3> directions, const VoronoiOptions& options) {
  VoronoiAreas out;
  out.area.assign(directions.size(), 0.0);
  std::vector<D3> s(directions.size());
  std::vector<int> valid;
  for (size_t i = 0; i < directions.size(); ++i) {
    const Vec3 d = directions[i];
    const D3 v{d.x, d.y, d.z};
    const double len = Norm(v);
    if (!(len > 0) || !std::isfinite(len)) continue;
    s[i] = v * (1 / len);
    valid.push_back(static_cast<int>(i));
  }
  if (valid.empty()) return out;
  if (valid.size() == 1) {
    out.area[valid[0]] = 4 * kPiD;
    out.method = VoronoiMethod::kExact;
    return out;
  }
  if (!options.forceSampling) {
    if (CocircularSphereAreas(s, valid, out.area)) {
      out.method = VoronoiMethod::kExact;
      Normalise(out.area, 4 * kPiD);
      return out;
    }
    if (options.algorithm == VoronoiAlgorithm::kClipping) {
      std::vector<double> unit(3 * valid.size()), local;
      for (size_t k = 0; k < valid.size(); ++k) {
        const D3 v = s[valid[k]];
        unit[3 * k] = v.x, unit[3 * k + 1] = v.y, unit[3 * k + 2] = v.z;
      }
      // Needed cells: those of the valid sites whose input index is below cellsNeeded (valid
      // is increasing, so they come first).
      const size_t needed = static_cast<size_t>(
          std::lower_bound(valid.begin(), valid.end(), options.cellsNeeded,
                           [](int i, size_t n) { return static_cast<size_t>(i) < n; }) -
          valid.begin());
      bool clipped = false;
      if (KeepsCells(options, directions.size(), needed, valid.size())) {
        clipped = ClipSphereCells(unit, KeysOf(options, valid), local, *options.history);
      } else {
        clipped = ClipSphereCells(unit, local, needed);
      }
      if (clipped && ClippedAreasValid(local, needed, 4 * kPiD)) {
        for (size_t k = 0; k < valid.size(); ++k) out.area[valid[k]] = local[k];
        out.method = VoronoiMethod::kClipping;
        if (needed >= valid.size()) Normalise(out.area, 4 * kPiD);
        return out;
      }
    }
    // Qhull: the default run merges co-circular facets (non-simplicial facets are fine here);
    // if it fails, joggle the input.
    std::atomic<int64_t> clockNs = 0;
    for (const bool joggle : {false, true}) {
      std::fill(out.area.begin(), out.area.end(), 0.0);
      if (QhullSphereAll(s, valid, joggle ? "qhull QJ" : "qhull", options, &clockNs, out.area,
                         out.slabs)) {
        out.method = joggle ? VoronoiMethod::kJoggle : VoronoiMethod::kQhull;
        out.qhullMs = 1e-6 * static_cast<double>(clockNs.load());
        Normalise(out.area, 4 * kPiD);
        return out;
      }
    }
    out.qhullMs = 1e-6 * static_cast<double>(clockNs.load());
    std::fill(out.area.begin(), out.area.end(), 0.0);
  }
  SampledSphereAreas(s, valid, options, out.area);
  out.method = VoronoiMethod::kSampling;
  return out;
}

VoronoiAreas DiscVoronoiAreas(std::span<const Point2> points, double radius,
                              const VoronoiOptions& options) {
  VoronoiAreas out;
  out.area.assign(points.size(), 0.0);
  if (!(radius > 0) || !std::isfinite(radius)) return out;
  std::vector<int> valid;
  std::vector<Point2> all;  // valid sites, then the ghosts
  for (size_t i = 0; i < points.size(); ++i) {
    // Sites far outside the disc own no disc area whenever a site inside exists; they are kept
    // (clipped to zero) but must stay inside the ring of ghosts.
    const Point2 q = points[i];
    if (!std::isfinite(q.x) || !std::isfinite(q.y) || q.x * q.x + q.y * q.y > 4 * radius * radius)
      continue;
    valid.push_back(static_cast<int>(i));
    all.push_back(q);
  }
  if (valid.empty()) return out;
  const double total = kPiD * radius * radius;
  if (valid.size() == 1) {
    out.area[valid[0]] = total;
    out.method = VoronoiMethod::kExact;
    return out;
  }
  if (!options.forceSampling) {
    // Ghost sites on a slightly irregular ring of radius 5.5-6.5 (deliberately not co-circular):
    // a disc point is within 3 radius of every kept site (they lie within 2 radius) and at least
    // 4.5 radius from every ghost, so the ghosts bound all cells without claiming disc area.
    const int numReal = static_cast<int>(all.size());
    if (options.algorithm == VoronoiAlgorithm::kClipping) {
      std::vector<double> local;
      const size_t needed = static_cast<size_t>(
          std::lower_bound(valid.begin(), valid.end(), options.cellsNeeded,
                           [](int i, size_t n) { return static_cast<size_t>(i) < n; }) -
          valid.begin());
      bool clipped = false;
      if (KeepsCells(options, points.size(), needed, valid.size())) {
        clipped = ClipDiscCells(all, KeysOf(options, valid), radius, local, *options.history);
      } else {
        clipped = ClipDiscCells(all, radius, local, needed);
      }
      if (clipped && ClippedAreasValid(local, needed, total)) {
        for (int k = 0; k < numReal; ++k) out.area[valid[k]] = local[k];
        out.method = VoronoiMethod::kClipping;
        if (needed >= valid.size()) Normalise(out.area, total);
        return out;
      }
    }
    constexpr int kGhosts = 24;
    for (int g = 0; g < kGhosts; ++g) {
      const double phi = 2 * kPiD * (g + 0.3 * std::sin(1.7 * g)) / kGhosts;
      const double rg = radius * (6 + 0.5 * std::sin(2.3 * g + 0.4));
      all.push_back({rg * std::cos(phi), rg * std::sin(phi)});
    }
    std::vector<double> local;
    std::atomic<int64_t> clockNs = 0;
    for (const bool joggle : {false, true}) {
      if (QhullDiscAll(all, numReal, radius, joggle ? "qhull d Qbb QJ" : "qhull d Qbb", options,
                       &clockNs, local, out.slabs)) {
        for (int k = 0; k < numReal; ++k) out.area[valid[k]] = local[k];
        out.method = joggle ? VoronoiMethod::kJoggle : VoronoiMethod::kQhull;
        out.qhullMs = 1e-6 * static_cast<double>(clockNs.load());
        Normalise(out.area, total);
        return out;
      }
    }
    out.qhullMs = 1e-6 * static_cast<double>(clockNs.load());
  }
  std::vector<Point2> compact(points.begin(), points.end());
  SampledDiscAreas(compact, valid, radius, options, out.area);
  out.method = VoronoiMethod::kSampling;
  return out;
}

}  // namespace lcgi
