// The viewer's fly camera: a position with yaw and pitch about the scene camera's up vector,
// turned by mouse drags and moved along its own axes (WASD / QE).
#pragma once

#include "lcgi/scene/scene.h"

namespace lcgi::app {

/// v rotated by angle (radians, right-handed) about the unit axis (Rodrigues' formula).
[[nodiscard]] Vec3 RotateAbout(Vec3 v, Vec3 axis, float angle);

class FlyCamera {
 public:
  FlyCamera() = default;
  /// Starts where camera is, looking at its target; up stays camera.up.
  explicit FlyCamera(const Camera& camera);

  /// The camera to render, looking one unit ahead.
  [[nodiscard]] Camera ToCamera() const;
  /// Unit view direction.
  [[nodiscard]] Vec3 Forward() const;
  /// Unit vector to the right of the view, perpendicular to up.
  [[nodiscard]] Vec3 Right() const;
  /// The world's up (the scene camera's up), unit.
  [[nodiscard]] Vec3 Up() const { return up_; }

  /// Turns by yaw (radians, positive = to the left) and pitch (positive = up); the pitch stays
  /// within 89 degrees of the horizon.
  void Turn(float yaw, float pitch);
  /// Moves by right * d.x + up * d.y + forward * d.z, m.
  void Move(Vec3 d);

 private:
  Vec3 position_{0, 0, 5};
  Vec3 up_{0, 1, 0};
  Vec3 ahead_{0, 0, -1};  ///< horizontal unit direction of yaw 0
  Vec3 side_{1, 0, 0};    ///< ahead x up: horizontal right of yaw 0
  float yaw_ = 0, pitch_ = 0;
  float fovYDeg_ = 45;
};

}  // namespace lcgi::app
