// The pre-process pipeline (thesis §3.2, Figure 3.2(a)).
#include "lcgi/precompute/precompute.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <numeric>
#include <string>

#include "lcgi/util/error.h"
#include "lcgi/util/rng.h"

namespace lcgi {

namespace {

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

/// Spreads the low 21 bits of v to every third bit.
uint64_t Spread3(uint64_t v) {
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffull;
  v = (v | v << 16) & 0x1f0000ff0000ffull;
  v = (v | v << 8) & 0x100f00f00f00f00full;
  v = (v | v << 4) & 0x10c30c30c30c30c3ull;
  v = (v | v << 2) & 0x1249249249249249ull;
  return v;
}

/// A progress callback that reports under another stage name.
ProgressFn Rename(const ProgressFn& progress, const char* stage) {
  if (!progress) return {};
  return [&progress, stage](std::string_view, double f) { progress(stage, f); };
}

}  // namespace

PrecomputeParameters PrecomputeParameters::From(const PrecomputeOptions& o) {
  PrecomputeParameters p;
  p.requestedPoints = o.points;
  p.requestedVpls = o.vpls;
  p.requestedPointSpacing = o.pointSpacing;
  p.requestedVplSpacing = o.vplSpacing;
  p.seed = o.seed;
  p.particlesPerLight = o.sources.particlesPerLight;
  p.bounces = o.sources.bounces;
  p.aoRays = o.darts.aoRays;
  p.aoDistance = o.darts.aoDistance;
  p.minRadiusScale = o.darts.minRadiusScale;
  p.creaseCos = o.darts.creaseCos;
  p.maxFailures = o.darts.maxFailures;
  p.maxDarts = o.darts.maxDarts;
  p.batchSize = o.darts.batchSize;
  p.countTolerance = o.darts.countTolerance;
  p.maxIterations = o.darts.maxIterations;
  return p;
}

uint64_t PrecomputeParameters::Hash() const {
  uint64_t h = 0x6c6367692d707265ull;  // "lcgi-pre"
  auto mix = [&h](uint64_t v) { h = Mix64(h ^ v); };
  auto bits = [](float f) {
    uint32_t u;
    std::memcpy(&u, &f, 4);
    return uint64_t{u};
  };
  mix(requestedPoints), mix(requestedVpls), mix(bits(requestedPointSpacing));
  mix(bits(requestedVplSpacing)), mix(seed), mix(particlesPerLight);
  mix(static_cast<uint32_t>(bounces)), mix(static_cast<uint32_t>(aoRays)), mix(bits(aoDistance));
  mix(bits(minRadiusScale)), mix(bits(creaseCos)), mix(maxFailures), mix(maxDarts);
  mix(batchSize), mix(bits(countTolerance)), mix(static_cast<uint32_t>(maxIterations));
  return h;
}

uint64_t EstimatePrecomputeBytes(uint64_t points, uint64_t vpls) {
  // In long double: absurd requests must not wrap around; saturate at 2^64 - 1.
  const long double matrix = static_cast<long double>(points) * ((vpls + 63) / 64) * 8;
  const long double sets = (static_cast<long double>(points) + vpls) * sizeof(SurfacePoint);
  const long double trees = 2.0L * (2.0L * vpls * sizeof(TreeNode) + 8.0L * vpls);
  const long double total = 3 * matrix + 3 * (sets + trees);
  return total >= 1.8e19L ? UINT64_MAX : static_cast<uint64_t>(total);
}

uint64_t AvailableMemoryBytes() {
  std::ifstream meminfo("/proc/meminfo");
  for (std::string key; meminfo >> key;) {
    uint64_t kib = 0;
    if (key == "MemAvailable:" && meminfo >> kib) return kib * 1024;
    meminfo.ignore(1 << 10, '\n');
  }
  const long pages = ::sysconf(_SC_AVPHYS_PAGES), size = ::sysconf(_SC_PAGESIZE);
  return pages > 0 && size > 0 ? static_cast<uint64_t>(pages) * static_cast<uint64_t>(size) : 0;
}

void CheckPrecomputeMemory(uint64_t points, uint64_t vpls, uint64_t limit) {
  const uint64_t need = EstimatePrecomputeBytes(points, vpls);
  const uint64_t available = limit ? limit : AvailableMemoryBytes();
  if (available == 0 || need <= available) return;
  const auto gib = [](uint64_t b) {
    char text[32];
    std::snprintf(text, sizeof(text), "%.3g GiB", static_cast<double>(b) / (1ull << 30));
    return std::string(text);
  };
  throw Error("precompute: " + std::to_string(points) + " points x " + std::to_string(vpls) +
              " VPLs need about " + gib(need) + " of memory, more than the " + gib(available) +
              " available; ask for fewer points or VPLs (--points, --vpls, or larger "
              "--point-spacing, --vpl-spacing)");
}

void SortMorton(std::vector<SurfacePoint>& points) {
  Bounds3 b;
  for (const SurfacePoint& p : points) b.Extend(p.position);
  if (b.Empty()) return;
  const Vec3 extent = Max(b.Extent(), Vec3(1e-20f));
  std::vector<std::pair<uint64_t, uint32_t>> keys(points.size());
  for (uint32_t i = 0; i < points.size(); ++i) {
    const Vec3 q = (points[i].position - b.lower) *
                   Vec3(2097151.0f / extent.x, 2097151.0f / extent.y, 2097151.0f / extent.z);
    auto c = [](float v) { return static_cast<uint64_t>(std::clamp(v, 0.0f, 2097151.0f)); };
    keys[i] = {Spread3(c(q.x)) | Spread3(c(q.y)) << 1 | Spread3(c(q.z)) << 2, i};
  }
  std::sort(keys.begin(), keys.end());
  std::vector<SurfacePoint> sorted(points.size());
  for (size_t i = 0; i < keys.size(); ++i) sorted[i] = points[keys[i].second];
  points = std::move(sorted);
}

Precomputed Precompute(const Scene& scene, const RayTracer& tracer,
                       const PrecomputeOptions& options, const ProgressFn& progress) {
  const auto checkSpacing = [](float s, const char* name) {
    if (!std::isfinite(s) || s < 0)
      throw Error(std::string("precompute: ") + name + " must be a finite length >= 0");
  };
  checkSpacing(options.pointSpacing, "point spacing");
  checkSpacing(options.vplSpacing, "VPL spacing");
  if (options.pointSpacing == 0 && options.points == 0)
    throw Error("precompute: give a point count or a point spacing");
  if (options.vplSpacing == 0 && options.vpls == 0)
    throw Error("precompute: give a VPL count or a VPL spacing");
  // A spacing gives about 0.7 A / s^2 points on A m^2 of surface (ThrowDarts): refused before
  // the darts when that is more than the most allowed (a tiny spacing would throw for ever).
  const double area = SurfaceArea(scene);
  const auto checkCount = [area](float s, uint32_t most, const char* name, const char* what) {
    const double expected = 0.7 * area / (double{s} * s);
    if (s > 0 && expected > most) {
      char text[256];
      std::snprintf(text, sizeof text,
                    "precompute: a %s of %g m gives about %.3g %s on the scene's %.3g m^2 of "
                    "surface, more than %u; use a larger spacing",
                    name, double{s}, expected, what, area, most);
      throw Error(text);
    }
  };
  checkCount(options.pointSpacing, kMaxPoints, "point spacing", "points");
  checkCount(options.vplSpacing, kMaxVpls, "VPL spacing", "VPLs");

  Precomputed pre;
  pre.sceneHash = scene.GeometryHash();
  pre.parameters = PrecomputeParameters::From(options);

  // 1. Dart sources and the two Poisson-disc sets (§3.3, §3.4).
  auto t0 = std::chrono::steady_clock::now();
  DartSourceOptions sourceOptions = options.sources;
  sourceOptions.seed = Mix64(options.seed ^ 0x5011ull);
  const std::vector<DartSource> sources = MakeDartSources(tracer, sourceOptions);
  pre.stats.sources = sources.size();
  pre.stats.sourceSeconds = Seconds(t0);

  auto throwSet = [&](uint32_t count, float spacing, uint64_t stream, const char* stage) {
    DartOptions darts = options.darts;
    darts.seed = Mix64(options.seed ^ stream);
    const ProgressFn p = Rename(progress, stage);
    return spacing > 0 ? ThrowDarts(tracer, sources, spacing, darts, p)
                       : ThrowDartsForCount(tracer, sources, count, darts, p);
  };
  t0 = std::chrono::steady_clock::now();
  PoissonSet pointSet = throwSet(options.points, options.pointSpacing, 0x9017ull, "points");
  pre.stats.pointSeconds = Seconds(t0);
  t0 = std::chrono::steady_clock::now();
  PoissonSet vplSet = throwSet(options.vpls, options.vplSpacing, 0x791ull, "vpls");
  pre.stats.vplSeconds = Seconds(t0);
  if (pointSet.points.empty() || vplSet.points.empty())
    throw Error(scene.name + ": the dart thrower found no surface reachable from the lights");
  // Before the light trees and the visibility matrix are allocated.
  if (options.memoryLimit != UINT64_MAX)
    CheckPrecomputeMemory(pointSet.points.size(), vplSet.points.size(), options.memoryLimit);
  pre.parameters.pointSpacing = pointSet.baseRadius;
  pre.parameters.vplSpacing = vplSet.baseRadius;
  pre.stats.pointDarts = pointSet.stats;
  pre.stats.vplDarts = vplSet.stats;
  pre.points = std::move(pointSet.points);
  SortMorton(pre.points);

  // 2. Light trees (§4.1.1, §4.2.3): the sphere tree fixes the VPL numbering; the box tree is
  // built over the renumbered VPLs.
  t0 = std::chrono::steady_clock::now();
  if (progress) progress("light trees", 0);
  pre.sphereTree = BuildLightTree(vplSet.points, TreeMetric::kSphere, Mix64(options.seed ^ 0x7ee));
  pre.vpls.resize(vplSet.points.size());
  for (size_t i = 0; i < pre.vpls.size(); ++i) pre.vpls[i] = vplSet.points[pre.sphereTree.order[i]];
  std::iota(pre.sphereTree.order.begin(), pre.sphereTree.order.end(), 0u);
  if (progress) progress("light trees", 0.5);
  pre.boxTree = BuildLightTree(pre.vpls, TreeMetric::kBox, Mix64(options.seed ^ 0xb0c));
  if (progress) progress("light trees", 1);
  pre.stats.treeSeconds = Seconds(t0);

  // 3. Visibility (§3.5), columns in the sphere tree's leaf order.
  pre.visibility = ComputeVisibility(tracer, pre.points, pre.vpls, options.visibility, progress,
                                     &pre.stats.visibility);
  return pre;
}

BoxView MakeBoxView(const Precomputed& pre) {
  BoxView view;
  view.vpls.resize(pre.boxTree.order.size());
  for (size_t i = 0; i < view.vpls.size(); ++i) view.vpls[i] = pre.vpls[pre.boxTree.order[i]];
  view.visibility = PermuteColumns(pre.visibility, pre.boxTree.order);
  return view;
}

}  // namespace lcgi
