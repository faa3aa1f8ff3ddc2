// The Embree 3 backend of RayTracer.
#include "lcgi/rt/raytracer.h"

#include <embree3/rtcore.h>

#include <cstddef>
#include <cstring>
#include <string>

#include "lcgi/util/error.h"

namespace lcgi {

// Our ray types are Embree's, byte for byte.
static_assert(sizeof(Ray) == sizeof(RTCRay) && offsetof(Ray, tfar) == offsetof(RTCRay, tfar) &&
              offsetof(Ray, flags) == offsetof(RTCRay, flags));
static_assert(sizeof(Hit) == sizeof(RTCHit) && offsetof(Hit, triangle) == offsetof(RTCHit, primID));
static_assert(sizeof(RayHit) == sizeof(RTCRayHit) &&
              offsetof(RayHit, hit) == offsetof(RTCRayHit, hit));
static_assert(sizeof(RayHit16) == sizeof(RTCRayHit16) &&
              offsetof(RayHit16, ngX) == offsetof(RTCRayHit16, hit) &&
              offsetof(RayHit16, triangle) == offsetof(RTCRayHit16, hit.primID));

struct RayTracer::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

namespace {
void ThrowOnError(RTCDevice device, const char* what) {
  const RTCError e = rtcGetDeviceError(device);
  if (e != RTC_ERROR_NONE)
    throw Error(std::string("Embree: ") + what + " failed (error " +
                std::to_string(static_cast<int>(e)) + ")");
}
RTCIntersectContext Context(bool coherent) {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags =
      coherent ? RTC_INTERSECT_CONTEXT_FLAG_COHERENT : RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
  return ctx;
}
}  // namespace

void RayHit16::Set(int i, const Ray& r) {
  orgX[i] = r.org.x, orgY[i] = r.org.y, orgZ[i] = r.org.z, tnear[i] = r.tnear;
  dirX[i] = r.dir.x, dirY[i] = r.dir.y, dirZ[i] = r.dir.z, time[i] = r.time;
  tfar[i] = r.tfar, mask[i] = r.mask, id[i] = r.id, flags[i] = r.flags;
  triangle[i] = kNoHit, geometry[i] = kNoHit, instance[i] = kNoHit;
}

RayTracer::RayTracer(const Scene& scene) : scene_(scene), impl_(std::make_unique<Impl>()) {
  impl_->device = rtcNewDevice(nullptr);
  if (!impl_->device) throw Error("Embree: cannot create a device");
  impl_->scene = rtcNewScene(impl_->device);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);
  rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_ROBUST);
  RTCGeometry geom = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, sizeof(Vec3), scene.positions.size()));
  auto* indices = static_cast<uint32_t*>(
      rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                              3 * sizeof(uint32_t), scene.triangles.size()));
  ThrowOnError(impl_->device, "allocating geometry buffers");
  std::memcpy(vertices, scene.positions.data(), scene.positions.size() * sizeof(Vec3));
  for (size_t t = 0; t < scene.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) indices[3 * t + k] = scene.triangles[t].v[k];
  rtcCommitGeometry(geom);
  rtcAttachGeometry(impl_->scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(impl_->scene);
  ThrowOnError(impl_->device, "building the BVH");
}

RayTracer::~RayTracer() = default;

void RayTracer::Intersect(RayHit& rh) const {
  RTCIntersectContext ctx = Context(false);
  rh.hit.triangle = kNoHit;
  rh.hit.geometry = kNoHit;
  rtcIntersect1(impl_->scene, &ctx, reinterpret_cast<RTCRayHit*>(&rh));
}

bool RayTracer::Occluded(const Ray& ray) const {
  RTCIntersectContext ctx = Context(false);
  Ray r = ray;
  rtcOccluded1(impl_->scene, &ctx, reinterpret_cast<RTCRay*>(&r));
  return r.tfar < 0;
}

void RayTracer::Intersect16(const int32_t valid[16], RayHit16& rays) const {
  RTCIntersectContext ctx = Context(true);
  rtcIntersect16(valid, impl_->scene, &ctx, reinterpret_cast<RTCRayHit16*>(&rays));
}

void RayTracer::Occluded16(const int32_t valid[16], RayHit16& rays) const {
  RTCIntersectContext ctx = Context(true);
  rtcOccluded16(valid, impl_->scene, &ctx, reinterpret_cast<RTCRay16*>(&rays));
}

void RayTracer::IntersectStream(std::span<RayHit> rays) const {
  RTCIntersectContext ctx = Context(false);
  for (RayHit& r : rays) r.hit.triangle = r.hit.geometry = kNoHit;
  rtcIntersect1M(impl_->scene, &ctx, reinterpret_cast<RTCRayHit*>(rays.data()),
                 static_cast<unsigned>(rays.size()), sizeof(RayHit));
}

void RayTracer::OccludedStream(std::span<Ray> rays) const {
  RTCIntersectContext ctx = Context(false);
  rtcOccluded1M(impl_->scene, &ctx, reinterpret_cast<RTCRay*>(rays.data()),
                static_cast<unsigned>(rays.size()), sizeof(Ray));
}

void RayTracer::Raw::Intersect16(const int32_t valid[16], RayHit16& rays) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  rtcIntersect16(valid, tracer.impl_->scene, &ctx, reinterpret_cast<RTCRayHit16*>(&rays));
}

void RayTracer::Raw::Occluded16(const int32_t valid[16], RayHit16& rays) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  rtcOccluded16(valid, tracer.impl_->scene, &ctx, reinterpret_cast<RTCRay16*>(&rays));
}

void RayTracer::Raw::Occluded1M(Ray* rays, unsigned count) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  rtcOccluded1M(tracer.impl_->scene, &ctx, reinterpret_cast<RTCRay*>(rays), count, sizeof(Ray));
}

float RayEpsilon(const Scene& scene) {
  const Bounds3 b = scene.Bounds();
  if (b.Empty()) return 1e-5f;
  // 8 float ulps of the largest coordinate: enough to leave the surface wherever the scene
  // lies, and no floor in metres, so that a scene a few micrometres wide is traced as one a
  // few metres wide (the offset scales with the scene).
  const float reach = MaxComponent(Max(Max(b.lower, -b.lower), Max(b.upper, -b.upper)));
  return std::max(1e-4f * b.Diagonal(), 8 * 0x1p-23f * reach);
}

}  // namespace lcgi
