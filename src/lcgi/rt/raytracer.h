// Ray casting against a static scene. The wrapper over Embree 3: the only code of lcgi that
// includes <embree3/rtcore.h>. The ray structures below have Embree's exact byte layout
// (checked with static_asserts in raytracer.cpp), so rays pass to Embree without a copy.
#pragma once

#include <cstdint>
#include <memory>
#include <span>

#include "lcgi/scene/scene.h"

namespace lcgi {

inline constexpr uint32_t kNoHit = 0xffffffffu;

/// One ray; layout of RTCRay (48 bytes). The ray is the segment org + t dir, t in [tnear, tfar].
struct alignas(16) Ray {
  Vec3 org;
  float tnear = 0;
  Vec3 dir;
  float time = 0;
  float tfar = kInfinity;  ///< on return of an occlusion query: -infinity when occluded
  uint32_t mask = 0xffffffffu;
  uint32_t id = 0;
  uint32_t flags = 0;
};
static_assert(sizeof(Ray) == 48);

/// The hit of a ray; layout of RTCHit (32 bytes).
struct alignas(16) Hit {
  Vec3 ng;  ///< unnormalised geometric normal
  float u = 0, v = 0;
  uint32_t triangle = kNoHit;  ///< primID: triangle index in Scene::triangles, kNoHit on a miss
  uint32_t geometry = kNoHit;
  uint32_t instance = kNoHit;
};
static_assert(sizeof(Hit) == 32);

/// Ray and hit together; layout of RTCRayHit (80 bytes).
struct alignas(16) RayHit {
  Ray ray;
  Hit hit;
};
static_assert(sizeof(RayHit) == 80);

/// 16 rays in structure-of-arrays form with their hits; layout of RTCRayHit16 (1280 bytes).
struct alignas(64) RayHit16 {
  float orgX[16], orgY[16], orgZ[16], tnear[16];
  float dirX[16], dirY[16], dirZ[16], time[16];
  float tfar[16];
  uint32_t mask[16], id[16], flags[16];
  float ngX[16], ngY[16], ngZ[16], u[16], v[16];
  uint32_t triangle[16], geometry[16], instance[16];

  /// Stores ray i (and resets its hit).
  void Set(int i, const Ray& r);
};
static_assert(sizeof(RayHit16) == 1280);

/// A ray tracer over one static scene (a BVH built once). Queries are thread-safe.
class RayTracer {
 public:
  /// Builds the BVH. The scene must outlive the tracer (it is kept by reference).
  explicit RayTracer(const Scene& scene);
  ~RayTracer();
  RayTracer(const RayTracer&) = delete;
  RayTracer& operator=(const RayTracer&) = delete;

  /// Closest hit of one ray; rh.hit.triangle == kNoHit on a miss, else rh.ray.tfar is the distance.
  void Intersect(RayHit& rh) const;
  /// True when anything lies on the segment [tnear, tfar] of the ray.
  [[nodiscard]] bool Occluded(const Ray& ray) const;

  /// Closest hits of up to 16 coherent rays; valid[i] == -1 marks ray i active, 0 inactive.
  /// valid must be 64-byte aligned. Embree writes the hit fields only of the rays that hit:
  /// set geometry[i] (and triangle[i], if that is what you test) to kNoHit beforehand
  /// (RayHit16::Set does). Directions need not be unit length; tfar is then in units of |dir|.
  void Intersect16(const int32_t valid[16], RayHit16& rays) const;
  /// Occlusion of up to 16 coherent rays; on return tfar[i] == -infinity where occluded.
  /// valid must be 64-byte aligned; only the ray fields are read.
  void Occluded16(const int32_t valid[16], RayHit16& rays) const;

  /// Closest hits of a stream of incoherent rays (Embree's rtcIntersect1M).
  void IntersectStream(std::span<RayHit> rays) const;
  /// Occlusion of a stream of incoherent rays (rtcOccluded1M); tfar = -infinity where occluded.
  void OccludedStream(std::span<Ray> rays) const;

  /// The scene the tracer was built from.
  [[nodiscard]] const Scene& scene() const { return scene_; }

  /// For benchmarks: raw Embree calls on rays already in Embree's layout, no wrapper logic.
  struct Raw {
    const RayTracer& tracer;
    void Intersect16(const int32_t valid[16], RayHit16& rays) const;
    void Occluded16(const int32_t valid[16], RayHit16& rays) const;
    void Occluded1M(Ray* rays, unsigned count) const;
  };
  [[nodiscard]] Raw raw() const { return Raw{*this}; }

 private:
  struct Impl;
  const Scene& scene_;
  std::unique_ptr<Impl> impl_;
};

/// Offset for secondary rays leaving a surface at p: a distance relative to the scene's scale
/// (1e-4 of the bounding box diagonal, at least 8 float ulps of the largest coordinate).
/// Walks all vertices: call it once.
[[nodiscard]] float RayEpsilon(const Scene& scene);

}  // namespace lcgi
