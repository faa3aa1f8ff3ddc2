// The visibility calculator (thesis §3.5). The thesis traces the shadow rays in packets
// ("Packet Traversal"): the rays from one point to consecutive VPLs of the leaf order share their
// origin and have nearby ends, so 16 of them traverse the BVH together well.
#include "lcgi/precompute/visibility.h"

#include <tbb/parallel_for.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <vector>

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
  explicit VplArrays(std::span<const Vpl> vpls, float eps) {
    const size_t n = (vpls.size() + 15) / 16 * 16;
    for (auto* a : {&x, &y, &z, &nx, &ny, &nz, &ex, &ey, &ez}) a->assign(n, 0.0f);
    for (size_t i = 0; i < vpls.size(); ++i) {
      const Vpl& v = vpls[i];
      const Vec3 e = v.position + v.normal * eps;  // as in ShadowRay
      x[i] = v.position.x, y[i] = v.position.y, z[i] = v.position.z;
      nx[i] = v.normal.x, ny[i] = v.normal.y, nz[i] = v.normal.z;
      ex[i] = e.x, ey[i] = e.y, ez[i] = e.z;
    }
  }
};

/// Row of point p with 16-ray packets; returns {rays, visible}. The facing test and the rays
/// are Facing() and ShadowRay() written for 16 lanes, operation for operation (same results).
std::pair<uint64_t, uint64_t> RowPackets(const RayTracer& tracer, const SurfacePoint& p,
                                         const VplArrays& v, uint32_t cols, float eps,
                                         uint64_t* row) {
  alignas(64) RayHit16 packet;
  alignas(64) int32_t valid[16];
  for (int k = 0; k < 16; ++k) packet.Set(k, Ray{});
  const Vec3 x = p.position, n = p.normal;
  const Vec3 o = x + n * eps;
  constexpr float m2 = kMinFacingCos * kMinFacingCos;
  uint64_t rays = 0, visible = 0;
  for (uint32_t c0 = 0; c0 < cols; c0 += 16) {
    int32_t active = 0;
    for (uint32_t k = 0; k < 16; ++k) {
      const uint32_t c = c0 + k;
      const float dx = v.x[c] - x.x, dy = v.y[c] - x.y, dz = v.z[c] - x.z;
      const float cx = n.x * dx + n.y * dy + n.z * dz;
      const float cy = -(v.nx[c] * dx + v.ny[c] * dy + v.nz[c] * dz);
      const float l2 = m2 * (dx * dx + dy * dy + dz * dz);
      const bool facing = cx > 0 && cy > 0 && cx * cx > l2 && cy * cy > l2;
      const float rx = v.ex[c] - o.x, ry = v.ey[c] - o.y, rz = v.ez[c] - o.z;
      const float len = std::sqrt(rx * rx + ry * ry + rz * rz);
      const float inv = 1.0f / len;
      const bool ok = len > 0;
      packet.orgX[k] = o.x, packet.orgY[k] = o.y, packet.orgZ[k] = o.z;
      packet.dirX[k] = ok ? rx * inv : 0.0f;
      packet.dirY[k] = ok ? ry * inv : 0.0f;
      packet.dirZ[k] = ok ? rz * inv : 1.0f;
      packet.tfar[k] = len;
      valid[k] = facing ? -1 : 0;
      active |= valid[k];
    }
    if (!active) continue;
    tracer.Occluded16(valid, packet);
    uint64_t bits = 0;
    int traced = 0;
    for (uint32_t k = 0; k < 16; ++k) {
      traced += valid[k] != 0;
      bits |= uint64_t{valid[k] != 0 && packet.tfar[k] >= 0} << k;
    }
    rays += static_cast<uint64_t>(traced);
    visible += static_cast<uint64_t>(std::popcount(bits));
    row[c0 >> 6] |= bits << (c0 & 63);
  }
  return {rays, visible};
}

/// Row r with one ray stream.
std::pair<uint64_t, uint64_t> RowStream(const RayTracer& tracer, const SurfacePoint& p,
                                        std::span<const Vpl> vpls, float eps, uint64_t* row,
                                        std::vector<Ray>& buffer) {
  buffer.clear();
  for (uint32_t c = 0; c < vpls.size(); ++c) {
    const Vpl& v = vpls[c];
    if (!Facing(p.position, p.normal, v.position, v.normal)) continue;
    Ray r = ShadowRay(p.position, p.normal, v.position, v.normal, eps);
    r.id = c;
    buffer.push_back(r);
  }
  tracer.OccludedStream(buffer);
  uint64_t visible = 0;
  for (const Ray& r : buffer)
    if (r.tfar >= 0) row[r.id >> 6] |= uint64_t{1} << (r.id & 63), ++visible;
  return {buffer.size(), visible};
}

}  // namespace

BitMatrix ComputeVisibility(const RayTracer& tracer, std::span<const SurfacePoint> points,
                            std::span<const Vpl> vpls, const VisibilityOptions& options,
                            const ProgressFn& progress, VisibilityStats* stats) {
  const auto start = std::chrono::steady_clock::now();
  const auto rows = static_cast<uint32_t>(points.size());
  BitMatrix m(rows, static_cast<uint32_t>(vpls.size()));
  const float eps = RayEpsilon(tracer.scene());
  std::atomic<uint64_t> rays{0}, visible{0};
  ProgressReporter reporter(progress, rows);
  const uint32_t grain = std::max(1u, options.rowsPerTask);
  const VplArrays arrays(vpls, eps);
  const auto cols = static_cast<uint32_t>(vpls.size());
  tbb::parallel_for(tbb::blocked_range<uint32_t>(0, rows, grain), [&](const auto& range) {
    uint64_t localRays = 0, localVisible = 0;
    std::vector<Ray> buffer;
    for (uint32_t r = range.begin(); r < range.end(); ++r) {
      const auto [nr, nv] = options.method == VisibilityMethod::kPackets
                                ? RowPackets(tracer, points[r], arrays, cols, eps, m.RowWords(r))
                                : RowStream(tracer, points[r], vpls, eps, m.RowWords(r), buffer);
      localRays += nr;
      localVisible += nv;
    }
    rays += localRays;
    visible += localVisible;
    reporter.Add(range.size());
  });
  if (stats) {
    stats->pairs = uint64_t{rows} * vpls.size();
    stats->rays = rays;
    stats->visible = visible;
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
      const BitRow in = m.Row(r);
      uint64_t* words = out.RowWords(r);
      for (uint32_t c = 0; c < cols; ++c)
        if (in.Test(order[c])) words[c >> 6] |= uint64_t{1} << (c & 63);
    }
  });
  return out;
}

}  // namespace lcgi
