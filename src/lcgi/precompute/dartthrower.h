// The dart thrower: Poisson-disc sets of surface points (the dense point set and the sparse VPL
// set) made by throwing darts from sources inside the scene (thesis §3.3, §3.4, §5.4).
//
// Dart sources are the vertices of a few diffuse bounces of particles shot from the scene's
// lights, so darts only reach surfaces a light path can reach: never the inside of a (watertight)
// solid nor the outside of a closed scene. A dart that hits a surface becomes a point when it
// lies in no earlier point's disc (thesis: "no other point exists within the search radius");
// each point's radius shrinks with the ambient occlusion at it (denser points near corners and
// contacts), and a neighbour whose normal differs beyond a threshold does not count (creases
// and both sides of thin walls get points). Using the existing points' radii, only the darts
// that can still become points need ambient occlusion rays.
#pragma once

#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "lcgi/precompute/progress.h"
#include "lcgi/precompute/surfacepoint.h"
#include "lcgi/rt/raytracer.h"

namespace lcgi {

/// A place darts are thrown from.
struct DartSource {
  Vec3 position;  ///< m; already offset off the surface for a source on a surface
  /// Unit normal of the surface side the source lies on (darts go into its hemisphere); zero for
  /// a source in free space (darts go in all directions).
  Vec3 normal;
};

/// How dart sources are made (thesis §3.3: "dart sources are created, whose positions are
/// determined by shooting particles from light sources").
struct DartSourceOptions {
  uint32_t particlesPerLight = 512;  ///< particles shot from each light
  int bounces = 4;                   ///< path vertices kept per particle (diffuse bounces)
  uint64_t seed = 1;
};

/// Makes the dart sources: each light's position plus the vertices of particle paths from it.
/// extraPositions (interior points in free space) are added as sources too; with no lights and
/// no extra positions the camera position is used. Deterministic for a seed.
[[nodiscard]] std::vector<DartSource> MakeDartSources(const RayTracer& tracer,
                                                      const DartSourceOptions& options,
                                                      std::span<const Vec3> extraPositions = {});

/// How darts become points.
struct DartOptions {
  uint64_t seed = 1;
  /// Ambient occlusion rays per accepted-candidate hit (stratified, cosine-weighted).
  int aoRays = 8;
  /// Length of the ambient occlusion rays as a multiple of the base radius.
  float aoDistance = 3.0f;
  /// Search radius at full occlusion as a fraction of the base radius; the radius falls
  /// linearly with the occluded fraction o of the AO rays: r = base (1 - (1 - minScale) o).
  float minRadiusScale = 0.35f;
  /// Normal rule: a neighbour only blocks a candidate when dot(n_candidate, n_neighbour) is at
  /// least this (cos 30 degrees): points on creases, on both sides of thin walls and on strongly
  /// curved surfaces are kept even when closer than the radius.
  float creaseCos = 0.8660254f;
  /// Stop after this many consecutive darts that did not make a point (misses included).
  uint32_t maxFailures = 20000;
  /// Stop after this many darts; 0 = automatic (64 per expected point + 50000).
  uint64_t maxDarts = 0;
  /// Darts generated (in parallel) per batch; batches are accepted sequentially in order, so
  /// the result does not depend on the thread count. Changing it changes the result.
  uint32_t batchSize = 8192;
  /// For a target count: relative tolerance on the count and the number of runs allowed.
  float countTolerance = 0.05f;
  int maxIterations = 5;
};

/// Statistics of one run of the thrower.
struct DartStats {
  uint64_t darts = 0;          ///< darts thrown
  uint64_t misses = 0;         ///< darts that left the scene
  uint64_t aoCandidates = 0;   ///< hits that needed ambient occlusion rays
  uint32_t byNormalRule = 0;   ///< points accepted with a closer neighbour of another normal
  bool budgetReached = false;  ///< stopped by maxDarts (not by maxFailures)
  int iterations = 1;          ///< runs made to approach a target count
};

/// One Poisson-disc set.
struct PoissonSet {
  std::vector<SurfacePoint> points;  ///< in acceptance order
  float baseRadius = 0;              ///< search radius in open space, m
  DartStats stats;
};

/// Throws darts until the set is saturated for the base radius (m). Deterministic for
/// options.seed, independent of the number of threads.
[[nodiscard]] PoissonSet ThrowDarts(const RayTracer& tracer, std::span<const DartSource> sources,
                                    float baseRadius, const DartOptions& options,
                                    const ProgressFn& progress = {});

/// Finds the base radius that gives about targetCount points: a first guess from the total
/// surface area (random sequential packing covers about 55% of the plane), then secant steps on
/// log(count) over log(radius) until the count is within options.countTolerance.
[[nodiscard]] PoissonSet ThrowDartsForCount(const RayTracer& tracer,
                                            std::span<const DartSource> sources,
                                            uint32_t targetCount, const DartOptions& options,
                                            const ProgressFn& progress = {});

/// Total triangle area of the scene, m^2 (one side).
[[nodiscard]] double SurfaceArea(const Scene& scene);

}  // namespace lcgi
