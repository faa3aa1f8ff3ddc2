// Point-set lookup: nearest point and Shepard interpolation in a uniform grid (thesis §3.3).
#include "lcgi/runtime/pointset.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>

#include "lcgi/runtime/lanes.h"

namespace lcgi {

namespace {
// Cap on the interpolation grid: cells and list entries (the cell size grows to fit).
constexpr double kMaxCells = 1 << 22;
constexpr double kEntriesPerPoint = 48;

// The Shepard weight of a listed point p_j (normal n_j, radius r, d = p_j - p) for a query at p
// with normal n, over a lane type (float, or lanes::F16 for sixteen entries at once):
// ((r - |d|) / (r |d|))^2 (n.n_j)^2 when |d| < r and the normals agree, and neither point lies
// behind the other's tangent plane (thin walls; slope: the tolerance). Also whether p is the
// point itself (its value is then used exactly).
template <class F>
struct ShepardTerm {
  F weight;
  decltype(F() > F()) exact;
};
template <class F>
ShepardTerm<F> ShepardWeight(F dx, F dy, F dz, F r, F enx, F eny, F enz, F nx, F ny, F nz, F minDot,
                             F slope) {
  const F d2 = dx * dx + dy * dy + dz * dz;
  const F agree = enx * nx + eny * ny + enz * nz;
  const F dist = lanes::Sqrt(lanes::Max(d2, F(1e-30f)));
  const F front = nx * dx + ny * dy + nz * dz;    // dot(n, p_j - p)
  const F back = enx * dx + eny * dy + enz * dz;  // dot(n_j, p_j - p)
  const auto agrees = agree > minDot;
  const auto ok = (d2 < r * r) & agrees & (front >= -(slope * dist)) & (back <= slope * dist);
  const F s = (r - dist) / (r * dist);
  const decltype(F() > F()) exact((d2 <= F(1e-12f) * r * r) & agrees);  // bool & bool is an int
  return {lanes::Select(ok, s * s * agree * agree, F(0.0f)), exact};
}
}  // namespace

PointSet::PointSet(std::span<const SurfacePoint> points, const PointSetOptions& options)
    : options_(options) {
  static std::atomic<uint64_t> next{1};
  id_ = next.fetch_add(1, std::memory_order_relaxed);
  const size_t n = points.size();
  std::vector<Vec3> positions(n);
  for (size_t j = 0; j < n; ++j) positions[j] = points[j].position;
  nearest_ = PointGrid(positions, 0);
  normal_.resize(n);
  for (size_t j = 0; j < n; ++j) normal_[j] = Normalize(points[j].normal);

  // Interpolation radii: radiusScale times the Poisson radius, or the nearest-neighbour distance.
  radius_.assign(n, 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1024), [&](const auto& r) {
    for (size_t j = r.begin(); j < r.end(); ++j) {
      float base = points[j].radius;
      if (!(base > 0) || !std::isfinite(base)) {
        const int k = nearest_.Nearest(positions[j], [&](uint32_t i) {
          return i != j && LengthSquared(positions[i] - positions[j]) > 0;
        });
        base = k >= 0 ? Length(positions[k] - positions[j]) : 1.0f;
      }
      radius_[j] = options_.radiusScale * base;
    }
  });

  // Records in the nearest grid's (spatially coherent) order; non-finite points are left out.
  const std::span<const uint32_t> order = nearest_.indices();
  std::vector<Record> records;
  records.reserve(order.size());
  buildIndex_.assign(order.begin(), order.end());
  recordOf_.assign(n, ~0u);
  for (size_t k = 0; k < buildIndex_.size(); ++k)
    recordOf_[buildIndex_[k]] = static_cast<uint32_t>(k);
  maxRadius_ = 0;
  minRadius_ = kInfinity;
  for (uint32_t j : order) {
    records.push_back(
        {positions[j], radius_[j], normal_[j], static_cast<uint32_t>(records.size())});
    maxRadius_ = std::max(maxRadius_, radius_[j]);
    minRadius_ = std::min(minRadius_, radius_[j]);
  }
  start_.assign(2, 0);
  if (records.empty()) return;

  // Interpolation grid: cell size about the 75th percentile of R, grown until the cells and the
  // list entries fit their caps.
  Bounds3 b;
  for (const Record& rec : records) b.Extend(rec.position);
  b.lower -= Vec3(maxRadius_);
  b.upper += Vec3(maxRadius_);
  std::vector<float> sorted;
  for (const Record& rec : records) sorted.push_back(rec.radius);
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() * 3 / 4, sorted.end());
  float cell = std::max(options_.cellScale * sorted[sorted.size() * 3 / 4],
                        1e-6f * std::max(b.Diagonal(), 1e-20f));
  const Vec3 extent = b.Extent();
  auto span = [&](float lo, float hi, float origin, float inv, int dim, int& a0, int& a1) {
    a0 = std::clamp(static_cast<int>(std::floor((lo - origin) * inv)), 0, dim - 1);
    a1 = std::clamp(static_cast<int>(std::floor((hi - origin) * inv)), 0, dim - 1);
  };
  for (;;) {
    const float inv = 1 / cell;
    int dims[3];
    double cells = 1;
    for (int a = 0; a < 3; ++a) {
      dims[a] = static_cast<int>(std::floor(extent[a] * inv)) + 1;
      cells *= dims[a];
    }
    double entries = 0;
    if (cells <= kMaxCells) {
      for (const Record& rec : records) {
        double count = 1;
        for (int a = 0; a < 3; ++a) {
          int a0, a1;
          span(rec.position[a] - rec.radius, rec.position[a] + rec.radius, b.lower[a], inv, dims[a],
               a0, a1);
          count *= a1 - a0 + 1;
        }
        entries += count;
      }
    }
    if (cells <= kMaxCells &&
        entries <= std::max(kEntriesPerPoint * static_cast<double>(records.size()), 1e6)) {
      for (int a = 0; a < 3; ++a) dims_[a] = dims[a];
      break;
    }
    cell *= 1.25f;
  }
  cell_ = cell;
  inv_ = 1 / cell;
  origin_ = b.lower;
  const size_t numCells = static_cast<size_t>(dims_[0]) * dims_[1] * dims_[2];
  start_.assign(numCells + 1, 0);
  auto forEachCell = [&](const Record& rec, auto&& fn) {
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a)
      span(rec.position[a] - rec.radius, rec.position[a] + rec.radius, origin_[a], inv_, dims_[a],
           lo[a], hi[a]);
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y)
        for (int x = lo[0]; x <= hi[0]; ++x)
          fn((static_cast<size_t>(z) * dims_[1] + y) * dims_[0] + x);
  };
  for (const Record& rec : records) forEachCell(rec, [&](size_t c) { ++start_[c + 1]; });
  for (size_t c = 0; c < numCells; ++c) start_[c + 1] += start_[c];
  const size_t numEntries = start_[numCells];
  for (auto* v : {&entries_.x, &entries_.y, &entries_.z, &entries_.radius, &entries_.nx,
                  &entries_.ny, &entries_.nz})
    v->assign(numEntries + kPad, 0.0f);
  entries_.record.resize(numEntries);
  std::vector<uint32_t> fill(start_.begin(), start_.end() - 1);
  for (const Record& rec : records)
    forEachCell(rec, [&](size_t c) {
      const uint32_t e = fill[c]++;
      entries_.x[e] = rec.position.x, entries_.y[e] = rec.position.y;
      entries_.z[e] = rec.position.z, entries_.radius[e] = rec.radius;
      entries_.nx[e] = rec.normal.x, entries_.ny[e] = rec.normal.y, entries_.nz[e] = rec.normal.z;
      entries_.record[e] = rec.record;
    });
}

int64_t PointSet::CellAt(Vec3 p) const {
  int c[3];
  for (int a = 0; a < 3; ++a) {
    const float t = (p[a] - origin_[a]) * inv_;
    if (!(t >= 0)) return -1;  // also NaN
    c[a] = static_cast<int>(std::min(t, 2e9f));
    if (c[a] >= dims_[a]) return -1;
  }
  return static_cast<int64_t>((static_cast<size_t>(c[2]) * dims_[1] + c[1]) * dims_[0] + c[0]);
}

int PointSet::Nearest(Vec3 p, Vec3 n) const {
  const float minDot = options_.minNormalDot;
  // The cell's list holds every point j with |p - p_j| < R_j; a point found there closer than
  // the smallest R is nearer than every point not listed.
  const int64_t cell = entries_.record.empty() ? -1 : CellAt(p);
  if (cell >= 0) {
    const Entries& E = entries_;
    float best = minRadius_ * minRadius_;
    int arg = -1;
    for (uint32_t e = start_[cell]; e < start_[cell + 1]; ++e) {
      const float dx = E.x[e] - p.x, dy = E.y[e] - p.y, dz = E.z[e] - p.z;
      const float d2 = dx * dx + dy * dy + dz * dz;
      const float agree = E.nx[e] * n.x + E.ny[e] * n.y + E.nz[e] * n.z;
      if (d2 < best && agree > minDot) best = d2, arg = static_cast<int>(E.record[e]);
    }
    if (arg >= 0) return static_cast<int>(buildIndex_[arg]);
  }
  return nearest_.Nearest(p, [&](uint32_t j) { return Dot(normal_[j], n) > minDot; });
}

template <typename ValueOf>
Rgb PointSet::InterpolateWith(Vec3 p, Vec3 n, ValueOf&& valueOf) const {
  if (entries_.record.empty()) return {};
  // The one cell holding p lists every point whose ball of radius R may contain p.
  const int64_t cell = CellAt(p);
  if (cell >= 0) {
    const float minDot = options_.minNormalDot, slope = options_.planeSlope;
    const float exponent = options_.normalExponent;
    const uint32_t begin = start_[cell], end = start_[cell + 1];
    const float* __restrict ex = entries_.x.data() + begin;
    const float* __restrict ey = entries_.y.data() + begin;
    const float* __restrict ez = entries_.z.data() + begin;
    const float* __restrict er = entries_.radius.data() + begin;
    const float* __restrict enx = entries_.nx.data() + begin;
    const float* __restrict eny = entries_.ny.data() + begin;
    const float* __restrict enz = entries_.nz.data() + begin;
    const uint32_t* __restrict rec = entries_.record.data() + begin;
    // Weights of up to 64 candidates at a time, branch-free (the compiler vectorises this).
    constexpr uint32_t kBatch = 64;
    alignas(64) float weight[kBatch];
    float sumW = 0;
    Rgb sum;
    for (size_t b = 0; b < end - begin; b += kBatch) {
      const size_t count = std::min<size_t>(kBatch, end - begin - b);
      int anyExact = 0;
      for (size_t k = 0; k < count; ++k) {
        const size_t e = b + k;
        const ShepardTerm<float> t =
            ShepardWeight(ex[e] - p.x, ey[e] - p.y, ez[e] - p.z, er[e], enx[e], eny[e], enz[e], n.x,
                          n.y, n.z, minDot, slope);
        weight[k] = t.weight;
        anyExact |= t.exact;
      }
      if (anyExact) {  // at a point itself: its value, exactly (the first such entry)
        for (size_t k = 0; k < count; ++k) {
          const size_t e = b + k;
          if (ShepardWeight(ex[e] - p.x, ey[e] - p.y, ez[e] - p.z, er[e], enx[e], eny[e], enz[e],
                            n.x, n.y, n.z, minDot, slope)
                  .exact)
            return valueOf(rec[e]);
        }
      }
      if (exponent != 2)  // normal agreement weight dot^2 above; another costs a pow per point
        for (size_t k = 0; k < count; ++k)
          if (weight[k] > 0) {
            const size_t e = b + k;
            weight[k] *= std::pow(enx[e] * n.x + eny[e] * n.y + enz[e] * n.z, exponent - 2);
          }
      // Branch-free over all candidates (a zero weight adds nothing; which candidates count is
      // unpredictable, so a branch would mispredict), four independent sums.
      Rgb part[4];
      float partW[4] = {0, 0, 0, 0};
      size_t k = 0;
      for (; k + 4 <= count; k += 4)
        for (size_t u = 0; u < 4; ++u) {
          const float w = weight[k + u];
          partW[u] += w;
          part[u] += valueOf(rec[b + k + u]) * w;
        }
      for (; k < count; ++k) {
        partW[0] += weight[k];
        part[0] += valueOf(rec[b + k]) * weight[k];
      }
      sumW += (partW[0] + partW[1]) + (partW[2] + partW[3]);
      sum += (part[0] + part[1]) + (part[2] + part[3]);
    }
    if (sumW > 0) return sum / sumW;
  }
  return Fallback(p, n, valueOf);
}

void PointSet::InterpolationWeights(Vec3 p, Vec3 n, std::vector<uint32_t>& index,
                                    std::vector<float>& weight) const {
  if (entries_.record.empty()) return;
  const size_t first = index.size();
  const int64_t cell = CellAt(p);
  if (cell >= 0) {
    const Entries& E = entries_;
    const float minDot = options_.minNormalDot, slope = options_.planeSlope;
    float sumW = 0;
    for (uint32_t e = start_[cell]; e < start_[cell + 1]; ++e) {
      const ShepardTerm<float> t =
          ShepardWeight(E.x[e] - p.x, E.y[e] - p.y, E.z[e] - p.z, E.radius[e], E.nx[e], E.ny[e],
                        E.nz[e], n.x, n.y, n.z, minDot, slope);
      const uint32_t j = buildIndex_[E.record[e]];
      if (t.exact) {  // at a point itself: its value, exactly (the first such entry)
        index.resize(first), weight.resize(first);
        index.push_back(j), weight.push_back(1);
        return;
      }
      float w = t.weight;
      if (w > 0 && options_.normalExponent != 2)
        w *= std::pow(E.nx[e] * n.x + E.ny[e] * n.y + E.nz[e] * n.z, options_.normalExponent - 2);
      if (w > 0) index.push_back(j), weight.push_back(w), sumW += w;
    }
    if (sumW > 0) {
      for (size_t k = first; k < weight.size(); ++k) weight[k] /= sumW;
      return;
    }
  }
  if (const int j = FallbackPoint(p, n); j >= 0)
    index.push_back(static_cast<uint32_t>(j)), weight.push_back(1);
}

int PointSet::FallbackPoint(Vec3 p, Vec3 n) const {
  // The nearest point with an agreeing normal, within fallbackScale * R_max.
  const float minDot = options_.minNormalDot;
  return nearest_.Nearest(
      p, [&](uint32_t i) { return Dot(normal_[i], n) > minDot; },
      options_.fallbackScale * maxRadius_);
}

template <typename ValueOf>
Rgb PointSet::Fallback(Vec3 p, Vec3 n, ValueOf&& valueOf) const {
  const int j = FallbackPoint(p, n);
  return j >= 0 ? valueOf(recordOf_[j]) : Rgb{};
}

Rgb PointSet::Interpolate(Vec3 p, Vec3 n, std::span<const Rgb> values) const {
  return InterpolateWith(p, n, [&](uint32_t record) { return values[buildIndex_[record]]; });
}

PointSet::GridValues PointSet::Layout(std::span<const Rgb> values) const {
  GridValues out;
  Layout(values, out);
  return out;
}

void PointSet::Layout(std::span<const Rgb> values, GridValues& out) const {
  out.values = values;
  out.layout = this;
  const size_t n = entries_.record.size();
  for (auto* c : {&out.r, &out.g, &out.b}) {
    c->resize(n + kPad);
    std::fill(c->begin() + static_cast<std::ptrdiff_t>(n), c->end(), 0.0f);
  }
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 16384), [&](const auto& range) {
    for (size_t e = range.begin(); e < range.end(); ++e) {
      const uint32_t j = buildIndex_[entries_.record[e]];
      const Rgb v = j < values.size() ? values[j] : Rgb{};
      out.r[e] = v.r, out.g[e] = v.g, out.b[e] = v.b;
    }
  });
}

#if defined(LCGI_LANES16)
namespace {

#if defined(__AVX512F__)
using FW = lanes::F16;
using MW = lanes::M16;
constexpr uint32_t kWidth = 16;
float SumLanes(FW x) {
  return lanes::Sum16(x);
}
#else
// AVX2: eight at a time (sixteen take two registers per value, and the weight's temporaries
// spilled to the stack: 145 ns a pixel, 40% of `bench frame`'s time at 1280 x 720).
using FW = lanes::F8;
using MW = lanes::M8;
constexpr uint32_t kWidth = 8;
float SumLanes(FW x) {
  return lanes::Sum8(x);
}
#endif

// The candidates of one query in structure-of-arrays form (a cell's list of the grid); every
// array is readable kWidth entries past count.
struct Candidates {
  const float *x, *y, *z, *radius, *nx, *ny, *nz;
  const float *r, *g, *b;  // the values
  const uint32_t* record;
  uint32_t count;
};

// The Shepard sums over the candidates at p (normal n), kWidth candidates at a time.
struct ShepardSums {
  float weight = 0;
  Rgb value;
  uint32_t exact = UINT32_MAX;  // the first candidate at p itself (its value is used exactly)
};
ShepardSums SumShepard(const Candidates& c, Vec3 p, Vec3 n, float minDot, float slope) {
  const FW px(p.x), py(p.y), pz(p.z), nx(n.x), ny(n.y), nz(n.z);
  const FW fMinDot(minDot), fSlope(slope);
  FW sw(0.0f), sr(0.0f), sg(0.0f), sb(0.0f);
  constexpr uint32_t kAll = (1u << kWidth) - 1;
  for (uint32_t e = 0; e < c.count; e += kWidth) {
    // Whole vectors: lanes past the end read the next entries or padding, and add nothing
    // (their weights and values are set to 0: a value may be any float).
    const MW valid = MW::FromBits(c.count - e >= kWidth ? kAll : (1u << (c.count - e)) - 1);
    auto load = [&](const float* a) { return FW::Load(a + e); };
    const ShepardTerm<FW> t =
        ShepardWeight(load(c.x) - px, load(c.y) - py, load(c.z) - pz, load(c.radius), load(c.nx),
                      load(c.ny), load(c.nz), nx, ny, nz, fMinDot, fSlope);
    if (const uint32_t exact = (t.exact & valid).Bits()) {
      ShepardSums at;
      at.exact = e + static_cast<uint32_t>(std::countr_zero(exact));
      return at;
    }
    const FW w = lanes::Select(valid, t.weight, FW(0.0f));
    sw = sw + w;
    auto value = [&](const float* a) { return lanes::Select(valid, load(a), FW(0.0f)); };
    sr = sr + w * value(c.r), sg = sg + w * value(c.g), sb = sb + w * value(c.b);
  }
  return {.weight = SumLanes(sw), .value = Rgb(SumLanes(sr), SumLanes(sg), SumLanes(sb))};
}

}  // namespace
#endif

Rgb PointSet::Interpolate(Vec3 p, Vec3 n, const GridValues& v) const {
  if (v.layout != this || v.r.size() != entries_.record.size() + kPad) return {};
#if defined(LCGI_LANES16)
  const int64_t cell = entries_.record.empty() ? -1 : CellAt(p);
  if (cell >= 0 && options_.normalExponent == 2) {
    const uint32_t begin = start_[cell];
    const Entries& E = entries_;
    const Candidates c{E.x.data() + begin,      E.y.data() + begin,      E.z.data() + begin,
                       E.radius.data() + begin, E.nx.data() + begin,     E.ny.data() + begin,
                       E.nz.data() + begin,     v.r.data() + begin,      v.g.data() + begin,
                       v.b.data() + begin,      E.record.data() + begin, start_[cell + 1] - begin};
    const ShepardSums sums = SumShepard(c, p, n, options_.minNormalDot, options_.planeSlope);
    return Resolve(sums.exact < c.count ? c.record[sums.exact] : ~0u, sums.weight, sums.value, p, n,
                   v.values);
  }
#endif
  return Interpolate(p, n, v.values);
}

#if defined(LCGI_LANES16)
namespace {
// The shared candidates of one cell's queries in a batch, copied (21 KiB on the worker's stack).
constexpr uint32_t kMaxShared = 448;
struct alignas(64) SharedCandidates {
  float x[kMaxShared], y[kMaxShared], z[kMaxShared], radius[kMaxShared];
  float nx[kMaxShared], ny[kMaxShared], nz[kMaxShared];
  float r[kMaxShared], g[kMaxShared], b[kMaxShared];
  uint32_t record[kMaxShared], entry[kMaxShared];
};
constexpr size_t kBatch = 16;  // queries grouped at a time

// The weights of the k shared candidates at the queries lane[0..count) of p, n, kWidth queries
// at a time in the lanes against one candidate after the other: per block of lanes
// [l0, l0 + used), begin(), then add(j, weights) for each candidate j, then end(l0, used,
// exact, exactAt): bit l of exact set when query l0 + l is at a point itself, exactAt[l] its
// first such candidate (whose value it takes exactly).
template <class Begin, class Add, class End>
void WeighShared(const SharedCandidates& sh, uint32_t k, std::span<const Vec3> p,
                 std::span<const Vec3> n, const uint32_t* lane, uint32_t count, float minDot,
                 float slope, Begin&& begin, Add&& add, End&& end) {
  for (uint32_t l0 = 0; l0 < count; l0 += kWidth) {
    alignas(64) float qx[kWidth], qy[kWidth], qz[kWidth], qnx[kWidth], qny[kWidth], qnz[kWidth];
    const uint32_t used = std::min(kWidth, count - l0);  // the rest repeat the last
    for (uint32_t l = 0; l < kWidth; ++l) {
      const size_t i = lane[l0 + std::min(l, used - 1)];
      qx[l] = p[i].x, qy[l] = p[i].y, qz[l] = p[i].z;
      qnx[l] = n[i].x, qny[l] = n[i].y, qnz[l] = n[i].z;
    }
    const FW px = FW::Load(qx), py = FW::Load(qy), pz = FW::Load(qz);
    const FW nx = FW::Load(qnx), ny = FW::Load(qny), nz = FW::Load(qnz);
    const FW fMinDot(minDot), fSlope(slope);
    uint32_t exact = 0, exactAt[kWidth];
    begin();
    for (uint32_t j = 0; j < k; ++j) {
      const ShepardTerm<FW> t =
          ShepardWeight(FW(sh.x[j]) - px, FW(sh.y[j]) - py, FW(sh.z[j]) - pz, FW(sh.radius[j]),
                        FW(sh.nx[j]), FW(sh.ny[j]), FW(sh.nz[j]), nx, ny, nz, fMinDot, fSlope);
      for (uint32_t e = t.exact.Bits() & ~exact; e; e &= e - 1) exactAt[std::countr_zero(e)] = j;
      exact |= t.exact.Bits();
      add(j, t.weight);
    }
    end(l0, used, exact, exactAt);
  }
}
}  // namespace
#endif

template <class Single, class Group>
void PointSet::ForEachGroup(std::span<const Vec3> p, const GridValues* v, Single&& single,
                            Group&& group) const {
  const size_t count = p.size();
#if defined(LCGI_LANES16)
  SharedCandidates sh;
  const Entries& E = entries_;
  for (size_t base = 0; base < count; base += kBatch) {
    const size_t m = std::min(kBatch, count - base);
    int64_t cell[kBatch];
    for (size_t i = 0; i < m; ++i) cell[i] = CellAt(p[base + i]);
    uint32_t todo = (1u << m) - 1;
    while (todo) {
      // The queries in the cell of the first one left, and their bounding box.
      const int64_t c = cell[std::countr_zero(todo)];
      uint32_t mask = 0;
      Bounds3 box;
      for (size_t i = 0; i < m; ++i)
        if ((todo >> i & 1) && cell[i] == c) mask |= 1u << i, box.Extend(p[base + i]);
      todo &= ~mask;
      uint32_t lane[kBatch];
      uint32_t numLanes = 0;
      for (uint32_t g = mask; g; g &= g - 1)
        lane[numLanes++] = static_cast<uint32_t>(base + std::countr_zero(g));
      const uint32_t begin = c >= 0 ? start_[c] : 0, size = c >= 0 ? start_[c + 1] - begin : 0;
      if (c < 0 || numLanes == 1 || size > kMaxShared) {
        for (uint32_t l = 0; l < numLanes; ++l) single(lane[l]);
        continue;
      }
      // The candidates whose ball meets the box (with a margin far above the rounding of the
      // queries' distances): every other one has weight 0 at every query of the group.
      uint32_t k = 0;
      const FW lx(box.lower.x), ly(box.lower.y), lz(box.lower.z);
      const FW ux(box.upper.x), uy(box.upper.y), uz(box.upper.z);
      for (uint32_t e = begin; e < begin + size; e += kWidth) {
        auto gap = [](FW lo, FW x, FW hi) { return lanes::Max(lanes::Max(lo - x, x - hi), 0.0f); };
        const FW dx = gap(lx, FW::Load(&E.x[e]), ux), dy = gap(ly, FW::Load(&E.y[e]), uy);
        const FW dz = gap(lz, FW::Load(&E.z[e]), uz), r = FW::Load(&E.radius[e]);
        uint32_t meets = (dx * dx + dy * dy + dz * dz < r * r * FW(1.0001f)).Bits();
        if (begin + size - e < kWidth) meets &= (1u << (begin + size - e)) - 1;
        for (; meets; meets &= meets - 1) sh.entry[k++] = e + std::countr_zero(meets);
      }
      for (uint32_t j = 0; j < k; ++j) {
        const uint32_t e = sh.entry[j];
        sh.x[j] = E.x[e], sh.y[j] = E.y[e], sh.z[j] = E.z[e], sh.radius[j] = E.radius[e];
        sh.nx[j] = E.nx[e], sh.ny[j] = E.ny[e], sh.nz[j] = E.nz[e], sh.record[j] = E.record[e];
        if (v) sh.r[j] = v->r[e], sh.g[j] = v->g[e], sh.b[j] = v->b[e];
      }
      group(sh, k, lane, numLanes);
    }
  }
#else
  (void)v, (void)group;
  for (size_t i = 0; i < count; ++i) single(static_cast<uint32_t>(i));
#endif
}

void PointSet::InterpolateBatch(std::span<const Vec3> p, std::span<const Vec3> n,
                                const GridValues& v, std::span<Rgb> out) const {
  const size_t count = std::min({p.size(), n.size(), out.size()});
#if defined(LCGI_LANES16)
  if (v.layout == this && v.r.size() == entries_.record.size() + kPad && !entries_.record.empty() &&
      options_.normalExponent == 2) {
    ForEachGroup(
        p.first(count), &v, [&](uint32_t i) { out[i] = Interpolate(p[i], n[i], v); },
        [&](const SharedCandidates& sh, uint32_t k, const uint32_t* lane, uint32_t numLanes) {
          // The sums of the queries' weights and weighted values; a query's first candidate at
          // the query itself gives its value exactly. (Candidates in the lanes instead,
          // Interpolate's way, took 50% longer: a group shares about 17, which fill three 8-wide
          // vectors to 70%, and each query needs its sums added across the lanes.)
          FW sw, sr, sg, sb;
          WeighShared(
              sh, k, p, n, lane, numLanes, options_.minNormalDot, options_.planeSlope,
              [&] { sw = sr = sg = sb = FW(0.0f); },
              [&](uint32_t j, FW w) {
                sw = sw + w;
                sr = sr + w * FW(sh.r[j]), sg = sg + w * FW(sh.g[j]), sb = sb + w * FW(sh.b[j]);
              },
              [&](uint32_t l0, uint32_t used, uint32_t exact, const uint32_t* exactAt) {
                alignas(64) float weight[kWidth], red[kWidth], green[kWidth], blue[kWidth];
                sw.Store(weight), sr.Store(red), sg.Store(green), sb.Store(blue);
                for (uint32_t l = 0; l < used; ++l) {
                  const size_t i = lane[l0 + l];
                  out[i] = Resolve(exact >> l & 1 ? sh.record[exactAt[l]] : ~0u, weight[l],
                                   Rgb(red[l], green[l], blue[l]), p[i], n[i], v.values);
                }
              });
        });
    return;
  }
#endif
  for (size_t i = 0; i < count; ++i) out[i] = Interpolate(p[i], n[i], v);
}

void PointSet::InterpolationWeightsBatch(std::span<const Vec3> p, std::span<const Vec3> n,
                                         std::vector<uint32_t>& index, std::vector<float>& weight,
                                         std::vector<uint32_t>& ends) const {
  const size_t count = std::min(p.size(), n.size());
#if defined(LCGI_LANES16)
  if (!entries_.record.empty() && options_.normalExponent == 2) {
    // Each query's pairs, gathered group by group, then appended in the queries' order.
    std::vector<uint32_t> qIndex[kBatch];
    std::vector<float> qWeight[kBatch];
    std::vector<float> column;  // per shared candidate, the weights of a block of lanes
    for (size_t base = 0; base < count; base += kBatch) {
      const size_t m = std::min(kBatch, count - base);
      const std::span<const Vec3> cp = p.subspan(base, m), cn = n.subspan(base, m);
      for (size_t i = 0; i < m; ++i) qIndex[i].clear(), qWeight[i].clear();
      ForEachGroup(
          cp, nullptr,
          [&](uint32_t i) { InterpolationWeights(cp[i], cn[i], qIndex[i], qWeight[i]); },
          [&](const SharedCandidates& sh, uint32_t k, const uint32_t* lane, uint32_t numLanes) {
            column.resize(size_t{k} * kWidth);
            WeighShared(
                sh, k, cp, cn, lane, numLanes, options_.minNormalDot, options_.planeSlope, [] {},
                [&](uint32_t j, FW w) { w.Store(&column[size_t{j} * kWidth]); },
                [&](uint32_t l0, uint32_t used, uint32_t exact, const uint32_t* exactAt) {
                  for (uint32_t l = 0; l < used; ++l) {
                    const uint32_t i = lane[l0 + l];
                    if (exact >> l & 1) {  // at a point itself: its value, exactly
                      qIndex[i].push_back(buildIndex_[sh.record[exactAt[l]]]);
                      qWeight[i].push_back(1);
                      continue;
                    }
                    float sumW = 0;
                    for (uint32_t j = 0; j < k; ++j)
                      if (const float w = column[size_t{j} * kWidth + l]; w > 0) {
                        qIndex[i].push_back(buildIndex_[sh.record[j]]);
                        qWeight[i].push_back(w);
                        sumW += w;
                      }
                    if (sumW > 0) {
                      for (float& w : qWeight[i]) w /= sumW;
                    } else if (const int j = FallbackPoint(cp[i], cn[i]); j >= 0) {
                      qIndex[i].assign(1, static_cast<uint32_t>(j)), qWeight[i].assign(1, 1.0f);
                    }
                  }
                });
          });
      for (size_t i = 0; i < m; ++i) {
        index.insert(index.end(), qIndex[i].begin(), qIndex[i].end());
        weight.insert(weight.end(), qWeight[i].begin(), qWeight[i].end());
        ends.push_back(static_cast<uint32_t>(index.size()));
      }
    }
    return;
  }
#endif
  for (size_t i = 0; i < count; ++i) {
    InterpolationWeights(p[i], n[i], index, weight);
    ends.push_back(static_cast<uint32_t>(index.size()));
  }
}

Rgb PointSet::Resolve(uint32_t exactRecord, float weight, Rgb weighted, Vec3 p, Vec3 n,
                      std::span<const Rgb> values) const {
  auto valueOf = [&](uint32_t record) {
    const uint32_t j = buildIndex_[record];
    return j < values.size() ? values[j] : Rgb{};
  };
  if (exactRecord != ~0u) return valueOf(exactRecord);
  if (weight > 0) return weighted / weight;
  return Fallback(p, n, valueOf);
}

}  // namespace lcgi
