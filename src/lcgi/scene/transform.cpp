#include "lcgi/scene/transform.h"

#include <cmath>

namespace lcgi {

Mat3 Mat3::AxisRotation(int axis, float angle) {
  const float c = std::cos(angle), s = std::sin(angle);
  Mat3 r;
  const int a = (axis + 1) % 3, b = (axis + 2) % 3;  // the rotated plane, a -> b positive
  r.m[a][a] = c;
  r.m[a][b] = -s;
  r.m[b][a] = s;
  r.m[b][b] = c;
  return r;
}

Mat3 Mat3::EulerXyzDeg(Vec3 degrees) {
  const float k = kPi / 180;
  return AxisRotation(2, degrees.z * k) * AxisRotation(1, degrees.y * k) *
         AxisRotation(0, degrees.x * k);
}

bool Transform::IsIdentity() const {
  const Mat3 identity;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (rotation.m[i][j] != identity.m[i][j]) return false;
  return scale == Vec3{1, 1, 1} && translation == Vec3{0, 0, 0};
}

}  // namespace lcgi
