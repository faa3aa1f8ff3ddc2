// A synthetic test scene for the light tree, the bounds, Lightcuts and the brute force: VPLs
// and receivers on the six walls of a box room, VPL intensities from a point light inside, and
// the visibility of a convex room (a VPL and a receiver see each other iff they face each other).
// Header-only; used by the unit tests and the benchmarks, not by the pipeline.
#pragma once

#include <cstdint>
#include <vector>

#include "lcgi/precompute/surfacepoint.h"
#include "lcgi/util/bits.h"
#include "lcgi/util/math.h"
#include "lcgi/util/rng.h"

namespace lcgi::synthetic {

/// VPLs and receivers on the walls of the box [0, size]; normals point into the room.
struct BoxRoom {
  Vec3 size{4, 3, 5};          ///< m
  std::vector<Vpl> vpls;       ///< builder input order
  std::vector<Rgb> intensity;  ///< per VPL (input order), W/sr along its normal
  std::vector<SurfacePoint> receivers;
};

/// A uniformly random point on the walls (area-weighted), with its inward normal and the wall's
/// albedo (one red and one blue wall, as in the thesis' Buddha scene).
inline SurfacePoint RandomWallPoint(Vec3 size, Rng& rng) {
  const float areas[3] = {size.y * size.z, size.x * size.z, size.x * size.y};  // walls x, y, z
  const float total = 2 * (areas[0] + areas[1] + areas[2]);
  float pick = rng.NextFloat() * total;
  int wall = 0;
  while (wall < 5 && pick >= areas[wall / 2]) {
    pick -= areas[wall / 2];
    ++wall;
  }
  const int axis = wall / 2;
  const bool high = wall % 2 == 1;
  SurfacePoint p;
  for (int k = 0; k < 3; ++k) p.position[k] = rng.NextFloat() * size[k];
  p.position[axis] = high ? size[axis] : 0.0f;
  p.normal[axis] = high ? -1.0f : 1.0f;
  p.albedo = Rgb(0.7f);
  if (wall == 0) p.albedo = Rgb(0.7f, 0.1f, 0.1f);
  if (wall == 1) p.albedo = Rgb(0.1f, 0.1f, 0.7f);
  return p;
}

/// The room: vplCount VPLs lit by a point light of intensity 10 W/sr at `light`, receiverCount
/// receivers. Each VPL represents an equal share of the wall area (A / N).
inline BoxRoom MakeBoxRoom(uint32_t vplCount, uint32_t receiverCount, uint64_t seed,
                           Vec3 light = {1.1f, 2.2f, 1.7f}, Vec3 size = {4, 3, 5}) {
  BoxRoom room;
  room.size = size;
  Rng rng(seed, 11);
  const float area = 2 * (size.y * size.z + size.x * size.z + size.x * size.y);
  for (uint32_t i = 0; i < vplCount; ++i) {
    const Vpl v = RandomWallPoint(size, rng);
    room.vpls.push_back(v);
    // Power received through its share of the area, re-emitted as a cosine emitter (DESIGN.md).
    const Vec3 d = light - v.position;
    const float d2 = LengthSquared(d);
    const float cosine = std::max(0.0f, Dot(v.normal, d) / std::sqrt(d2));
    const float power = 10.0f * cosine / d2 * (area / static_cast<float>(vplCount));
    room.intensity.push_back(v.albedo * (power / kPi));
  }
  Rng rr(seed, 12);
  for (uint32_t j = 0; j < receiverCount; ++j) room.receivers.push_back(RandomWallPoint(size, rr));
  return room;
}

/// Mutual facing test: both cosines above a small threshold (the convex room has no occluders;
/// points on the same wall do not see each other).
inline bool Facing(const SurfacePoint& receiver, const Vpl& vpl) {
  const Vec3 d = vpl.position - receiver.position;
  const float len = Length(d);
  return len > 0 && Dot(receiver.normal, d) > 1e-4f * len && -Dot(vpl.normal, d) > 1e-4f * len;
}

/// Visibility bits: rows = receivers, columns = VPLs in the order given (pass them in leaf order).
inline BitMatrix FacingVisibility(const std::vector<SurfacePoint>& receivers,
                                  const std::vector<Vpl>& vplsInOrder) {
  BitMatrix m(static_cast<uint32_t>(receivers.size()), static_cast<uint32_t>(vplsInOrder.size()));
  for (uint32_t r = 0; r < receivers.size(); ++r)
    for (uint32_t c = 0; c < vplsInOrder.size(); ++c)
      if (Facing(receivers[r], vplsInOrder[c])) m.Set(r, c);
  return m;
}

}  // namespace lcgi::synthetic
