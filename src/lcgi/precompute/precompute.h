// The whole pre-process (thesis Figure 3.2(a)): dart thrower -> point set and VPL set, light tree
// builder -> the sphere and box trees, visibility calculator -> one bit per point-VPL pair.
#pragma once

#include <cstdint>
#include <vector>

#include "lcgi/precompute/dartthrower.h"
#include "lcgi/precompute/lighttree.h"
#include "lcgi/precompute/progress.h"
#include "lcgi/precompute/visibility.h"
#include "lcgi/rt/raytracer.h"
#include "lcgi/util/bits.h"

namespace lcgi {

/// The most points and VPLs a pre-process makes (a spacing that would give more is refused).
inline constexpr uint32_t kMaxPoints = 50000000;
inline constexpr uint32_t kMaxVpls = 10000000;

/// Everything the pre-process depends on besides the scene geometry.
struct PrecomputeOptions {
  uint32_t points = 20000;       ///< target point count, used when pointSpacing == 0
  uint32_t vpls = 2000;          ///< target VPL count, used when vplSpacing == 0
  float pointSpacing = 0;        ///< base Poisson-disc radius of the points, m; 0 = from points
  float vplSpacing = 0;          ///< base Poisson-disc radius of the VPLs, m; 0 = from vpls
  uint64_t seed = 1;             ///< every random choice derives from it
  DartSourceOptions sources;     ///< its seed is replaced by one derived from seed
  DartOptions darts;             ///< its seed is replaced by one derived from seed
  VisibilityOptions visibility;  ///< does not change the result
  /// Bytes the pre-process may use: a point and VPL count whose EstimatePrecomputeBytes exceeds
  /// it is refused (Error, after the darts, before the trees and the visibility are allocated).
  /// 0 = the memory available when the check runs (AvailableMemoryBytes); UINT64_MAX = no check.
  uint64_t memoryLimit = 0;
};

/// Estimated peak bytes of a pre-process (and of saving it) with this many points and VPLs:
/// the visibility matrix, up to twice its size again while it is compressed and serialised
/// into the cache payload, and the point set, the VPLs and the two light trees (each thrice:
/// built, stored and serialised). An estimate to fail fast, not an exact figure.
[[nodiscard]] uint64_t EstimatePrecomputeBytes(uint64_t points, uint64_t vpls);

/// The memory available to a new allocation now: MemAvailable of /proc/meminfo, else
/// sysconf(_SC_AVPHYS_PAGES) x page size; 0 when unknown.
[[nodiscard]] uint64_t AvailableMemoryBytes();

/// Throws Error in one line when EstimatePrecomputeBytes(points, vpls) exceeds `limit` bytes
/// (0 = AvailableMemoryBytes(), when that is known), suggesting fewer points or VPLs.
void CheckPrecomputeMemory(uint64_t points, uint64_t vpls, uint64_t limit = 0);

/// The parameters a pre-process was made with, as stored in the cache file.
struct PrecomputeParameters {
  // As requested (these make the parameter hash).
  uint32_t requestedPoints = 0;
  uint32_t requestedVpls = 0;
  float requestedPointSpacing = 0;  ///< m; 0 = from the count
  float requestedVplSpacing = 0;    ///< m; 0 = from the count
  uint64_t seed = 0;
  uint32_t particlesPerLight = 0;
  int32_t bounces = 0;
  int32_t aoRays = 0;
  float aoDistance = 0;
  float minRadiusScale = 0;
  float creaseCos = 0;
  uint32_t maxFailures = 0;
  uint64_t maxDarts = 0;
  uint32_t batchSize = 0;
  float countTolerance = 0;
  int32_t maxIterations = 0;
  // As found.
  float pointSpacing = 0;  ///< base radius the points were made with, m
  float vplSpacing = 0;    ///< base radius the VPLs were made with, m

  /// The requested parameters of options.
  [[nodiscard]] static PrecomputeParameters From(const PrecomputeOptions& options);
  /// 64-bit hash of the requested parameters (not of the found spacings): two runs with the
  /// same options have the same hash.
  [[nodiscard]] uint64_t Hash() const;
  bool operator==(const PrecomputeParameters&) const = default;
};

/// Timings and counts of a run (not stored in the cache).
struct PrecomputeStats {
  double sourceSeconds = 0, pointSeconds = 0, vplSeconds = 0, treeSeconds = 0;
  size_t sources = 0;
  DartStats pointDarts, vplDarts;
  VisibilityStats visibility;
};

/// The result of the pre-process.
struct Precomputed {
  uint64_t sceneHash = 0;  ///< Scene::GeometryHash() of the scene it was made for
  PrecomputeParameters parameters;
  /// The point set (irradiance cache points), in Morton order of their positions.
  std::vector<SurfacePoint> points;
  /// The VPLs, numbered in the sphere tree's leaf order.
  std::vector<Vpl> vpls;
  /// Built with TreeMetric::kSphere; its order is the identity (vpls are in its leaf order).
  LightTree sphereTree;
  /// Built with TreeMetric::kBox over vpls (sphere order): order[i] is the index in vpls of
  /// the box tree's leaf i.
  LightTree boxTree;
  /// rows = points, cols = vpls (sphere-tree leaf order).
  BitMatrix visibility;
  PrecomputeStats stats;
};

/// Runs the pre-process. Deterministic for options.seed, whatever the thread count. Throws
/// Error on options that cannot work (no count and no spacing, non-finite spacing).
[[nodiscard]] Precomputed Precompute(const Scene& scene, const RayTracer& tracer,
                                     const PrecomputeOptions& options,
                                     const ProgressFn& progress = {});

/// The box variant's view: VPLs and visibility columns permuted to the box tree's leaf order.
struct BoxView {
  std::vector<Vpl> vpls;  ///< vpls[i] = Precomputed::vpls[boxTree.order[i]]
  BitMatrix visibility;   ///< rows = points, cols = vpls above
};
[[nodiscard]] BoxView MakeBoxView(const Precomputed& pre);

/// Puts points in Morton order of their positions (ties keep their order): neighbours in space
/// become neighbours in memory and in the visibility rows.
void SortMorton(std::vector<SurfacePoint>& points);

}  // namespace lcgi
