#include "lcgi/render/renderer.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <string>

#include "lcgi/render/camera.h"
#include "lcgi/util/error.h"
#include "lcgi/util/rng.h"

#if defined(__x86_64__) || defined(__i386__)
#include <x86intrin.h>
#endif

namespace lcgi {

namespace {

/// A cheap monotonic tick count for the per-stage timers (the time-stamp counter on x86,
/// invariant on every CPU this runs on; nanoseconds elsewhere). Converted to seconds by
/// calibrating against steady_clock over the whole render. Read a few times per tile only.
inline uint64_t Ticks() {
#if defined(__x86_64__) || defined(__i386__)
  return __rdtsc();
#else
  return static_cast<uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
#endif
}

constexpr int kPacket = 16;  ///< rays per packet: a 4 x 4 block of pixels
constexpr int kPacketSide = 4;
constexpr int kMaxTile = 16;
constexpr int kMaxLanes = kMaxTile * kMaxTile;    ///< pixels of the largest tile
constexpr int kMaxPackets = kMaxLanes / kPacket;  ///< packets of the largest tile

/// Largest divisor of n not above sqrt(n): the strata grid is (n / rows) x rows.
int StrataRows(int n) {
  int rows = 1;
  for (int r = 1; r * r <= n; ++r)
    if (n % r == 0) rows = r;
  return rows;
}

/// Everything a tile needs, resolved once per frame.
struct FrameContext {
  const Scene& scene;
  const RayTracer& tracer;
  std::span<const Renderer::TriangleShading> triangles;  ///< per-triangle shading data
  PinholeCamera camera;
  std::span<const Light> lights;
  const RenderOptions& options;
  const IndirectLight* indirect;
  float epsilon;
  bool direct;           ///< add emission and direct light
  bool indirectOn;       ///< call the IndirectLight
  int strataX, strataY;  ///< the spp strata grid
  float invWidth, invHeight, invSpp;
};

/// Per-tile counters, added to the frame totals once per tile.
struct TileCounters {
  uint64_t primary = 0, shadow = 0, indirect = 0, total = 0;
  uint64_t primaryRays = 0, shadowRays = 0;
};

static_assert(sizeof(Renderer::TriangleShading) == 16);

/// One tile's working set, reused from tile to tile by a thread. Lane i of the tile is lane
/// i % 16 of packet i / 16; packet k covers the 4 x 4 pixel block number k of the tile in
/// row-major block order. Per-lane data are structure-of-arrays so the arithmetic vectorises.
/// About 60 KiB: the primary and shadow packets (2 x 20 KiB) and the lanes (256 x 80 B).
struct alignas(64) TileWork {
  RayHit16 primary[kMaxPackets];
  PacketMask valid[kMaxPackets];
  RayHit16 shadow[kMaxPackets];
  PacketMask shadowValid[kMaxPackets];
  // Surface at each lane's primary hit (unit normals towards the viewer).
  alignas(64) float px[kMaxLanes], py[kMaxLanes], pz[kMaxLanes];
  alignas(64) float nx[kMaxLanes], ny[kMaxLanes], nz[kMaxLanes];  ///< shading normal
  alignas(64) float gx[kMaxLanes], gy[kMaxLanes], gz[kMaxLanes];  ///< geometric normal
  alignas(64) float vx[kMaxLanes], vy[kMaxLanes], vz[kMaxLanes];  ///< towards the camera
  alignas(64) int32_t hit[kMaxLanes];                             ///< -1 hit, 0 miss/outside
  alignas(64) float ar[kMaxLanes], ag[kMaxLanes], ab[kMaxLanes];  ///< albedo rho
  const Material* material[kMaxLanes];
  bool anySpecular = false;  ///< some hit has a material with a Phong term
  // One light's contribution before the shadow test.
  alignas(64) float factor[kMaxLanes];  ///< falloff * cos(theta) / d^2, 1/m^2
  alignas(64) float wx[kMaxLanes], wy[kMaxLanes], wz[kMaxLanes];  ///< unit, towards the light
  alignas(64) float ox[kMaxLanes], oy[kMaxLanes], oz[kMaxLanes];  ///< shadow ray origin
  alignas(64) float dx[kMaxLanes], dy[kMaxLanes], dz[kMaxLanes];  ///< shadow ray direction
  alignas(64) float tfar[kMaxLanes];                              ///< shadow ray length
  alignas(64) int32_t lit[kMaxLanes];  ///< -1 when the light reaches the lane unless blocked
  uint16_t shadowLane[kMaxLanes];      ///< compacted shadow ray k belongs to lane shadowLane[k]
  // Radiance of this sample, W/(m^2 sr).
  alignas(64) float lr[kMaxLanes], lg[kMaxLanes], lb[kMaxLanes];
  // The tile's accumulated pixels, row-major tileSize x tileSize.
  Rgb acc[kMaxLanes];
};

void Append(RayPackets& packets, const RayHit16& rays, const PacketMask& valid) {
  packets.rays.push_back(rays);
  packets.valid.push_back(valid);
}

int ActiveCount(const int32_t valid[kPacket]) {
  int n = 0;
  for (int i = 0; i < kPacket; ++i) n += valid[i] != 0;
  return n;
}

/// Camera rays for packet k of the tile at (tx0, ty0) (the pinhole of scene.h, PinholeCamera).
[[gnu::noinline]] void GeneratePrimary(const FrameContext& f, TileWork& w, int k, int tx0, int ty0,
                                       int sample) {
  const RenderOptions& o = f.options;
  const int blocksPerRow = o.tileSize / kPacketSide;
  const int x0 = tx0 + (k % blocksPerRow) * kPacketSide;
  const int y0 = ty0 + (k / blocksPerRow) * kPacketSide;
  RayHit16& r = w.primary[k];
  alignas(64) float ox[kPacket], oy[kPacket];
  if (o.spp == 1) {
    for (int l = 0; l < kPacket; ++l) ox[l] = 0.5f, oy[l] = 0.5f;
  } else {
    // Stratified jitter: sample s sits in stratum (s % strataX, s / strataX) of the pixel, at a
    // random offset in it drawn from a hash of (seed, pixel, sample), so renders repeat exactly.
    const float cx = static_cast<float>(sample % f.strataX),
                cy = static_cast<float>(sample / f.strataX);
    for (int l = 0; l < kPacket; ++l) {
      const auto px = static_cast<uint64_t>(x0 + l % kPacketSide);
      const auto py = static_cast<uint64_t>(y0 + l / kPacketSide);
      const uint64_t h =
          Mix64((uint64_t{o.seed} << 32) ^ (py << 16 | px) ^ (static_cast<uint64_t>(sample) << 40));
      ox[l] = (cx + static_cast<float>(h & 0xffffffu) * 0x1p-24f) / static_cast<float>(f.strataX);
      oy[l] = (cy + static_cast<float>((h >> 24) & 0xffffffu) * 0x1p-24f) /
              static_cast<float>(f.strataY);
    }
  }
  const PinholeCamera& c = f.camera;
  const float sx = 2 * c.tanHalfY * c.aspect * f.invWidth, sy = 2 * c.tanHalfY * f.invHeight;
  for (int l = 0; l < kPacket; ++l) {
    // Direction(sx, sy) of PinholeCamera, written out so the 16 lanes vectorise.
    const float x = (static_cast<float>(x0 + l % kPacketSide) + ox[l]) * sx - c.tanHalfY * c.aspect;
    const float y = c.tanHalfY - (static_cast<float>(y0 + l / kPacketSide) + oy[l]) * sy;
    const float dx = c.forward.x + c.right.x * x + c.up.x * y;
    const float dy = c.forward.y + c.right.y * x + c.up.y * y;
    const float dz = c.forward.z + c.right.z * x + c.up.z * y;
    const float inv = 1 / std::sqrt(dx * dx + dy * dy + dz * dz);
    r.dirX[l] = dx * inv, r.dirY[l] = dy * inv, r.dirZ[l] = dz * inv;
    r.orgX[l] = c.origin.x, r.orgY[l] = c.origin.y, r.orgZ[l] = c.origin.z;
    r.tnear[l] = 0, r.time[l] = 0, r.tfar[l] = kInfinity;
    r.mask[l] = 0xffffffffu, r.id[l] = static_cast<uint32_t>(l), r.flags[l] = 0;
    r.triangle[l] = kNoHit, r.geometry[l] = kNoHit, r.instance[l] = kNoHit;
    w.valid[k].lanes[l] =
        (x0 + l % kPacketSide < o.width && y0 + l / kPacketSide < o.height) ? -1 : 0;
  }
}

/// The surfaces at the primary hits, and the sample's radiance started with emission or the
/// background.
void UnpackHits(const FrameContext& f, TileWork& w, int lanes) {
  // Gathers per triangle (scalar).
  w.anySpecular = false;
  for (int i = 0; i < lanes; ++i) {
    const RayHit16& r = w.primary[i / kPacket];
    const int l = i % kPacket;
    const uint32_t t = r.triangle[l];
    const bool hit = w.valid[i / kPacket].lanes[l] && t != kNoHit;
    w.hit[i] = hit ? -1 : 0;
    if (!hit) {
      w.nx[i] = w.ny[i] = w.gx[i] = w.gy[i] = 0, w.nz[i] = w.gz[i] = 1;
      w.ar[i] = w.ag[i] = w.ab[i] = 0;
      w.material[i] = nullptr;
      w.lr[i] = f.options.background.r, w.lg[i] = f.options.background.g;
      w.lb[i] = f.options.background.b;
      continue;
    }
    const Renderer::TriangleShading& info = f.triangles[t];
    const Vec3 ng = info.ng;  // == Scene::GeometricNormal(t)
    // Scene::ShadingNormal, which is the geometric normal on flat triangles.
    const Vec3 n =
        (info.material & Renderer::kSmooth) ? f.scene.ShadingNormal(t, r.u[l], r.v[l]) : ng;
    w.gx[i] = ng.x, w.gy[i] = ng.y, w.gz[i] = ng.z;
    w.nx[i] = n.x, w.ny[i] = n.y, w.nz[i] = n.z;
    const Material* m = &f.scene.materials[info.material & ~Renderer::kSmooth];
    w.material[i] = m;
    w.ar[i] = m->albedo.r, w.ag[i] = m->albedo.g, w.ab[i] = m->albedo.b;
    w.anySpecular |= !m->specular.IsBlack();
    const Rgb e = f.direct ? m->emission : Rgb{};
    w.lr[i] = e.r, w.lg[i] = e.g, w.lb[i] = e.b;
  }
  // Hit points, view directions and two-sided normals (vectorised).
  for (int k = 0; k < lanes / kPacket; ++k) {
    const RayHit16& r = w.primary[k];
    for (int l = 0; l < kPacket; ++l) {
      const int i = k * kPacket + l;
      const float dx = r.dirX[l], dy = r.dirY[l], dz = r.dirZ[l];
      const float tf = w.hit[i] ? r.tfar[l] : 0.0f;
      w.px[i] = r.orgX[l] + dx * tf, w.py[i] = r.orgY[l] + dy * tf, w.pz[i] = r.orgZ[l] + dz * tf;
      w.vx[i] = -dx, w.vy[i] = -dy, w.vz[i] = -dz;
      // Two-sided: turn both normals towards the viewer.
      const float sign = w.gx[i] * dx + w.gy[i] * dy + w.gz[i] * dz > 0 ? -1.0f : 1.0f;
      w.gx[i] *= sign, w.gy[i] *= sign, w.gz[i] *= sign;
      w.nx[i] *= sign, w.ny[i] *= sign, w.nz[i] *= sign;
    }
  }
}

/// Direct light of one light at every lane (thesis §3: direct light is ray traced): the
/// irradiance factor and shadow rays in SoA form, the shadow rays compacted into full packets
/// and traced, then diffuse + specular shading of the unblocked lanes.
void ShadeLight(const FrameContext& f, TileWork& w, int lanes, const Light& light, TileCounters& c,
                RayPackets* capture) {
  const uint64_t s0 = Ticks();
  const RenderOptions& o = f.options;
  const float lx = light.position.x, ly = light.position.y, lz = light.position.z;
  const bool spot = light.type == LightType::kSpot;
  const float ax = light.direction.x, ay = light.direction.y, az = light.direction.z;
  const float cosCutoff = light.cosCutoff;
  const float eps = f.epsilon, eps2 = eps * eps;
  for (int i = 0; i < lanes; ++i) {
    const float tx = lx - w.px[i], ty = ly - w.py[i], tz = lz - w.pz[i];
    const float d2 = tx * tx + ty * ty + tz * tz;
    const float inv = 1 / std::sqrt(d2);
    const float wx = tx * inv, wy = ty * inv, wz = tz * inv;
    const float cosTheta = w.nx[i] * wx + w.ny[i] * wy + w.nz[i] * wz;
    // I(w) / I0 of Light::IntensityTowards, w = -wi from the light to the point.
    const float cosAxis = -(ax * wx + ay * wy + az * wz);
    const float spotFalloff = ((cosAxis > 0) & (cosAxis >= cosCutoff)) ? cosAxis : 0.0f;
    const float falloff = spot ? spotFalloff : 1.0f;
    const float factor = falloff * cosTheta * (inv * inv);
    const bool ok = (w.hit[i] != 0) & (d2 > eps2) & (cosTheta > 0) & (factor > 0);
    w.factor[i] = factor;
    w.wx[i] = wx, w.wy[i] = wy, w.wz[i] = wz;
    // The shadow ray leaves the surface offset along the geometric normal.
    const float ox = w.px[i] + w.gx[i] * eps, oy = w.py[i] + w.gy[i] * eps;
    const float oz = w.pz[i] + w.gz[i] * eps;
    const float sx = lx - ox, sy = ly - oy, sz = lz - oz;
    const float len = std::sqrt(sx * sx + sy * sy + sz * sz);
    const float il = 1 / len;
    w.ox[i] = ox, w.oy[i] = oy, w.oz[i] = oz;
    w.dx[i] = sx * il, w.dy[i] = sy * il, w.dz[i] = sz * il;
    w.tfar[i] = std::max(0.0f, len - eps);
    w.lit[i] = ok ? -1 : 0;
  }
  if (o.shadows) {
    // Compact the lanes that need a shadow ray into dense packets.
    int count = 0;
    for (int i = 0; i < lanes; ++i) {
      w.shadowLane[count] = static_cast<uint16_t>(i);
      count += w.lit[i] != 0;
    }
    const int packets = (count + kPacket - 1) / kPacket;
    for (int k = 0; k < packets; ++k) {
      RayHit16& r = w.shadow[k];
      int32_t* valid = w.shadowValid[k].lanes;
      for (int l = 0; l < kPacket; ++l) {
        const int j = k * kPacket + l;
        const int i = w.shadowLane[j < count ? j : 0];
        r.orgX[l] = w.ox[i], r.orgY[l] = w.oy[i], r.orgZ[l] = w.oz[i];
        r.dirX[l] = w.dx[i], r.dirY[l] = w.dy[i], r.dirZ[l] = w.dz[i];
        r.tnear[l] = 0, r.time[l] = 0, r.tfar[l] = w.tfar[i];
        r.mask[l] = 0xffffffffu, r.id[l] = static_cast<uint32_t>(l), r.flags[l] = 0;
        valid[l] = j < count ? -1 : 0;
      }
      if (capture) Append(*capture, r, w.shadowValid[k]);
      f.tracer.Occluded16(valid, r);
    }
    // Blocked lanes get no light.
    for (int j = 0; j < count; ++j)
      if (w.shadow[j / kPacket].tfar[j % kPacket] < 0) w.lit[w.shadowLane[j]] = 0;
    c.shadowRays += static_cast<uint64_t>(count);
  }
  c.shadow += Ticks() - s0;

  // Lambert: L += rho / pi * E, E = I0 * factor (W/m^2) (vectorised).
  const float ir = light.intensity.r, ig = light.intensity.g, ib = light.intensity.b;
  for (int i = 0; i < lanes; ++i) {
    const float k = w.lit[i] ? w.factor[i] * (1 / kPi) : 0.0f;
    w.lr[i] += ir * w.ar[i] * k, w.lg[i] += ig * w.ag[i] * k, w.lb[i] += ib * w.ab[i] * k;
  }
  if (!o.specular || !w.anySpecular) return;
  for (int i = 0; i < lanes; ++i) {
    if (!w.lit[i] || w.material[i]->specular.IsBlack()) continue;
    // Normalised Phong (Lafortune and Willems 1994): ks (s + 2) / (2 pi) cos^s(alpha), alpha
    // between the mirror direction of wi and the view direction.
    const Material& m = *w.material[i];
    const Vec3 n{w.nx[i], w.ny[i], w.nz[i]}, wi{w.wx[i], w.wy[i], w.wz[i]};
    const Vec3 r = n * (2 * Dot(n, wi)) - wi;
    const float cosAlpha = r.x * w.vx[i] + r.y * w.vy[i] + r.z * w.vz[i];
    if (cosAlpha <= 0) continue;
    const float spec =
        w.factor[i] * (m.shininess + 2) / (2 * kPi) * std::pow(cosAlpha, m.shininess);
    w.lr[i] += ir * m.specular.r * spec;
    w.lg[i] += ig * m.specular.g * spec;
    w.lb[i] += ib * m.specular.b * spec;
  }
}

/// Indirect light from the plug at every hit: rho * E_ind / pi (thesis §3.3), 16 at a time.
void ShadeIndirect(const FrameContext& f, TileWork& w, int lanes) {
  for (int base = 0; base < lanes; base += kPacket) {
    Vec3 ps[kPacket], ns[kPacket];
    Rgb e[kPacket];
    int idx[kPacket];
    int count = 0;
    for (int i = base; i < base + kPacket; ++i)
      if (w.hit[i]) {
        ps[count] = {w.px[i], w.py[i], w.pz[i]};
        ns[count] = {w.nx[i], w.ny[i], w.nz[i]};
        idx[count++] = i;
      }
    if (count == 0) continue;
    f.indirect->IrradianceBatch(std::span<const Vec3>(ps, count), std::span<const Vec3>(ns, count),
                                std::span<Rgb>(e, count));
    for (int k = 0; k < count; ++k) {
      const int i = idx[k];
      w.lr[i] += w.ar[i] * e[k].r * (1 / kPi);
      w.lg[i] += w.ag[i] * e[k].g * (1 / kPi);
      w.lb[i] += w.ab[i] * e[k].b * (1 / kPi);
    }
  }
}

/// Renders one tile: for each sample, primary packets, hits, each light, indirect, then the
/// box filter into the tile's pixels.
void RenderTile(const FrameContext& f, TileWork& w, int tx0, int ty0, TileCounters& c,
                RayCapture* capture) {
  const RenderOptions& o = f.options;
  const int tile = o.tileSize;
  const int packets = (tile / kPacketSide) * (tile / kPacketSide);
  const int lanes = packets * kPacket;
  std::fill(w.acc, w.acc + tile * tile, Rgb{});
  for (int sample = 0; sample < o.spp; ++sample) {
    const uint64_t t0 = Ticks();
    for (int k = 0; k < packets; ++k) {
      GeneratePrimary(f, w, k, tx0, ty0, sample);
      if (ActiveCount(w.valid[k].lanes) == 0) continue;  // block outside the image
      if (capture) Append(capture->primary, w.primary[k], w.valid[k]);
      f.tracer.Intersect16(w.valid[k].lanes, w.primary[k]);
      c.primaryRays += static_cast<uint64_t>(ActiveCount(w.valid[k].lanes));
    }
    c.primary += Ticks() - t0;
    UnpackHits(f, w, lanes);
    if (f.direct)
      for (const Light& light : f.lights)
        ShadeLight(f, w, lanes, light, c, capture ? &capture->shadow : nullptr);
    if (f.indirectOn) {
      const uint64_t i0 = Ticks();
      ShadeIndirect(f, w, lanes);
      c.indirect += Ticks() - i0;
    }
    const int blocksPerRow = tile / kPacketSide;
    for (int i = 0; i < lanes; ++i) {
      const int k = i / kPacket, l = i % kPacket;
      const int x = (k % blocksPerRow) * kPacketSide + l % kPacketSide;
      const int y = (k / blocksPerRow) * kPacketSide + l / kPacketSide;
      w.acc[y * tile + x] += Rgb{w.lr[i], w.lg[i], w.lb[i]} * f.invSpp;
    }
  }
}

}  // namespace

uint64_t RayPackets::RayCount() const {
  uint64_t n = 0;
  for (const PacketMask& m : valid) n += static_cast<uint64_t>(ActiveCount(m.lanes));
  return n;
}

void ValidateRenderOptions(const RenderOptions& o) {
  constexpr int kMaxSize = 16384;
  if (o.width < 1 || o.width > kMaxSize)
    throw Error("width: " + std::to_string(o.width) + " is not in [1, 16384]");
  if (o.height < 1 || o.height > kMaxSize)
    throw Error("height: " + std::to_string(o.height) + " is not in [1, 16384]");
  if (o.spp < 1 || o.spp > 65536)
    throw Error("spp: " + std::to_string(o.spp) + " is not in [1, 65536]");
  if (o.tileSize != 8 && o.tileSize != 16)
    throw Error("tile size: " + std::to_string(o.tileSize) + " is not 8 or 16");
}

Renderer::Renderer(const RayTracer& tracer)
    : tracer_(tracer), scene_(tracer.scene()), epsilon_(RayEpsilon(tracer.scene())) {
  triangles_.resize(scene_.triangles.size());
  for (size_t t = 0; t < scene_.triangles.size(); ++t) {
    const Vec3 ng = scene_.GeometricNormal(static_cast<uint32_t>(t));
    // Scene::ShadingNormal interpolates the vertex normals; where all three are the geometric
    // normal (or all its opposite) the interpolation gives the geometric normal, so skip it.
    bool flat = true;
    if (!scene_.normals.empty()) {
      int agree = 0, oppose = 0;
      for (uint32_t v : scene_.triangles[t].v) {
        const float c = Dot(Normalize(scene_.normals[v]), ng);
        agree += c > 1 - 1e-6f;
        oppose += c < -(1 - 1e-6f);
      }
      flat = agree == 3 || oppose == 3;
    }
    triangles_[t] = {ng, scene_.triangles[t].material | (flat ? 0u : kSmooth)};
  }
}

Image Renderer::Render(const Camera& camera, std::span<const Light> lights,
                       const RenderOptions& options, const IndirectLight* indirect,
                       RenderStats* stats) const {
  Image image;
  RenderImpl(image, camera, lights, options, indirect, stats, nullptr);
  return image;
}

void Renderer::RenderInto(Image& image, const Camera& camera, std::span<const Light> lights,
                          const RenderOptions& options, const IndirectLight* indirect,
                          RenderStats* stats) const {
  RenderImpl(image, camera, lights, options, indirect, stats, nullptr);
}

RayCapture Renderer::CaptureRays(const Camera& camera, std::span<const Light> lights,
                                 const RenderOptions& options) const {
  Image image;
  RayCapture capture;
  RenderImpl(image, camera, lights, options, nullptr, nullptr, &capture);
  return capture;
}

void Renderer::RenderImpl(Image& image, const Camera& camera, std::span<const Light> lights,
                          const RenderOptions& options, const IndirectLight* indirect,
                          RenderStats* stats, RayCapture* capture) const {
  ValidateRenderOptions(options);
  const auto wallStart = std::chrono::steady_clock::now();
  const uint64_t tickStart = Ticks();
  if (image.width != options.width || image.height != options.height)
    image = Image(options.width, options.height);

  const int rows = StrataRows(options.spp);
  const FrameContext frame{scene_,
                           tracer_,
                           triangles_,
                           PinholeCamera::From(camera, options.width, options.height),
                           lights,
                           options,
                           indirect,
                           epsilon_,
                           options.terms != LightingTerms::kIndirectOnly,
                           indirect != nullptr && options.terms != LightingTerms::kDirectOnly,
                           options.spp / rows,
                           rows,
                           1.0f / static_cast<float>(options.width),
                           1.0f / static_cast<float>(options.height),
                           1.0f / static_cast<float>(options.spp)};

  const int tile = options.tileSize;
  const int tilesX = (options.width + tile - 1) / tile;
  const int tilesY = (options.height + tile - 1) / tile;
  const int tiles = tilesX * tilesY;
  std::vector<RayCapture> captures(capture ? tiles : 0);
  std::atomic<uint64_t> primary{0}, shadow{0}, indirectTicks{0}, total{0}, primaryRays{0},
      shadowRays{0};
  std::atomic<int> done{0};
  tbb::enumerable_thread_specific<std::unique_ptr<TileWork>> work(
      [] { return std::make_unique<TileWork>(); });

  tbb::parallel_for(tbb::blocked_range<int>(0, tiles), [&](const tbb::blocked_range<int>& range) {
    TileWork& w = *work.local();
    for (int t = range.begin(); t != range.end(); ++t) {
      const uint64_t start = Ticks();
      const int tx0 = (t % tilesX) * tile, ty0 = (t / tilesX) * tile;
      TileCounters c;
      RenderTile(frame, w, tx0, ty0, c, capture ? &captures[t] : nullptr);
      const int xEnd = std::min(tx0 + tile, options.width);
      const int yEnd = std::min(ty0 + tile, options.height);
      for (int y = ty0; y < yEnd; ++y)
        std::copy(w.acc + (y - ty0) * tile, w.acc + (y - ty0) * tile + (xEnd - tx0),
                  &image.At(tx0, y));
      c.total = Ticks() - start;
      primary += c.primary, shadow += c.shadow, indirectTicks += c.indirect, total += c.total;
      primaryRays += c.primaryRays, shadowRays += c.shadowRays;
      const int finished = ++done;
      if (options.progress) options.progress(static_cast<double>(finished) / tiles);
    }
  });

  if (capture) {
    for (RayCapture& tc : captures) {
      for (int k = 0; k < 2; ++k) {
        RayPackets& dst = k == 0 ? capture->primary : capture->shadow;
        const RayPackets& src = k == 0 ? tc.primary : tc.shadow;
        dst.rays.insert(dst.rays.end(), src.rays.begin(), src.rays.end());
        dst.valid.insert(dst.valid.end(), src.valid.begin(), src.valid.end());
      }
    }
  }
  if (stats) {
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wallStart).count();
    const uint64_t ticks = Ticks() - tickStart;
    const double secondsPerTick = ticks > 0 ? wall / static_cast<double>(ticks) : 0.0;
    stats->totalSeconds = wall;
    stats->primarySeconds = static_cast<double>(primary) * secondsPerTick;
    stats->shadowSeconds = static_cast<double>(shadow) * secondsPerTick;
    stats->indirectSeconds = static_cast<double>(indirectTicks) * secondsPerTick;
    stats->shadingSeconds =
        static_cast<double>(total - primary - shadow - indirectTicks) * secondsPerTick;
    stats->primaryRays = primaryRays;
    stats->shadowRays = shadowRays;
    stats->threads = tbb::this_task_arena::max_concurrency();
  }
}

}  // namespace lcgi
