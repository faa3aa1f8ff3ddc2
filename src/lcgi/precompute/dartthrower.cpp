// The dart thrower (thesis §3.3, §5.4). See dartthrower.h for the process.
//
// Determinism: every random number of dart g comes from its own PCG stream seeded with
// Mix64(seed, g), darts are generated in fixed batches in parallel and accepted sequentially in
// dart order, so the sets are the same for any thread count.
#include "lcgi/precompute/dartthrower.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "lcgi/util/rng.h"
#include "lcgi/util/sampling.h"

namespace lcgi {

namespace {

constexpr uint32_t kNone = 0xffffffffu;

/// A pair of uniform numbers, the second drawn first: the order GCC gave the two draws when
/// they were written as two calls in one argument list (an order C++ leaves unspecified), kept
/// so that caches made before stay what the same seed makes.
struct UniformPair {
  explicit UniformPair(Rng& rng) : u2(rng.NextFloat()), u1(rng.NextFloat()) {}
  float u2, u1;
};

/// A direction of emission of light l, distributed like its intensity.
Vec3 SampleEmission(const Light& l, Rng& rng) {
  if (l.type == LightType::kPoint) {
    const UniformPair u(rng);
    return UniformSphere(u.u1, u.u2);
  }
  const Frame f = Frame::FromZ(Normalize(l.direction));
  for (int tries = 0; tries < 32; ++tries) {
    const UniformPair u(rng);
    const Vec3 d = CosineHemisphere(u.u1, u.u2);
    if (d.z >= l.cosCutoff) return f.ToWorld(d);
  }
  return f.z;
}

/// Where a ray hit a surface, seen from the side the ray came from.
struct SurfaceHit {
  Vec3 position;  ///< on the triangle (from the barycentrics)
  Vec3 ng;        ///< unit geometric normal on the ray's side
  Vec3 n;         ///< unit shading normal on the ray's side
  uint32_t triangle = kNoHit;
  float u = 0, v = 0;  ///< barycentrics (Embree's)
};

bool TraceSurface(const RayTracer& tracer, Vec3 org, Vec3 dir, float tfar, SurfaceHit& out) {
  RayHit rh;
  rh.ray.org = org;
  rh.ray.dir = dir;
  rh.ray.tnear = 0;
  rh.ray.tfar = tfar;
  tracer.Intersect(rh);
  if (rh.hit.triangle == kNoHit) return false;
  const Scene& scene = tracer.scene();
  const uint32_t t = rh.hit.triangle;
  const Triangle& tri = scene.triangles[t];
  const float u = rh.hit.u, v = rh.hit.v;
  out.position = scene.positions[tri.v[0]] * (1 - u - v) + scene.positions[tri.v[1]] * u +
                 scene.positions[tri.v[2]] * v;
  Vec3 ng = scene.GeometricNormal(t);
  if (LengthSquared(ng) == 0) return false;  // degenerate triangle
  const float side = Dot(ng, dir) > 0 ? -1.0f : 1.0f;
  out.ng = ng * side;
  out.n = scene.ShadingNormal(t, u, v) * side;
  out.triangle = t;
  out.u = u, out.v = v;
  return true;
}

/// Uniform grid of cells hashed into an open-addressing table; each cell holds a linked list of
/// point indices (newest first). Cells are twice the largest search radius, so a query visits
/// at most 2 x 2 x 2 cells.
class PointGrid {
 public:
  explicit PointGrid(float cellSize) : inv_(1.0f / cellSize), table_(1024) {}

  void Insert(uint32_t index, Vec3 p) {
    if (next_.size() <= index) next_.resize(index + 1, kNone);
    if (2 * (used_ + 1) > table_.size()) Grow();
    Entry& e = Find(Cell(p.x), Cell(p.y), Cell(p.z), true);
    next_[index] = e.head;
    e.head = index;
  }

  /// Calls f(index) for the points in the cells overlapping the box p +- r; stops when f
  /// returns true, and returns whether it did.
  template <class F>
  bool AnyNear(Vec3 p, float r, F&& f) const {
    const int32_t x0 = Cell(p.x - r), x1 = Cell(p.x + r);
    const int32_t y0 = Cell(p.y - r), y1 = Cell(p.y + r);
    const int32_t z0 = Cell(p.z - r), z1 = Cell(p.z + r);
    for (int32_t z = z0; z <= z1; ++z)
      for (int32_t y = y0; y <= y1; ++y)
        for (int32_t x = x0; x <= x1; ++x) {
          const Entry* e = Lookup(x, y, z);
          if (!e) continue;
          for (uint32_t i = e->head; i != kNone; i = next_[i])
            if (f(i)) return true;
        }
    return false;
  }

 private:
  struct Entry {
    int32_t x = 0, y = 0, z = 0;
    uint32_t head = kNone;  ///< kNone: unused slot
  };

  int32_t Cell(float v) const {
    const float c = std::floor(v * inv_);
    return static_cast<int32_t>(std::clamp(c, -1e9f, 1e9f));
  }
  static uint64_t Hash(int32_t x, int32_t y, int32_t z) {
    return Mix64((uint64_t{static_cast<uint32_t>(x)} << 42) ^
                 (uint64_t{static_cast<uint32_t>(y)} << 21) ^ uint64_t{static_cast<uint32_t>(z)});
  }
  const Entry* Lookup(int32_t x, int32_t y, int32_t z) const {
    const size_t mask = table_.size() - 1;
    for (size_t s = Hash(x, y, z) & mask;; s = (s + 1) & mask) {
      const Entry& e = table_[s];
      if (e.head == kNone) return nullptr;
      if (e.x == x && e.y == y && e.z == z) return &e;
    }
  }
  Entry& Find(int32_t x, int32_t y, int32_t z, bool create) {
    const size_t mask = table_.size() - 1;
    for (size_t s = Hash(x, y, z) & mask;; s = (s + 1) & mask) {
      Entry& e = table_[s];
      if (e.head == kNone) {
        if (create) e.x = x, e.y = y, e.z = z, ++used_;
        return e;
      }
      if (e.x == x && e.y == y && e.z == z) return e;
    }
  }
  void Grow() {
    std::vector<Entry> old = std::move(table_);
    table_.assign(old.size() * 2, Entry{});
    used_ = 0;
    for (const Entry& e : old)
      if (e.head != kNone) Find(e.x, e.y, e.z, true).head = e.head;
  }

  float inv_;
  std::vector<Entry> table_;
  size_t used_ = 0;
  std::vector<uint32_t> next_;
};

/// One dart of a batch.
struct Candidate {
  SurfacePoint point;
  Vec3 ng;
  enum State : uint8_t { kMiss, kRejected, kCandidate } state = kMiss;
};

}  // namespace

double SurfaceArea(const Scene& scene) {
  double area = 0;
  for (uint32_t t = 0; t < scene.triangles.size(); ++t) area += scene.TriangleArea(t);
  return area;
}

std::vector<DartSource> MakeDartSources(const RayTracer& tracer, const DartSourceOptions& options,
                                        std::span<const Vec3> extraPositions) {
  const Scene& scene = tracer.scene();
  const float eps = RayEpsilon(scene);
  std::vector<DartSource> sources;
  std::vector<Vec3> origins;
  for (const Light& l : scene.lights) origins.push_back(l.position);
  for (Vec3 p : extraPositions) origins.push_back(p);
  if (origins.empty()) origins.push_back(scene.camera.position);
  for (Vec3 p : origins) sources.push_back({p, Vec3{}});

  // Particle k of light (or origin) i: emitted with the light's distribution (uniform for the
  // extra positions), then diffusely reflected on the side it arrived from.
  const uint32_t perOrigin = options.particlesPerLight;
  const int bounces = std::max(0, options.bounces);
  const size_t particles = size_t{perOrigin} * origins.size();
  std::vector<DartSource> vertices(particles * bounces);
  std::vector<uint8_t> valid(particles * bounces, 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, particles, 64), [&](const auto& range) {
    for (size_t k = range.begin(); k < range.end(); ++k) {
      Rng rng(Mix64(options.seed * 0x9e3779b97f4a7c15ull + k), 0x51ed27u);
      const size_t o = k / perOrigin;
      Vec3 org = origins[o];
      Vec3 dir;
      if (o < scene.lights.size()) {
        dir = SampleEmission(scene.lights[o], rng);
      } else {
        const UniformPair u(rng);
        dir = UniformSphere(u.u1, u.u2);
      }
      for (int b = 0; b < bounces; ++b) {
        SurfaceHit hit;
        if (!TraceSurface(tracer, org, dir, kInfinity, hit)) break;
        org = hit.position + hit.ng * eps;
        vertices[k * bounces + b] = {org, hit.ng};
        valid[k * bounces + b] = 1;
        const UniformPair u(rng);
        dir = Frame::FromZ(hit.ng).ToWorld(CosineHemisphere(u.u1, u.u2));
      }
    }
  });
  for (size_t i = 0; i < vertices.size(); ++i)
    if (valid[i]) sources.push_back(vertices[i]);
  return sources;
}

PoissonSet ThrowDarts(const RayTracer& tracer, std::span<const DartSource> sources,
                      float baseRadius, const DartOptions& options, const ProgressFn& progress) {
  PoissonSet result;
  result.baseRadius = baseRadius;
  if (sources.empty() || !(baseRadius > 0) || !std::isfinite(baseRadius)) return result;
  const Scene& scene = tracer.scene();
  const float eps = RayEpsilon(scene);
  const float minScale = std::clamp(options.minRadiusScale, 0.01f, 1.0f);
  const float aoLength = options.aoDistance * baseRadius;
  const int aoRays = std::clamp(options.aoRays, 0, 64);
  const float creaseCos = options.creaseCos;
  const uint32_t batchSize = std::max(1u, options.batchSize);
  const double expected = 0.7 * SurfaceArea(scene) / (double{baseRadius} * baseRadius);
  const uint64_t budget = options.maxDarts
                              ? options.maxDarts
                              : static_cast<uint64_t>(std::min(64.0 * expected + 50000.0, 4e9));
  const uint32_t maxFailures = std::max(1u, options.maxFailures);
  std::vector<SurfacePoint>& points = result.points;
  DartStats& stats = result.stats;
  PointGrid grid(2 * baseRadius);
  std::vector<Candidate> batch(batchSize);

  // An earlier point q blocks a candidate at p (normal n) when p lies in q's disc (|p - q| <
  // r_q, r_q its AO-dependent search radius) and their normals are within the crease angle
  // (thesis §5.4: points are made where "the differences in surface normals of existing
  // neighbouring samples are above a specified threshold, even though they are closer than the
  // minimum allowed range"). Using the existing points' radii means only the darts that can
  // still become points need ambient occlusion rays.
  auto blocked = [&](Vec3 p, Vec3 n, bool* closeOther) {
    return grid.AnyNear(p, baseRadius, [&](uint32_t i) {
      const SurfacePoint& q = points[i];
      if (LengthSquared(q.position - p) >= q.radius * q.radius) return false;
      if (Dot(q.normal, n) >= creaseCos) return true;
      if (closeOther) *closeOther = true;
      return false;
    });
  };

  uint32_t failRun = 0;
  double reported = 0;
  bool done = false;
  for (uint64_t first = 0; !done; first += batchSize) {
    if (first >= budget) {
      stats.budgetReached = true;
      break;
    }
    const uint32_t n = static_cast<uint32_t>(std::min<uint64_t>(batchSize, budget - first));
    // 1. Darts (parallel): a random source, a random direction into its hemisphere.
    tbb::parallel_for(tbb::blocked_range<uint32_t>(0, n, 256), [&](const auto& range) {
      for (uint32_t i = range.begin(); i < range.end(); ++i) {
        Rng rng(Mix64(options.seed ^ Mix64(first + i)), 0xda7u);
        const DartSource& s = sources[rng.NextBelow(static_cast<uint32_t>(sources.size()))];
        const float u1 = rng.NextFloat(), u2 = rng.NextFloat();
        const Vec3 dir = LengthSquared(s.normal) == 0
                             ? UniformSphere(u1, u2)
                             : Frame::FromZ(s.normal).ToWorld(UniformHemisphere(u1, u2));
        Candidate& c = batch[i];
        SurfaceHit hit;
        if (!TraceSurface(tracer, s.position, dir, kInfinity, hit)) {
          c.state = Candidate::kMiss;
          continue;
        }
        c.point.position = hit.position;
        c.point.normal = hit.n;
        c.point.albedo = scene.Albedo(hit.triangle, hit.u, hit.v);
        c.ng = hit.ng;
        c.state = Candidate::kCandidate;
      }
    });
    // 2. Pre-filter against the points of earlier batches (parallel, read-only): a blocked
    // candidate stays blocked. The others get their radius from the ambient occlusion (§3.3).
    tbb::parallel_for(tbb::blocked_range<uint32_t>(0, n, 64), [&](const auto& range) {
      std::array<Ray, 64> rays;
      for (uint32_t i = range.begin(); i < range.end(); ++i) {
        Candidate& c = batch[i];
        if (c.state != Candidate::kCandidate) continue;
        if (blocked(c.point.position, c.point.normal, nullptr)) {
          c.state = Candidate::kRejected;
          continue;
        }
        float occluded = 0;
        if (aoRays > 0) {
          Rng rng(Mix64(options.seed ^ Mix64(first + i)), 0xa0u);
          const Frame f = Frame::FromZ(c.ng);
          const Vec3 org = c.point.position + c.ng * eps;
          for (int k = 0; k < aoRays; ++k) {
            // Stratified in the radial coordinate of the cosine-weighted disc.
            const float u1 = (static_cast<float>(k) + rng.NextFloat()) / static_cast<float>(aoRays);
            Ray& r = rays[k];
            r = Ray{};
            r.org = org;
            r.dir = f.ToWorld(CosineHemisphere(u1, rng.NextFloat()));
            r.tnear = 0;
            r.tfar = aoLength;
          }
          tracer.OccludedStream(std::span<Ray>(rays.data(), aoRays));
          int hits = 0;
          for (int k = 0; k < aoRays; ++k) hits += rays[k].tfar < 0;
          occluded = static_cast<float>(hits) / static_cast<float>(aoRays);
        }
        c.point.radius = baseRadius * (1 - (1 - minScale) * occluded);
      }
    });
    // 3. Acceptance, sequential in dart order.
    for (uint32_t i = 0; i < n; ++i) {
      Candidate& c = batch[i];
      ++stats.darts;
      if (c.state == Candidate::kMiss) ++stats.misses;
      if (c.state == Candidate::kCandidate) ++stats.aoCandidates;
      bool closeOther = false;
      if (c.state == Candidate::kCandidate &&
          !blocked(c.point.position, c.point.normal, &closeOther)) {
        const auto index = static_cast<uint32_t>(points.size());
        points.push_back(c.point);
        grid.Insert(index, c.point.position);
        stats.byNormalRule += closeOther;
        failRun = 0;
      } else if (++failRun >= maxFailures) {
        done = true;
        break;
      }
    }
    if (progress) {
      const double f = std::max(static_cast<double>(failRun) / maxFailures,
                                static_cast<double>(first + n) / static_cast<double>(budget));
      reported = std::max(reported, std::min(f, 1.0));
      progress("darts", reported);
    }
  }
  return result;
}

PoissonSet ThrowDartsForCount(const RayTracer& tracer, std::span<const DartSource> sources,
                              uint32_t targetCount, const DartOptions& options,
                              const ProgressFn& progress) {
  const double area = SurfaceArea(tracer.scene());
  const double target = std::max(1u, targetCount);
  // Random sequential adsorption of discs of diameter r jams at a covered fraction of about
  // 0.547, i.e. 0.547 A / (pi r^2 / 4) = 0.70 A / r^2 points. Parts of the area may be
  // unreachable (the underside of a floor slab, the inside of solids), so for larger targets a
  // pilot run for an eighth of the count (an eighth of the cost) calibrates the first guess.
  double radius = std::sqrt(0.7 * area / target);
  if (!(radius > 0) || !std::isfinite(radius)) return {};
  double prevRadius = 0, prevCount = 0;
  // count ~ radius^-slope: slope 2 on surfaces, then measured from the last two runs.
  auto step = [&](double r, double count) {
    double slope = 2;
    if (prevCount > 0 && prevRadius != r && prevCount != count)
      slope = std::clamp(-std::log(count / prevCount) / std::log(r / prevRadius), 1.0, 4.0);
    prevRadius = r;
    prevCount = count;
    return r * std::pow(count / target, 1.0 / slope);
  };
  if (target >= 2000) {
    const double pilotRadius = radius * std::sqrt(8.0);
    const PoissonSet pilot =
        ThrowDarts(tracer, sources, static_cast<float>(pilotRadius), options, progress);
    if (!pilot.points.empty()) radius = step(pilotRadius, static_cast<double>(pilot.points.size()));
  }
  PoissonSet best;
  bool haveBest = false;
  const int iterations = std::max(1, options.maxIterations);
  int runs = 0;
  for (int it = 0; it < iterations; ++it) {
    PoissonSet set = ThrowDarts(tracer, sources, static_cast<float>(radius), options, progress);
    const double count = static_cast<double>(set.points.size());
    const auto err = [&](const PoissonSet& s) {
      return std::abs(static_cast<double>(s.points.size()) - target);
    };
    if (!haveBest || err(set) < err(best)) best = std::move(set), haveBest = true;
    runs = it + 1;
    if (std::abs(count - target) <= options.countTolerance * target) break;
    radius = count == 0 ? radius * 0.25 : step(radius, count);
  }
  best.stats.iterations = runs;
  return best;
}

}  // namespace lcgi
