// The pinhole camera of scene.h as a ray generator: image-plane coordinates to ray directions.
#pragma once

#include <cmath>

#include "lcgi/scene/scene.h"
#include "lcgi/util/error.h"

namespace lcgi {

/// A Camera resolved for one image size. The image point (sx, sy) in [0, 1]^2 (x to the right,
/// y down, so pixel (i, j) has its centre at ((i + 0.5) / W, (j + 0.5) / H) and row 0 is the top)
/// looks along forward + right * (2 sx - 1) tan(fovY / 2) aspect + up * (1 - 2 sy) tan(fovY / 2),
/// with forward = normalize(target - position), right = normalize(forward x up),
/// up = right x forward and aspect = W / H.
struct PinholeCamera {
  Vec3 origin;
  Vec3 forward;        ///< unit, towards the target
  Vec3 right;          ///< unit, image x
  Vec3 up;             ///< unit, image -y
  float tanHalfY = 0;  ///< tan(fovY / 2)
  float aspect = 1;    ///< width / height

  /// Throws Error for a camera that makes no image: a non-finite position, target or up, a
  /// field of view outside (0, 180) degrees, the target at the position or up along the view.
  [[nodiscard]] static PinholeCamera From(const Camera& camera, int width, int height) {
    if (!IsFinite(camera.position) || !IsFinite(camera.target) || !IsFinite(camera.up))
      throw Error("camera: position, target and up must be finite");
    if (!(camera.fovYDeg > 0 && camera.fovYDeg < 180))
      throw Error("camera: the field of view must be in (0, 180) degrees");
    if (!(width > 0 && height > 0)) throw Error("camera: the image must have a size");
    PinholeCamera c;
    c.origin = camera.position;
    c.forward = Normalize(camera.target - camera.position);
    const Vec3 side = Cross(c.forward, Normalize(camera.up));
    if (!(Length(side) > 1e-6f))
      throw Error("camera: the target must differ from the position and up from the view");
    c.right = Normalize(side);
    c.up = Cross(c.right, c.forward);
    c.tanHalfY = std::tan(0.5f * camera.fovYDeg * kPi / 180.0f);
    c.aspect = static_cast<float>(width) / static_cast<float>(height);
    return c;
  }

  /// Unnormalised direction through image point (sx, sy).
  [[nodiscard]] Vec3 Direction(float sx, float sy) const {
    const float x = (2 * sx - 1) * tanHalfY * aspect;
    const float y = (1 - 2 * sy) * tanHalfY;
    return forward + right * x + up * y;
  }
};

}  // namespace lcgi
