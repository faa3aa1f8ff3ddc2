// A point on a surface: the element of both Poisson-disc sets (points and VPLs), thesis §3.3.
#pragma once

#include <cstdint>

#include "lcgi/util/math.h"

namespace lcgi {

/// One dart that stuck: a point of the point set (irradiance cache point) or a VPL.
struct SurfacePoint {
  Vec3 position;     ///< m, world space
  Vec3 normal;       ///< unit, on the side the dart came from
  Rgb albedo;        ///< diffuse reflectance of the surface there
  float radius = 0;  ///< the Poisson-disc radius it was accepted with, m
};
static_assert(sizeof(SurfacePoint) == 40);

/// A virtual point light is a surface point that re-emits what it receives (thesis §3.4).
using Vpl = SurfacePoint;

}  // namespace lcgi
