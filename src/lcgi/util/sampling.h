// Directions from uniform random numbers (after pbrt's SampleUniformSphere and friends): each
// maps [0, 1)^2 to a direction with the stated density, so stratified numbers give stratified
// directions.
#pragma once

#include <algorithm>
#include <cmath>

#include "lcgi/util/math.h"
#include "lcgi/util/rng.h"

namespace lcgi {

/// Uniform over the unit sphere (density 1 / (4 pi)).
inline Vec3 UniformSphere(float u1, float u2) {
  const float z = 1 - 2 * u1;
  const float r = std::sqrt(std::max(0.0f, 1 - z * z));
  const float phi = 2 * kPi * u2;
  return {r * std::cos(phi), r * std::sin(phi), z};
}

/// UniformSphere of the next two numbers of rng (in that order).
inline Vec3 UniformSphere(Rng& rng) {
  const float u1 = rng.NextFloat();
  const float u2 = rng.NextFloat();
  return UniformSphere(u1, u2);
}

/// Local direction (z up) uniform over the hemisphere (density 1 / (2 pi)).
inline Vec3 UniformHemisphere(float u1, float u2) {
  const float z = u1;
  const float r = std::sqrt(std::max(0.0f, 1 - z * z));
  const float phi = 2 * kPi * u2;
  return {r * std::cos(phi), r * std::sin(phi), z};
}

/// Local direction (z up) with density cos(theta) / pi (Malley's method).
inline Vec3 CosineHemisphere(float u1, float u2) {
  const float r = std::sqrt(u1);
  const float phi = 2 * kPi * u2;
  return {r * std::cos(phi), r * std::sin(phi), std::sqrt(std::max(0.0f, 1 - u1))};
}

}  // namespace lcgi
