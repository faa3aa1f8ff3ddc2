// Small vector maths: 3-vectors, RGB triples, axis-aligned boxes and orthonormal frames.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace lcgi {

inline constexpr float kPi = 3.14159265358979323846f;
inline constexpr float kInfinity = std::numeric_limits<float>::infinity();

/// A 3-vector of floats: positions, directions and normals.
struct Vec3 {
  float x = 0, y = 0, z = 0;

  constexpr Vec3() = default;
  constexpr Vec3(float x_, float y_, float z_) : x(x_), y(y_), z(z_) {}
  constexpr explicit Vec3(float s) : x(s), y(s), z(s) {}

  constexpr float operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  constexpr float& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  constexpr Vec3 operator-() const { return {-x, -y, -z}; }
  constexpr Vec3& operator+=(Vec3 b) {
    x += b.x;
    y += b.y;
    z += b.z;
    return *this;
  }
  constexpr Vec3& operator-=(Vec3 b) {
    x -= b.x;
    y -= b.y;
    z -= b.z;
    return *this;
  }
  constexpr Vec3& operator*=(float s) {
    x *= s;
    y *= s;
    z *= s;
    return *this;
  }
  constexpr bool operator==(const Vec3&) const = default;
};

constexpr Vec3 operator+(Vec3 a, Vec3 b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
constexpr Vec3 operator-(Vec3 a, Vec3 b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
constexpr Vec3 operator*(Vec3 a, float s) {
  return {a.x * s, a.y * s, a.z * s};
}
constexpr Vec3 operator*(float s, Vec3 a) {
  return a * s;
}
constexpr Vec3 operator*(Vec3 a, Vec3 b) {
  return {a.x * b.x, a.y * b.y, a.z * b.z};
}
constexpr Vec3 operator/(Vec3 a, float s) {
  return a * (1.0f / s);
}
constexpr float Dot(Vec3 a, Vec3 b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
constexpr Vec3 Cross(Vec3 a, Vec3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
constexpr float LengthSquared(Vec3 a) {
  return Dot(a, a);
}
inline float Length(Vec3 a) {
  return std::sqrt(Dot(a, a));
}
inline Vec3 Normalize(Vec3 a) {
  const float l = Length(a);
  return l > 0 ? a / l : Vec3{};
}
constexpr Vec3 Min(Vec3 a, Vec3 b) {
  return {std::min(a.x, b.x), std::min(a.y, b.y), std::min(a.z, b.z)};
}
constexpr Vec3 Max(Vec3 a, Vec3 b) {
  return {std::max(a.x, b.x), std::max(a.y, b.y), std::max(a.z, b.z)};
}
constexpr float MaxComponent(Vec3 a) {
  return std::max(a.x, std::max(a.y, a.z));
}
constexpr float MinComponent(Vec3 a) {
  return std::min(a.x, std::min(a.y, a.z));
}
inline bool IsFinite(Vec3 a) {
  return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z);
}

/// Linear RGB triple; the unit is stated where it is used (W/sr, W/m^2, W/(m^2 sr), albedo).
struct Rgb {
  float r = 0, g = 0, b = 0;

  constexpr Rgb() = default;
  constexpr Rgb(float r_, float g_, float b_) : r(r_), g(g_), b(b_) {}
  constexpr explicit Rgb(float s) : r(s), g(s), b(s) {}

  constexpr float operator[](int i) const { return i == 0 ? r : (i == 1 ? g : b); }
  constexpr float& operator[](int i) { return i == 0 ? r : (i == 1 ? g : b); }
  constexpr Rgb& operator+=(Rgb o) {
    r += o.r;
    g += o.g;
    b += o.b;
    return *this;
  }
  constexpr Rgb& operator*=(float s) {
    r *= s;
    g *= s;
    b *= s;
    return *this;
  }
  constexpr bool operator==(const Rgb&) const = default;
  /// The scalar used wherever colours are compared (cut errors, intensity-proportional picks).
  [[nodiscard]] constexpr float Luminance() const {
    return 0.2126f * r + 0.7152f * g + 0.0722f * b;
  }
  [[nodiscard]] constexpr float Max() const { return std::max(r, std::max(g, b)); }
  [[nodiscard]] constexpr bool IsBlack() const { return r == 0 && g == 0 && b == 0; }
};

constexpr Rgb operator+(Rgb a, Rgb b) {
  return {a.r + b.r, a.g + b.g, a.b + b.b};
}
constexpr Rgb operator-(Rgb a, Rgb b) {
  return {a.r - b.r, a.g - b.g, a.b - b.b};
}
constexpr Rgb operator*(Rgb a, Rgb b) {
  return {a.r * b.r, a.g * b.g, a.b * b.b};
}
constexpr Rgb operator*(Rgb a, float s) {
  return {a.r * s, a.g * s, a.b * s};
}
constexpr Rgb operator*(float s, Rgb a) {
  return a * s;
}
constexpr Rgb operator/(Rgb a, float s) {
  return a * (1.0f / s);
}

/// Axis-aligned bounding box; empty when lower > upper.
struct Bounds3 {
  Vec3 lower{kInfinity};
  Vec3 upper{-kInfinity};

  [[nodiscard]] constexpr bool Empty() const {
    return lower.x > upper.x || lower.y > upper.y || lower.z > upper.z;
  }
  constexpr void Extend(Vec3 p) {
    lower = Min(lower, p);
    upper = Max(upper, p);
  }
  constexpr void Extend(const Bounds3& b) {
    lower = Min(lower, b.lower);
    upper = Max(upper, b.upper);
  }
  [[nodiscard]] constexpr Vec3 Centre() const { return (lower + upper) * 0.5f; }
  [[nodiscard]] constexpr Vec3 Extent() const { return upper - lower; }
  [[nodiscard]] float Diagonal() const { return Empty() ? 0.0f : Length(upper - lower); }
  [[nodiscard]] constexpr bool Contains(Vec3 p, float eps = 0) const {
    return p.x >= lower.x - eps && p.y >= lower.y - eps && p.z >= lower.z - eps &&
           p.x <= upper.x + eps && p.y <= upper.y + eps && p.z <= upper.z + eps;
  }
  [[nodiscard]] constexpr bool Contains(const Bounds3& b, float eps = 0) const {
    return b.Empty() || (Contains(b.lower, eps) && Contains(b.upper, eps));
  }
};

/// Orthonormal frame (x, y, z); z is usually a normal or an axis.
struct Frame {
  Vec3 x{1, 0, 0}, y{0, 1, 0}, z{0, 0, 1};

  /// A frame around a unit vector (Duff et al. 2017, "Building an orthonormal basis, revisited").
  static Frame FromZ(Vec3 n) {
    const float sign = std::copysign(1.0f, n.z);
    const float a = -1.0f / (sign + n.z);
    const float b = n.x * n.y * a;
    return {Vec3{1 + sign * n.x * n.x * a, sign * b, -sign * n.x},
            Vec3{b, sign + n.y * n.y * a, -n.y}, n};
  }
  [[nodiscard]] constexpr Vec3 ToLocal(Vec3 v) const { return {Dot(v, x), Dot(v, y), Dot(v, z)}; }
  [[nodiscard]] constexpr Vec3 ToWorld(Vec3 v) const { return x * v.x + y * v.y + z * v.z; }
};

}  // namespace lcgi
