// The sRGB transfer function (IEC 61966-2-1): 8-bit images and textures are sRGB-encoded, the
// renderer works in linear RGB.
#pragma once

#include <algorithm>
#include <cmath>

namespace lcgi {

/// The sRGB opto-electronic transfer function of a linear value in [0, 1] (clamped).
[[nodiscard]] inline float LinearToSrgb(float linear) {
  const float v = std::clamp(linear, 0.0f, 1.0f);
  return v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1 / 2.4f) - 0.055f;
}

/// The inverse of LinearToSrgb, for a value in [0, 1] (clamped).
[[nodiscard]] inline float SrgbToLinear(float encoded) {
  const float v = std::clamp(encoded, 0.0f, 1.0f);
  return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f);
}

}  // namespace lcgi
