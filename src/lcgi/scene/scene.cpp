#include "lcgi/scene/scene.h"

#include <cmath>
#include <cstring>
#include <string>

#include "lcgi/util/error.h"
#include "lcgi/util/rng.h"

namespace lcgi {

Bounds3 Scene::Bounds() const {
  Bounds3 b;
  for (const Vec3& p : positions) b.Extend(p);
  return b;
}

Vec3 Scene::GeometricNormal(uint32_t t) const {
  const Triangle& tri = triangles[t];
  const Vec3 p0 = positions[tri.v[0]], p1 = positions[tri.v[1]], p2 = positions[tri.v[2]];
  return Normalize(Cross(p1 - p0, p2 - p0));
}

Vec3 Scene::ShadingNormal(uint32_t t, float u, float v) const {
  const Vec3 ng = GeometricNormal(t);
  if (normals.empty()) return ng;
  const Triangle& tri = triangles[t];
  Vec3 n =
      Normalize(normals[tri.v[0]] * (1 - u - v) + normals[tri.v[1]] * u + normals[tri.v[2]] * v);
  if (!IsFinite(n) || LengthSquared(n) == 0) return ng;
  return Dot(n, ng) < 0 ? -n : n;
}

float Scene::TriangleArea(uint32_t t) const {
  const Triangle& tri = triangles[t];
  const Vec3 p0 = positions[tri.v[0]], p1 = positions[tri.v[1]], p2 = positions[tri.v[2]];
  return 0.5f * Length(Cross(p1 - p0, p2 - p0));
}

Rgb Scene::TexturedAlbedo(const Material& m, uint32_t t, float u, float v) const {
  if (uvs.empty()) return m.albedo * m.albedoTexture->Sample({});
  const Triangle& tri = triangles[t];
  const TexCoord a = uvs[tri.v[0]], b = uvs[tri.v[1]], c = uvs[tri.v[2]];
  const float w = 1 - u - v;
  return m.albedo *
         m.albedoTexture->Sample({w * a.s + u * b.s + v * c.s, w * a.t + u * b.t + v * c.t});
}

uint64_t Scene::GeometryHash() const {
  uint64_t h = 0xcbf29ce484222325ull;
  h = HashBytes(h, positions.data(), positions.size() * sizeof(Vec3));
  h = HashBytes(h, normals.data(), normals.size() * sizeof(Vec3));
  h = HashBytes(h, triangles.data(), triangles.size() * sizeof(Triangle));
  bool textured = false;
  for (const Material& m : materials) {
    const float values[] = {m.albedo.r, m.albedo.g, m.albedo.b};
    h = HashBytes(h, values, sizeof(values));
    // Textures and texture coordinates only where a texture is used: the hashes of scenes
    // without stay what they were (their caches stay valid), texture coordinates or not.
    if (m.albedoTexture) h = HashBytes(h, &m.albedoTexture->hash, sizeof(uint64_t));
    textured |= m.albedoTexture != nullptr;
  }
  if (textured) h = HashBytes(h, uvs.data(), uvs.size() * sizeof(TexCoord));
  return h;
}

namespace {
constexpr const char* kReach = "1e15 m of the origin in x, y and z";
}  // namespace

void Scene::Validate() const {
  const std::string where = name.empty() ? std::string("scene") : name;
  if (triangles.empty()) throw Error(where + ": the scene has no triangles");
  for (size_t i = 0; i < positions.size(); ++i) {
    if (!IsFinite(positions[i]))
      throw Error(where + ": vertex " + std::to_string(i) + " is not finite (NaN or infinity)");
    if (!WithinReach(positions[i]))
      throw Error(where + ": vertex " + std::to_string(i) + " lies beyond " + kReach);
  }
  for (size_t i = 0; i < triangles.size(); ++i) {
    for (uint32_t v : triangles[i].v)
      if (v >= positions.size())
        throw Error(where + ": triangle " + std::to_string(i) + " references vertex " +
                    std::to_string(v) + " of " + std::to_string(positions.size()));
    if (triangles[i].material >= materials.size())
      throw Error(where + ": triangle " + std::to_string(i) + " has no material");
  }
  for (const Material& m : materials) {
    for (int c = 0; c < 3; ++c)
      if (!(m.albedo[c] >= 0 && m.albedo[c] <= 1))
        throw Error(where + ": material '" + m.name + "': albedo must be in [0, 1]");
    const Texture* tex = m.albedoTexture.get();
    if (tex && (tex->width <= 0 || tex->height <= 0 ||
                tex->srgb.size() != size_t{3} * tex->width * tex->height))
      throw Error(where + ": material '" + m.name + "': its texture has no texels");
  }
  if (!uvs.empty() && uvs.size() != positions.size())
    throw Error(where + ": " + std::to_string(uvs.size()) + " texture coordinates for " +
                std::to_string(positions.size()) + " vertices");
  for (size_t i = 0; i < uvs.size(); ++i)
    if (!std::isfinite(uvs[i].s) || !std::isfinite(uvs[i].t))
      throw Error(where + ": the texture coordinates of vertex " + std::to_string(i) +
                  " are not finite");
  if (!WithinReach(camera.position))
    throw Error(where + ": camera.position: must be finite and within " + kReach);
  if (!WithinReach(camera.target))
    throw Error(where + ": camera.target: must be finite and within " + kReach);
  if (LengthSquared(camera.target - camera.position) == 0)
    throw Error(where + ": camera: the camera looks at its own position");
  if (animation.enabled && !(WithinReach(animation.from) && WithinReach(animation.to)))
    throw Error(where + ": animation: the light's path must be finite and within " + kReach);
  ValidateLights(lights, where);
}

void ValidateLights(std::span<const Light> lights, const std::string& where) {
  for (size_t i = 0; i < lights.size(); ++i) {
    const Light& l = lights[i];
    const std::string field = where + ": lights[" + std::to_string(i) + "]";
    if (!IsFinite(l.position)) throw Error(field + ".position: not finite");
    if (!WithinReach(l.position)) throw Error(field + ".position: lies beyond " + kReach);
    for (int c = 0; c < 3; ++c)
      if (!(l.intensity[c] >= 0 && l.intensity[c] <= kMaxIntensity))
        throw Error(field + ".intensity: must be finite, non-negative and at most 1e30 W/sr");
    if (l.type == LightType::kSpot && !(std::abs(Length(l.direction) - 1) < 1e-3f))
      throw Error(field + ".direction: must be a non-zero vector");
  }
}

namespace {
Vec3 RotateAbout(Vec3 v, Vec3 axis, float angle) {
  // Rodrigues' rotation formula.
  const Vec3 k = Normalize(axis);
  const float c = std::cos(angle), s = std::sin(angle);
  return v * c + Cross(k, v) * s + k * (Dot(k, v) * (1 - c));
}
}  // namespace

std::vector<Light> LightsAt(const Scene& scene, float t) {
  std::vector<Light> lights = scene.lights;
  const LightAnimation& a = scene.animation;
  if (!a.enabled || a.light < 0 || a.light >= static_cast<int>(lights.size())) return lights;
  Light& l = lights[a.light];
  const float s = 0.5f + 0.5f * std::sin(2 * kPi * t / a.period);
  l.position = a.from + (a.to - a.from) * s;
  if (a.turnPeriod != 0)
    l.direction = Normalize(RotateAbout(a.baseDirection, a.turnAxis, 2 * kPi * t / a.turnPeriod));
  return lights;
}

}  // namespace lcgi
