// The scene model: one static triangle soup with materials, a camera and dynamic real lights.
#pragma once

#include <cmath>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "lcgi/scene/texture.h"
#include "lcgi/util/math.h"

namespace lcgi {

/// Arauna-style material: Lambertian diffuse, optional Phong specular and emission.
struct Material {
  Rgb albedo{0.8f};  ///< diffuse reflectance rho in [0, 1], RGB (MTL Kd)
  /// Diffuse texture (MTL map_Kd, glTF baseColorTexture), or none: the reflectance at a point is
  /// then albedo times the texture at its texture coordinates (Scene::Albedo).
  std::shared_ptr<const Texture> albedoTexture;
  Rgb specular{0.0f};   ///< Phong specular reflectance in [0, 1] (MTL Ks); 0 = none
  float shininess = 0;  ///< Phong exponent (MTL Ns)
  Rgb emission{0.0f};   ///< emitted radiance, W/(m^2 sr), RGB (MTL Ke)
  std::string name;
};

/// One triangle: vertex indices (counter-clockwise seen from the front) and a material index.
struct Triangle {
  uint32_t v[3] = {0, 0, 0};
  uint32_t material = 0;
};

enum class LightType : uint8_t { kPoint, kSpot };

/// The largest |coordinate| of a vertex, light or camera, m: Embree refuses rays whose origin
/// lies beyond about 1.8e18 (an assertion that aborts), and squared distances overflow float
/// near 1.8e19.
inline constexpr float kMaxCoordinate = 1e15f;
/// The largest intensity of a light, W/sr: its power 4 pi I and the VPLs' sums of it stay
/// finite in float.
inline constexpr float kMaxIntensity = 1e30f;

/// |x|, |y|, |z| at most kMaxCoordinate (false for NaN and infinities).
inline bool WithinReach(Vec3 p) {
  return std::abs(p.x) <= kMaxCoordinate && std::abs(p.y) <= kMaxCoordinate &&
         std::abs(p.z) <= kMaxCoordinate;
}

/// A real light. Point: I(w) = intensity. Spot: I(w) = intensity * max(0, dot(w, direction))
/// (the thesis' 180-degree cosine fall-off), optionally cut off outside a narrower cone.
struct Light {
  LightType type = LightType::kPoint;
  Vec3 position{0, 0, 0};
  Vec3 direction{0, -1, 0};  ///< spot axis, unit length
  Rgb intensity{1.0f};       ///< radiant intensity (on the axis for a spot), W/sr, RGB
  float cosCutoff = -1;      ///< spot only: no emission where dot(w, axis) < cosCutoff; -1 = none
  /// Radiant intensity towards unit direction w, W/sr, RGB.
  [[nodiscard]] Rgb IntensityTowards(Vec3 w) const {
    if (type == LightType::kPoint) return intensity;
    const float c = Dot(w, direction);
    return (c > 0 && c >= cosCutoff) ? intensity * c : Rgb{};
  }
  /// Total emitted power, W, RGB: 4 pi I for a point light, pi I0 for a 180-degree cosine spot.
  [[nodiscard]] Rgb Power() const {
    if (type == LightType::kPoint) return intensity * (4 * kPi);
    const float c = std::max(0.0f, cosCutoff);
    return intensity * (kPi * (1 - c * c));
  }
};

/// The thesis' light path (§5.1): position follows sin between two points, direction turns
/// about an axis. Pose at time t (seconds): p = mix(from, to, 0.5 + 0.5 sin(2 pi t / period)),
/// direction = baseDirection rotated by 2 pi t / turnPeriod about turnAxis.
struct LightAnimation {
  bool enabled = false;
  int light = 0;  ///< index of the animated light
  Vec3 from{0, 0, 0}, to{0, 0, 0};
  float period = 10;  ///< s, of the position's sine
  Vec3 turnAxis{0, 1, 0};
  float turnPeriod = 10;  ///< s, of one full turn of the direction; 0 = no turn
  Vec3 baseDirection{0, -1, 0};
};

/// Pinhole camera: pixel (i, j) looks through ((i+0.5)/W, (j+0.5)/H), row 0 at the top.
struct Camera {
  Vec3 position{0, 0, 5};
  Vec3 target{0, 0, 0};
  Vec3 up{0, 1, 0};
  float fovYDeg = 45;  ///< vertical field of view, degrees
};

/// A static triangle scene. Positions and normals are in world space.
struct Scene {
  std::string name;             ///< scene name or file, for messages
  std::vector<Vec3> positions;  ///< vertex positions
  std::vector<Vec3> normals;    ///< per-vertex shading normals; empty = flat shading
  std::vector<TexCoord> uvs;    ///< per-vertex texture coordinates; empty = none (all 0)
  std::vector<Triangle> triangles;
  std::vector<Material> materials;
  std::vector<Light> lights;
  LightAnimation animation;
  Camera camera;

  [[nodiscard]] Bounds3 Bounds() const;
  /// Geometric (unit) normal of triangle t, from its winding.
  [[nodiscard]] Vec3 GeometricNormal(uint32_t t) const;
  /// Shading normal of triangle t at barycentrics (u, v) (Embree convention: p = (1-u-v) p0 +
  /// u p1 + v p2), facing the same side as the geometric normal.
  [[nodiscard]] Vec3 ShadingNormal(uint32_t t, float u, float v) const;
  /// Diffuse reflectance of triangle t at barycentrics (u, v): its material's albedo, times the
  /// material's texture at the interpolated texture coordinates where it has one.
  [[nodiscard]] Rgb Albedo(uint32_t t, float u, float v) const {
    return Albedo(materials[triangles[t].material], t, u, v);
  }
  /// The same with triangle t's material m at hand (the renderer keeps it per triangle).
  [[nodiscard]] Rgb Albedo(const Material& m, uint32_t t, float u, float v) const {
    return m.albedoTexture ? TexturedAlbedo(m, t, u, v) : m.albedo;
  }
  /// Albedo's textured case (m has a texture).
  [[nodiscard]] Rgb TexturedAlbedo(const Material& m, uint32_t t, float u, float v) const;
  /// Surface area of triangle t, m^2.
  [[nodiscard]] float TriangleArea(uint32_t t) const;
  /// 64-bit hash of everything that affects the pre-process: geometry, materials (not lights,
  /// not the camera).
  [[nodiscard]] uint64_t GeometryHash() const;
  /// Checks the scene is usable (finite positions within kMaxCoordinate, valid indices, albedo
  /// in range, usable lights: ValidateLights); throws Error naming the first problem.
  void Validate() const;
};

/// Throws Error naming `where`, the light ("lights[1]") and the field when a light cannot be
/// rendered: a position that is not finite or beyond kMaxCoordinate, an intensity that is
/// negative, not finite or above kMaxIntensity, a spot without a unit direction.
void ValidateLights(std::span<const Light> lights, const std::string& where);

/// The pose of the animated light at time t (seconds); the other lights unchanged.
[[nodiscard]] std::vector<Light> LightsAt(const Scene& scene, float t);

}  // namespace lcgi
