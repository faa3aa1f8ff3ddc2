// The visibility calculator: one bit per (point, VPL) pair, set when the two face each other and
// the segment between them is free (thesis §3.5; used as a cluster bound in §4.2.1).
#pragma once

#include <cstdint>
#include <span>

#include "lcgi/precompute/finecells.h"
#include "lcgi/precompute/progress.h"
#include "lcgi/precompute/surfacepoint.h"
#include "lcgi/rt/raytracer.h"
#include "lcgi/util/bits.h"

namespace lcgi {

/// Smallest cosine (at both ends) for two surface points to count as facing each other. It is a
/// hair above 0 so that points on the same plane (a VPL on the receiver's own wall), whose exact
/// cosine is 0 but whose computed one is rounding noise of either sign, are never "facing".
inline constexpr float kMinFacingCos = 1e-4f;

/// True when x (normal nx) and y (normal ny) face each other: dot(nx, y - x) > 0 and
/// dot(ny, x - y) > 0, both with the margin kMinFacingCos |y - x|.
[[nodiscard]] inline bool Facing(Vec3 x, Vec3 nx, Vec3 y, Vec3 ny) {
  // Without a square root: a > m |d|  <=>  a > 0 and a^2 > m^2 |d|^2.
  const Vec3 d = y - x;
  const float cx = Dot(nx, d), cy = -Dot(ny, d);
  const float m2 = kMinFacingCos * kMinFacingCos * Dot(d, d);
  return cx > 0 && cy > 0 && cx * cx > m2 && cy * cy > m2;
}

/// The shadow ray between surface points x and y: from x + eps nx to y + eps ny (unit direction,
/// tfar = the distance), eps = RayEpsilon(scene).
[[nodiscard]] inline Ray ShadowRay(Vec3 x, Vec3 nx, Vec3 y, Vec3 ny, float eps) {
  const Vec3 o = x + nx * eps, e = y + ny * eps;
  const Vec3 d = e - o;
  const float len = Length(d);
  Ray r;
  r.org = o;
  r.dir = len > 0 ? d / len : Vec3{0, 0, 1};
  r.tnear = 0;
  r.tfar = len;
  return r;
}

/// How the shadow rays are traced.
enum class VisibilityMethod : uint8_t {
  /// Per chunk of 16 consecutive (leaf-ordered, nearby) VPLs: one 16-ray packet from the point
  /// when at least packetLanes of them face it and the chunk's rays stay away from fine
  /// geometry (no FineCells cell with many triangles in the boxes around four stretches of
  /// the rays); the point's other facing rays in one compacted stream. Packets trace coarse
  /// geometry about twice as fast as the stream, and fine meshes slower. Decided from the
  /// geometry alone: the same rays go the same way in every run.
  kAdaptive,
  kStream,  ///< one ray stream per point (Embree's rtcOccluded1M)
};

struct VisibilityOptions {
  VisibilityMethod method = VisibilityMethod::kAdaptive;
  uint32_t rowsPerTask = 4;    ///< points per parallel task
  uint32_t packetLanes = 8;    ///< kAdaptive: fewest facing lanes (1-16) of a packet
  FineCellsOptions fineCells;  ///< kAdaptive: where packets are not used
};

/// What the calculator did.
struct VisibilityStats {
  uint64_t pairs = 0;       ///< point-VPL pairs
  uint64_t rays = 0;        ///< shadow rays traced (facing pairs)
  uint64_t visible = 0;     ///< bits set
  uint64_t packetRays = 0;  ///< of the rays, those traced in 16-ray packets
  double seconds = 0;       ///< wall-clock time
};

/// Rows = points, columns = VPLs in the order given (the light tree's leaf order, so that a
/// cluster is a column range). Parallel over points (oneTBB); progress reports stage
/// "visibility". The bits do not depend on the method or the thread count.
[[nodiscard]] BitMatrix ComputeVisibility(const RayTracer& tracer,
                                          std::span<const SurfacePoint> points,
                                          std::span<const Vpl> vpls,
                                          const VisibilityOptions& options = {},
                                          const ProgressFn& progress = {},
                                          VisibilityStats* stats = nullptr);

/// Columns permuted: column i of the result is column order[i] of m (e.g. to go from the sphere
/// tree's leaf order to the box tree's). order must be a permutation of [0, m.cols()).
[[nodiscard]] BitMatrix PermuteColumns(const BitMatrix& m, std::span<const uint32_t> order);

}  // namespace lcgi
