// The visibility calculator (thesis §3.5). The thesis traces the shadow rays in packets
// ("Packet Traversal"): the rays from one point to consecutive VPLs of the leaf order share their
// origin and have nearby ends, so 16 of them traverse the BVH together well.
#include "lcgi/precompute/visibility.h"

#include <tbb/parallel_for.h>

#include <atomic>
#include <chrono>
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

/// Row r with 16-ray packets; returns {rays, visible}.
std::pair<uint64_t, uint64_t> RowPackets(const RayTracer& tracer, const SurfacePoint& p,
                                         std::span<const Vpl> vpls, float eps, uint64_t* row) {
  alignas(64) RayHit16 packet;
  alignas(64) int32_t valid[16];
  uint64_t rays = 0, visible = 0;
  const auto cols = static_cast<uint32_t>(vpls.size());
  for (uint32_t c0 = 0; c0 < cols; c0 += 16) {
    const uint32_t n = std::min(16u, cols - c0);
    uint32_t active = 0;
    for (uint32_t k = 0; k < 16; ++k) {
      valid[k] = 0;
      if (k >= n) continue;
      const Vpl& v = vpls[c0 + k];
      if (!Facing(p.position, p.normal, v.position, v.normal)) continue;
      packet.Set(static_cast<int>(k), ShadowRay(p.position, p.normal, v.position, v.normal, eps));
      valid[k] = -1;
      ++active;
    }
    if (!active) continue;
    tracer.Occluded16(valid, packet);
    uint64_t bits = 0;
    for (uint32_t k = 0; k < n; ++k)
      if (valid[k] && packet.tfar[k] >= 0) bits |= uint64_t{1} << k;
    rays += active;
    visible += std::popcount(bits);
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
  tbb::parallel_for(tbb::blocked_range<uint32_t>(0, rows, grain), [&](const auto& range) {
    uint64_t localRays = 0, localVisible = 0;
    std::vector<Ray> buffer;
    for (uint32_t r = range.begin(); r < range.end(); ++r) {
      const auto [nr, nv] = options.method == VisibilityMethod::kPackets
                                ? RowPackets(tracer, points[r], vpls, eps, m.RowWords(r))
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
