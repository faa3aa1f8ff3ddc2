// The visibility calculator (thesis §3.5). The thesis traces the shadow rays in packets
// ("Packet Traversal"): the rays from one point to consecutive VPLs of the leaf order share their
// origin and have nearby ends, so 16 of them traverse the BVH together well. They do in coarse
// geometry (walls, boxes), where a packet traces about twice as fast as the same rays in Embree's
// ray stream; near finely tessellated meshes the rays of a packet part deep in the BVH and the
// stream wins (by 1.2-1.6x on the dragon and the Buddha). kAdaptive picks per 16-VPL chunk from
// the geometry alone (FineCells), so the work is the same in every run.
#include "lcgi/precompute/visibility.h"

#include <tbb/parallel_for.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <mutex>
#include <vector>

#include "lcgi/precompute/finecells.h"

namespace lcgi {

namespace {

/// Progress of a parallel loop, reported at most every 0.1 s and never concurrently.
class ProgressReporter {
 public:
  ProgressReporter(const ProgressFn& fn, uint64_t total) : fn_(fn), total_(total) {}
  void Add(uint64_t n) {
    const uint64_t done = done_.fetch_add(n, std::memory_order_relaxed) + n;
    if (!fn_) return;
    std::unique_lock lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock()) return;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_ < std::chrono::milliseconds(100) && done < total_) return;
    last_ = now;
    fn_("visibility", total_ ? static_cast<double>(done) / static_cast<double>(total_) : 1.0);
  }

 private:
  const ProgressFn& fn_;
  uint64_t total_;
  std::atomic<uint64_t> done_{0};
  std::mutex mutex_;
  std::chrono::steady_clock::time_point last_{};
};

/// The VPLs in structure-of-arrays form, padded to whole packets of 16 with VPLs that face
/// nothing (zero normal).
struct VplArrays {
  std::vector<float> x, y, z;     ///< positions
  std::vector<float> nx, ny, nz;  ///< normals
  std::vector<float> ex, ey, ez;  ///< shadow ray ends: position + eps normal
  std::vector<Bounds3> ends;      ///< per chunk of 16: bounds of its (real) VPLs' ray ends
  explicit VplArrays(std::span<const Vpl> vpls, float eps) {
    const size_t n = (vpls.size() + 15) / 16 * 16;
    for (auto* a : {&x, &y, &z, &nx, &ny, &nz, &ex, &ey, &ez}) a->assign(n, 0.0f);
    ends.assign(n / 16, Bounds3{});
    for (size_t i = 0; i < vpls.size(); ++i) {
      const Vpl& v = vpls[i];
      const Vec3 e = v.position + v.normal * eps;  // as in ShadowRay
      x[i] = v.position.x, y[i] = v.position.y, z[i] = v.position.z;
      nx[i] = v.normal.x, ny[i] = v.normal.y, nz[i] = v.normal.z;
      ex[i] = e.x, ey[i] = e.y, ez[i] = e.z;
      ends[i / 16].Extend(e);
    }
  }
};

/// The 16 shadow rays from point p to VPLs c0..c0+15 in structure-of-arrays form: Facing()
/// and ShadowRay() written for 16 lanes, operation for operation (the same results), so the
/// compiler vectorises them.
struct Lanes {
  alignas(64) float dirX[16], dirY[16], dirZ[16], tfar[16];
  alignas(64) int32_t valid[16];  ///< -1: facing (trace it), 0: not
};

/// Fills lanes; returns whether any lane faces. The arrays are read through local pointers so
/// that the compiler knows the stores to lanes leave them alone and vectorises the loop.
inline bool BuildLanes(Vec3 x, Vec3 n, Vec3 o, const VplArrays& v, uint32_t c0, Lanes& l) {
  constexpr float m2 = kMinFacingCos * kMinFacingCos;
  const float *vx = v.x.data() + c0, *vy = v.y.data() + c0, *vz = v.z.data() + c0;
  const float *vnx = v.nx.data() + c0, *vny = v.ny.data() + c0, *vnz = v.nz.data() + c0;
  const float *vex = v.ex.data() + c0, *vey = v.ey.data() + c0, *vez = v.ez.data() + c0;
  int32_t active = 0;
  for (uint32_t k = 0; k < 16; ++k) {
    const float dx = vx[k] - x.x, dy = vy[k] - x.y, dz = vz[k] - x.z;
    const float cx = n.x * dx + n.y * dy + n.z * dz;
    const float cy = -(vnx[k] * dx + vny[k] * dy + vnz[k] * dz);
    const float l2 = m2 * (dx * dx + dy * dy + dz * dz);
    const bool facing = (cx > 0) & (cy > 0) & (cx * cx > l2) & (cy * cy > l2);
    const float rx = vex[k] - o.x, ry = vey[k] - o.y, rz = vez[k] - o.z;
    const float len = std::sqrt(rx * rx + ry * ry + rz * rz);
    const float inv = 1.0f / len;
    const bool ok = len > 0;
    l.dirX[k] = ok ? rx * inv : 0.0f;
    l.dirY[k] = ok ? ry * inv : 0.0f;
    l.dirZ[k] = ok ? rz * inv : 1.0f;
    l.tfar[k] = len;
    l.valid[k] = facing ? -1 : 0;
    active |= l.valid[k];
  }
  return active != 0;
}

/// Sets the row bits of the rays of buffer[0, count) that reached their VPL (ray id = column);
/// returns how many did.
uint64_t TraceStream(const RayTracer& tracer, std::vector<Ray>& buffer, size_t count,
                     uint64_t* row) {
  tracer.OccludedStream(std::span(buffer.data(), count));
  uint64_t visible = 0;
  for (size_t i = 0; i < count; ++i)
    if (buffer[i].tfar >= 0)
      row[buffer[i].id >> 6] |= uint64_t{1} << (buffer[i].id & 63), ++visible;
  return visible;
}

/// Appends the facing rays of lanes (columns c0 + k) to buffer at count (branchless).
void Compact(const Lanes& lanes, Vec3 o, uint32_t c0, std::vector<Ray>& buffer, size_t& count) {
  Ray r;
  r.org = o;
  r.tnear = 0;
  for (uint32_t k = 0; k < 16; ++k) {
    r.dir = {lanes.dirX[k], lanes.dirY[k], lanes.dirZ[k]};
    r.tfar = lanes.tfar[k];
    r.id = c0 + k;
    buffer[count] = r;
    count += static_cast<size_t>(lanes.valid[k] & 1);
  }
}

/// Whether the rays from o to the ray ends inside box e may pass near fine geometry: the box
/// around o and e first; when it touches a fine cell, the bundle's kPieces pieces one by one
/// (piece i: the rays' stretch from i / kPieces to (i + 1) / kPieces of the way, in its box),
/// which follow the narrow cone of the rays better than one box. Measured with a throwaway
/// program (16-ray packets against the stream on the same chunks' rays): 4 pieces classify
/// 29% (colourful) and 28% (Buddha) more rays as away from fine geometry than one box, traced
/// as packets at the same 0.5x of the stream's time; 8 pieces add 4-6% more.
constexpr int kPieces = 4;
bool NearFine(const FineCells& fine, Vec3 o, const Bounds3& e) {
  if (!fine.Touches(Min(o, e.lower), Max(o, e.upper))) return false;
  const Vec3 dl = e.lower - o, du = e.upper - o;
  for (int i = kPieces - 1; i >= 0; --i) {  // from the VPLs' end, where fine meshes hold VPLs
    const float a = static_cast<float>(i) / kPieces, b = static_cast<float>(i + 1) / kPieces;
    if (fine.Touches(Min(o + dl * a, o + dl * b), Max(o + du * a, o + du * b))) return true;
  }
  return false;
}

/// What one row's tracing did.
struct RowCounts {
  uint64_t rays = 0;        ///< shadow rays traced
  uint64_t visible = 0;     ///< of them, those that reached their VPL
  uint64_t packetRays = 0;  ///< of them, those traced in 16-ray packets
};

/// Row of point p, adaptive: a chunk of 16 VPLs is traced as one 16-ray packet when at least
/// packetLanes of its lanes face p and its rays stay away from fine cells (NearFine); the
/// row's other facing rays go into one compacted ray stream.
RowCounts RowAdaptive(const RayTracer& tracer, const SurfacePoint& p, const VplArrays& v,
                      uint32_t cols, float eps, const FineCells& fine, int packetLanes,
                      uint64_t* row, std::vector<Ray>& buffer) {
  buffer.resize(cols + 16);
  size_t streamed = 0;
  alignas(64) RayHit16 packet;
  Lanes lanes;
  for (int k = 0; k < 16; ++k) packet.Set(k, Ray{});
  const Vec3 x = p.position, n = p.normal;
  const Vec3 o = x + n * eps;
  for (int k = 0; k < 16; ++k) packet.orgX[k] = o.x, packet.orgY[k] = o.y, packet.orgZ[k] = o.z;
  RowCounts counts;
  for (uint32_t c0 = 0; c0 < cols; c0 += 16) {
    if (!BuildLanes(x, n, o, v, c0, lanes)) continue;
    int facing = 0;
    for (int k = 0; k < 16; ++k) facing += lanes.valid[k] & 1;
    if (facing < packetLanes || NearFine(fine, o, v.ends[c0 / 16])) {
      Compact(lanes, o, c0, buffer, streamed);
      continue;
    }
    for (int k = 0; k < 16; ++k) {
      packet.dirX[k] = lanes.dirX[k], packet.dirY[k] = lanes.dirY[k];
      packet.dirZ[k] = lanes.dirZ[k], packet.tfar[k] = lanes.tfar[k];
    }
    tracer.Occluded16(lanes.valid, packet);
    uint64_t bits = 0;
    for (uint32_t k = 0; k < 16; ++k)
      bits |= uint64_t{lanes.valid[k] != 0 && packet.tfar[k] >= 0} << k;
    counts.packetRays += static_cast<uint64_t>(facing);
    counts.visible += static_cast<uint64_t>(std::popcount(bits));
    row[c0 >> 6] |= bits << (c0 & 63);
  }
  if (streamed > 0) counts.visible += TraceStream(tracer, buffer, streamed, row);
  counts.rays = counts.packetRays + streamed;
  return counts;
}

/// Row of point p with one ray stream (the facing rays, compacted).
RowCounts RowStream(const RayTracer& tracer, const SurfacePoint& p, const VplArrays& v,
                    uint32_t cols, float eps, uint64_t* row, std::vector<Ray>& buffer) {
  buffer.resize(cols + 16);
  Lanes lanes;
  const Vec3 x = p.position, n = p.normal;
  const Vec3 o = x + n * eps;
  size_t count = 0;
  for (uint32_t c0 = 0; c0 < cols; c0 += 16)
    if (BuildLanes(x, n, o, v, c0, lanes)) Compact(lanes, o, c0, buffer, count);
  return {count, TraceStream(tracer, buffer, count, row), 0};
}

}  // namespace

BitMatrix ComputeVisibility(const RayTracer& tracer, std::span<const SurfacePoint> points,
                            std::span<const Vpl> vpls, const VisibilityOptions& options,
                            const ProgressFn& progress, VisibilityStats* stats) {
  const auto start = std::chrono::steady_clock::now();
  const auto rows = static_cast<uint32_t>(points.size());
  BitMatrix m(rows, static_cast<uint32_t>(vpls.size()));
  const float eps = RayEpsilon(tracer.scene());
  std::atomic<uint64_t> rays{0}, visible{0}, packetRays{0};
  ProgressReporter reporter(progress, rows);
  const uint32_t grain = std::max(1u, options.rowsPerTask);
  const VplArrays arrays(vpls, eps);
  const auto cols = static_cast<uint32_t>(vpls.size());
  const bool adaptive = options.method == VisibilityMethod::kAdaptive;
  const FineCells fine = adaptive ? FineCells(tracer.scene(), options.fineCells) : FineCells();
  const int packetLanes = static_cast<int>(std::clamp(options.packetLanes, 1u, 16u));
  tbb::parallel_for(tbb::blocked_range<uint32_t>(0, rows, grain), [&](const auto& range) {
    RowCounts local;
    std::vector<Ray> buffer;
    for (uint32_t r = range.begin(); r < range.end(); ++r) {
      uint64_t* row = m.words().data() + size_t{r} * m.stride();
      const RowCounts c = adaptive ? RowAdaptive(tracer, points[r], arrays, cols, eps, fine,
                                                 packetLanes, row, buffer)
                                   : RowStream(tracer, points[r], arrays, cols, eps, row, buffer);
      local.rays += c.rays, local.visible += c.visible, local.packetRays += c.packetRays;
    }
    rays += local.rays;
    visible += local.visible;
    packetRays += local.packetRays;
    reporter.Add(range.size());
  });
  if (stats) {
    stats->pairs = uint64_t{rows} * vpls.size();
    stats->rays = rays;
    stats->visible = visible;
    stats->packetRays = packetRays;
    stats->seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return m;
}

BitMatrix PermuteColumns(const BitMatrix& m, std::span<const uint32_t> order) {
  BitMatrix out(m.rows(), m.cols());
  const uint32_t cols = std::min<uint32_t>(m.cols(), static_cast<uint32_t>(order.size()));
  tbb::parallel_for(tbb::blocked_range<uint32_t>(0, m.rows(), 64), [&](const auto& range) {
    for (uint32_t r = range.begin(); r < range.end(); ++r) {
      const BitRow in(m.words().data() + size_t{r} * m.stride(), m.cols());
      uint64_t* words = out.words().data() + size_t{r} * out.stride();
      for (uint32_t c = 0; c < cols; ++c)
        if (in.Test(order[c])) words[c >> 6] |= uint64_t{1} << (c & 63);
    }
  });
  return out;
}

}  // namespace lcgi
