#include "lcgi/app/viewcamera.h"

#include <algorithm>
#include <cmath>

namespace lcgi::app {

Vec3 RotateAbout(Vec3 v, Vec3 axis, float angle) {
  const float c = std::cos(angle), s = std::sin(angle);
  return v * c + Cross(axis, v) * s + axis * (Dot(axis, v) * (1 - c));
}

FlyCamera::FlyCamera(const Camera& camera)
    : position_(camera.position), up_(Normalize(camera.up)), fovYDeg_(camera.fovYDeg) {
  const Vec3 f = Normalize(camera.target - camera.position);
  const float along = std::clamp(Dot(f, up_), -1.0f, 1.0f);
  const Vec3 flat = f - up_ * along;
  // The scene checks that up is not parallel to the view; keep a fallback anyway.
  ahead_ = LengthSquared(flat) > 1e-12f ? Normalize(flat) : Normalize(Cross(up_, Vec3{1, 0, 0}));
  side_ = Normalize(Cross(ahead_, up_));
  pitch_ = std::asin(along);
}

Vec3 FlyCamera::Forward() const {
  const Vec3 h = ahead_ * std::cos(yaw_) - side_ * std::sin(yaw_);
  return Normalize(h * std::cos(pitch_) + up_ * std::sin(pitch_));
}

Vec3 FlyCamera::Right() const {
  return Normalize(Cross(ahead_ * std::cos(yaw_) - side_ * std::sin(yaw_), up_));
}

Camera FlyCamera::ToCamera() const {
  Camera c;
  c.position = position_;
  c.target = position_ + Forward();
  c.up = up_;
  c.fovYDeg = fovYDeg_;
  return c;
}

void FlyCamera::Turn(float yaw, float pitch) {
  constexpr float kLimit = 89.0f * kPi / 180.0f;
  yaw_ = std::remainder(yaw_ + yaw, 2 * kPi);
  pitch_ = std::clamp(pitch_ + pitch, -kLimit, kLimit);
}

void FlyCamera::Move(Vec3 d) {
  position_ += Right() * d.x + up_ * d.y + Forward() * d.z;
}

}  // namespace lcgi::app
