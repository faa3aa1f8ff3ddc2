// Cluster error bounds for Lightcuts: an upper bound of M * G = cos+(theta) cos+(phi) / d^2
// (1/m^2) over every light a cluster may hold, for one receiver (thesis §4.1.2-4.1.3, §4.2.2).
// Two variants, as compared in the thesis:
// - sphere: thesis Algorithm 2 in closed form (DESIGN.md "Error bounds"), without acos;
// - box: Walter et al. 2005 (point-to-AABB distance, re-boxed rotated boxes for cos bounds).
// Both add the exact plane tests (DESIGN.md "What makes the cuts small and cheap"): the bound is 0
// when the cluster's box lies behind the receiver's tangent plane, or when the receiver lies
// behind a cluster whose lights all share one normal.
// The maths is written once as templates over a lane type (lanes.h): float for one receiver,
// lanes::F16 for sixteen at once; the functions below are the scalar entry points.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "lcgi/precompute/lighttree.h"
#include "lcgi/runtime/lanes.h"
#include "lcgi/util/math.h"

namespace lcgi {

/// Which cluster bound Lightcuts uses.
enum class Bound : uint8_t {
  kSphere,  ///< bounding sphere, thesis Algorithm 2 (§4.2.2)
  kBox,     ///< bounding box, Walter et al. 2005
};

/// The bounding volumes of a cluster as the bounds read them: one cache line.
struct alignas(64) ClusterGeometry {
  Vec3 centre;             ///< bounding sphere centre, m
  float radius = 0;        ///< bounding sphere radius, m (0 for a single light)
  Vec3 lower;              ///< bounding box, m
  float cosHalfAngle = 1;  ///< normal cone: cos beta_C (1: one shared normal, -1: any)
  Vec3 upper;              ///< m
  float sinHalfAngle = 0;  ///< sin beta_C (>= 0)
  Vec3 axis;               ///< normal cone axis (unit)
  /// 1 when every light has normal == axis, so that the plane test behind the lights applies
  /// (PlaneDistances), else 0.
  uint32_t sharedNormal = 0;
};
static_assert(sizeof(ClusterGeometry) == 64);

/// The bound data of a tree node.
[[nodiscard]] ClusterGeometry MakeClusterGeometry(const TreeNode& node);

/// Upper bound of M * G over the cluster for a receiver at x with unit normal n, 1/m^2:
/// infinite when x is inside the bounding sphere (the caller treats a single light exactly).
[[nodiscard]] float SphereBound(const ClusterGeometry& g, Vec3 x, Vec3 n);
/// The same with the bounding box (infinite when x is inside the box).
[[nodiscard]] float BoxBound(const ClusterGeometry& g, Vec3 x, Vec3 n);

namespace bounds {

/// The receiver's distances from the planes that bound the cluster: how far the cluster's box
/// reaches in front of the receiver's tangent plane (max over the box of dot(n, y - x)), and
/// how far the receiver lies in front of the lights when they all share one normal m (max over
/// the box of dot(m, x - y); +infinity when the normals differ), m.
template <class F>
struct PlaneReach {
  F front;   ///< max over the box of dot(n, y - x)
  F behind;  ///< max over the box of dot(m, x - y), +infinity without one shared normal
};
/// Computed from the box's corners relative to x, so that rounding loses a little of the
/// distances involved, not of the scene's coordinates (the same bounds wherever the scene is).
template <class F>
PlaneReach<F> PlaneDistances(const ClusterGeometry& g, F px, F py, F pz, F nx, F ny, F nz) {
  using lanes::Max;
  using lanes::Min;
  const F lx = F(g.lower.x) - px, ly = F(g.lower.y) - py, lz = F(g.lower.z) - pz;
  const F ux = F(g.upper.x) - px, uy = F(g.upper.y) - py, uz = F(g.upper.z) - pz;
  const F front = Max(nx * ux, nx * lx) + Max(ny * uy, ny * ly) + Max(nz * uz, nz * lz);
  if (!g.sharedNormal) return {front, F(kInfinity)};
  const F mx(g.axis.x), my(g.axis.y), mz(g.axis.z);
  return {front, -(Min(mx * ux, mx * lx) + Min(my * uy, my * ly) + Min(mz * uz, mz * lz))};
}
/// Exact plane tests: true when no light of the cluster can reach the receiver (the box is
/// behind the tangent plane, or the receiver is behind lights that all face along m).
template <class F>
auto PlaneReject(const PlaneReach<F>& p) {
  return (p.front <= F(0.0f)) | (p.behind <= F(0.0f));
}
template <class F>
auto PlaneReject(const ClusterGeometry& g, F px, F py, F pz, F nx, F ny, F nz) {
  return PlaneReject(PlaneDistances(g, px, py, pz, nx, ny, nz));
}
/// Rounding. The bounds are computed in float, so each step may land a little below its true
/// value: a cosine (a dot product of unit vectors, a refined hardware reciprocal) by a few ulp
/// of 1, a sum of terms of the size of the cluster's offset from x (the plane distances, the
/// rotated box) by a few ulp of that size. Near grazing angles, where the true cosines are
/// small, that is a large part of them (a relative 4e-4 was seen for a single light with a
/// cosine of 2.5e-4). The bounds stay conservative for the float inputs, not only in real
/// arithmetic: positive cosine bounds grow by kUlp (1 + (|c|_1 + the box's extent) / distance),
/// c the cluster's centre relative to x; the distance shrinks by kUlp of itself and of the
/// radius; the result grows by kUlp. The margin depends on distances only, not on where the
/// scene lies. Cosine bounds of exactly 0 (the plane and cone tests: no light of the cluster
/// faces the receiver or is faced by it) stay 0, so that a cluster none of whose lights
/// reaches stays exactly dark; what rounding can hide there is a light at grazing incidence,
/// whose cosine is within that margin of 0.
inline constexpr float kUlp = 0x1p-20f;  // 16 float ulp of 1

/// kUlp (1 + (|c|_1 + the box's extent) * invDistance): the margin of the cosine bounds.
template <class F>
F CosMargin(const ClusterGeometry& g, F cx, F cy, F cz, F invDistance) {
  using lanes::Abs;
  const float extent = (g.upper.x - g.lower.x) + (g.upper.y - g.lower.y) + (g.upper.z - g.lower.z);
  return F(kUlp) + F(kUlp) * (Abs(cx) + Abs(cy) + Abs(cz) + F(extent)) * invDistance;
}
/// A cosine bound c >= 0 grown by the rounding margin e, at most 1; 0 stays 0.
template <class F>
F WithMargin(F c, F e) {
  return lanes::Select(c > F(0.0f), lanes::Min(F(1.0f), c + e), F(0.0f));
}

/// cos(max(0, phi0 - beta)) clamped at 0, with phi0 given by its cosine (and beta by cos, sin).
template <class F>
F ConeCos(F cosPhi0, float cosBeta, float sinBeta) {
  using lanes::Max;
  const F sinPhi0 = lanes::SqrtFast(Max(F(0.0f), F(1.0f) - cosPhi0 * cosPhi0));
  return lanes::Select(cosPhi0 >= F(cosBeta), F(1.0f),
                       Max(F(0.0f), cosPhi0 * cosBeta + sinPhi0 * sinBeta));
}

/// Thesis Algorithm 2 in closed form (DESIGN.md): alpha = asin(r / D),
/// theta_min = max(0, angle(n, c) - alpha), phi_min = max(0, angle(m, -c) - alpha - beta),
/// bound = cos+(theta_min) cos+(phi_min) / (D - r)^2, with c = centre - x; all angles handled
/// through cos(a - b) = cos a cos b + sin a sin b.
template <class F>
F Sphere(const ClusterGeometry& g, F px, F py, F pz, F nx, F ny, F nz) {
  using lanes::Max;
  using lanes::Min;
  using lanes::Select;
  const F one(1.0f), zero(0.0f);
  const F cx = F(g.centre.x) - px, cy = F(g.centre.y) - py, cz = F(g.centre.z) - pz;
  const F d2 = cx * cx + cy * cy + cz * cz;
  const F r(g.radius);
  const F invD = lanes::Rsqrt(d2);
  const F d = d2 * invD;
  const F sinA = Min(one, r * invD);
  const F cosA = lanes::SqrtFast(Max(zero, one - sinA * sinA));
  // Material term: the smallest angle between n and a direction into the sphere.
  const F cn = (nx * cx + ny * cy + nz * cz) * invD;
  const F sn = lanes::SqrtFast(Max(zero, one - cn * cn));
  const F m = Select(cn >= cosA, one, Max(zero, cn * cosA + sn * sinA));
  // Geometric term: the smallest angle between the cone and a direction from the sphere to x.
  const F cm = -(cx * g.axis.x + cy * g.axis.y + cz * g.axis.z) * invD;
  const F sm = lanes::SqrtFast(Max(zero, one - cm * cm));
  const F cosG = cosA * g.cosHalfAngle - sinA * g.sinHalfAngle;  // gamma = alpha + beta
  const F sinG = sinA * g.cosHalfAngle + cosA * g.sinHalfAngle;
  const F gnum = Select((sinG < zero) | (cm >= cosG), one, Max(zero, cm * cosG + sm * sinG));
  // D - r without cancellation, less what rounding may have added (see kUlp): x within it of
  // the sphere counts as inside.
  const F gap = (d2 - r * r) * lanes::Rcp(d + r) * F(1 - kUlp) - F(kUlp * g.radius);
  const auto inside = (d2 <= r * r) | (gap <= zero);
  // Every light y lies at least D - r from x, so cos(theta) = n.(y - x) / |y - x| is at most
  // front / (D - r), and with one shared normal cos(phi) = m.(x - y) / |y - x| at most
  // behind / (D - r): tighter than the angles where x is near those planes.
  const PlaneReach<F> p = PlaneDistances(g, px, py, pz, nx, ny, nz);
  const F invGap = lanes::Rcp(gap);
  const F e = CosMargin(g, cx, cy, cz, invGap);
  const F mt = WithMargin(Min(m, p.front * invGap), e);
  const F gt = WithMargin(Min(gnum, p.behind * invGap), e);
  const F bound = Select(inside, F(kInfinity), mt * gt * (invGap * invGap * F(1 + kUlp)));
  return Select(PlaneReject(p), zero, bound);
}

/// Upper bound of cos(angle(z, v)) over v in the box centred at (lx, ly, lz) with half extents
/// (hx, hy, hz) in a frame with z as third axis (Walter et al. 2005; negative when the whole box
/// is below the xy plane).
template <class F>
F BoxCos(F lx, F ly, F lz, F hx, F hy, F hz) {
  using lanes::Abs;
  using lanes::Max;
  const F zero(0.0f);
  const F maxZ = lz + hz;
  const F minX = Max(zero, Abs(lx) - hx), minY = Max(zero, Abs(ly) - hy);
  const F maxX = Abs(lx) + hx, maxY = Abs(ly) + hy;
  const auto up = maxZ > zero;
  const F rx = lanes::Select(up, minX, maxX), ry = lanes::Select(up, minY, maxY);
  const F len2 = rx * rx + ry * ry + maxZ * maxZ;
  return lanes::Select(len2 > zero, maxZ * lanes::Rsqrt(len2), F(1.0f));
}

/// Walter et al. 2005 box bound: 1 / (point-to-box distance)^2 times the rotated-box cosine
/// bounds of the material term (frame z = n) and of the geometric term (mirrored box x - y in a
/// frame z = m, then the cone half-angle subtracted).
template <class F>
F Box(const ClusterGeometry& g, F px, F py, F pz, F nx, F ny, F nz) {
  using lanes::Abs;
  using lanes::Max;
  using lanes::Select;
  const F zero(0.0f), one(1.0f);
  // The box's corners relative to x (see kUlp).
  const F lx0 = F(g.lower.x) - px, ly0 = F(g.lower.y) - py, lz0 = F(g.lower.z) - pz;
  const F ux0 = F(g.upper.x) - px, uy0 = F(g.upper.y) - py, uz0 = F(g.upper.z) - pz;
  const F dx = Max(Max(lx0, -ux0), zero);
  const F dy = Max(Max(ly0, -uy0), zero);
  const F dz = Max(Max(lz0, -uz0), zero);
  const F d2 = dx * dx + dy * dy + dz * dz;
  const float hx = 0.5f * (g.upper.x - g.lower.x), hy = 0.5f * (g.upper.y - g.lower.y),
              hz = 0.5f * (g.upper.z - g.lower.z);
  // Box centre relative to x.
  const F half(0.5f);
  const F cx = (lx0 + ux0) * half, cy = (ly0 + uy0) * half, cz = (lz0 + uz0) * half;
  // Material term: a frame around n per receiver (Duff et al. 2017), the box re-boxed in it.
  const F sign = lanes::SignOf(nz);
  const F a = -lanes::Rcp(sign + nz);
  const F b = nx * ny * a;
  const F tx = one + sign * nx * nx * a, ty = sign * b, tz = -sign * nx;  // first axis
  const F bx = b, by = sign + ny * ny * a, bz = -ny;                      // second axis
  const F lx = tx * cx + ty * cy + tz * cz, ly = bx * cx + by * cy + bz * cz;
  const F lz = nx * cx + ny * cy + nz * cz;
  const F ex = Abs(tx) * hx + Abs(ty) * hy + Abs(tz) * hz;
  const F ey = Abs(bx) * hx + Abs(by) * hy + Abs(bz) * hz;
  const F ez = Abs(nx) * hx + Abs(ny) * hy + Abs(nz) * hz;
  const F m0 = Max(zero, BoxCos(lx, ly, lz, ex, ey, ez));
  // Geometric term: v = x - y, frame around the cone axis (the same for all receivers).
  const Frame f = Frame::FromZ(g.axis);
  const F gx = -(cx * f.x.x + cy * f.x.y + cz * f.x.z);
  const F gy = -(cx * f.y.x + cy * f.y.y + cz * f.y.z);
  const F gz = -(cx * f.z.x + cy * f.z.y + cz * f.z.z);
  const float fx = std::fabs(f.x.x) * hx + std::fabs(f.x.y) * hy + std::fabs(f.x.z) * hz;
  const float fy = std::fabs(f.y.x) * hx + std::fabs(f.y.y) * hy + std::fabs(f.y.z) * hz;
  const float fz = std::fabs(f.z.x) * hx + std::fabs(f.z.y) * hy + std::fabs(f.z.z) * hz;
  const F cosPhi0 = BoxCos(gx, gy, gz, F(fx), F(fy), F(fz));
  const F gnum0 = ConeCos(cosPhi0, g.cosHalfAngle, g.sinHalfAngle);
  const F e = CosMargin(g, cx, cy, cz, lanes::Rsqrt(Max(d2, F(1e-30f))));
  const F m = WithMargin(m0, e), gnum = WithMargin(gnum0, e);
  const F bound = Select(d2 <= zero, F(kInfinity), m * gnum * (lanes::Rcp(d2) * F(1 + kUlp)));
  return Select(PlaneReject(g, px, py, pz, nx, ny, nz), zero, bound);
}

/// M * G of one light at y with normal m for a receiver at x with normal n (1/m^2):
/// cos+(theta) cos+(phi) / d^2 = max(0, n.(y - x)) max(0, m.(x - y)) / d^4.
template <class F>
F LightMG(Vec3 y, Vec3 m, F px, F py, F pz, F nx, F ny, F nz) {
  using lanes::Max;
  const F dx = F(y.x) - px, dy = F(y.y) - py, dz = F(y.z) - pz;
  const F d2 = dx * dx + dy * dy + dz * dz;
  const F ct = Max(F(0.0f), nx * dx + ny * dy + nz * dz);
  const F cp = Max(F(0.0f), -(dx * m.x + dy * m.y + dz * m.z));
  return lanes::Select(d2 > F(0.0f), ct * cp * lanes::Rcp(d2 * d2), F(0.0f));
}

}  // namespace bounds
}  // namespace lcgi
