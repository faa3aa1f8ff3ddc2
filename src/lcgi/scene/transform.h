// Affine placement of scene objects: scale, then XYZ Euler rotation, then translation.
#pragma once

#include "lcgi/util/math.h"

namespace lcgi {

/// A 3x3 matrix, row-major: m[row][column].
struct Mat3 {
  float m[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};

  [[nodiscard]] constexpr Vec3 operator*(Vec3 v) const {
    return {m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z,
            m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
            m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z};
  }
  [[nodiscard]] constexpr Mat3 operator*(const Mat3& b) const {
    Mat3 r;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        r.m[i][j] = m[i][0] * b.m[0][j] + m[i][1] * b.m[1][j] + m[i][2] * b.m[2][j];
    return r;
  }
  /// Rotation by angle (radians) about a coordinate axis (0 = x, 1 = y, 2 = z), right-handed.
  [[nodiscard]] static Mat3 AxisRotation(int axis, float angle);
  /// XYZ Euler rotation (degrees): about x first, then y, then z, i.e. Rz * Ry * Rx.
  [[nodiscard]] static Mat3 EulerXyzDeg(Vec3 degrees);
};

/// p -> rotation * (scale * p) + translation. Normals transform with rotation * (n / scale).
struct Transform {
  Vec3 scale{1, 1, 1};
  Mat3 rotation;
  Vec3 translation{0, 0, 0};

  [[nodiscard]] Vec3 Point(Vec3 p) const { return rotation * (scale * p) + translation; }
  /// A displacement or direction (not normalised): rotation * (scale * d).
  [[nodiscard]] Vec3 Vector(Vec3 d) const { return rotation * (scale * d); }
  /// A surface normal, unit length (inverse transpose of the linear part).
  [[nodiscard]] Vec3 Normal(Vec3 n) const {
    return Normalize(rotation * Vec3{n.x / scale.x, n.y / scale.y, n.z / scale.z});
  }
  /// True when the transform mirrors (negative determinant): triangle windings must flip.
  [[nodiscard]] bool Mirrors() const { return scale.x * scale.y * scale.z < 0; }
  /// True when this is the identity.
  [[nodiscard]] bool IsIdentity() const;
};

}  // namespace lcgi
