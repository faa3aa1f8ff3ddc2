#include "lcgi/render/renderer.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>

#include "lcgi/render/camera.h"
#include "lcgi/util/error.h"
#include "lcgi/util/rng.h"
#include "lcgi/util/threads.h"
#include "lcgi/util/ticks.h"

namespace lcgi {

namespace {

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
  float invSpp;
  Vec3 dirBase, dirStepX, dirStepY;  ///< camera ray direction at pixel position (x, y)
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
/// 80.5 KiB: the primary and shadow packets with their masks (2 x 21 KiB) and the per-lane
/// arrays (256 lanes x 154 B); it stays in L2, the arrays of one phase mostly in L1.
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
  alignas(64) float factor[kMaxLanes];   ///< falloff * cos(theta) / d^2, 1/m^2
  alignas(64) float invDist[kMaxLanes];  ///< 1 / d, 1/m
  alignas(64) float wx[kMaxLanes], wy[kMaxLanes], wz[kMaxLanes];  ///< unit, towards the light
  alignas(64) int32_t lit[kMaxLanes];  ///< -1 when the light reaches the lane unless blocked
  /// Compacted shadow ray j belongs to lane shadowLane[j].
  alignas(64) int32_t shadowLane[kMaxLanes + kPacket];
  // Hit points and geometric normals of the lanes that need a shadow ray, compacted.
  alignas(64) float cpx[kMaxLanes + kPacket], cpy[kMaxLanes + kPacket], cpz[kMaxLanes + kPacket];
  alignas(64) float cgx[kMaxLanes + kPacket], cgy[kMaxLanes + kPacket], cgz[kMaxLanes + kPacket];
  alignas(64) float cinv[kMaxLanes + kPacket];  ///< compacted invDist
  // Radiance of this sample, W/(m^2 sr).
  alignas(64) float lr[kMaxLanes], lg[kMaxLanes], lb[kMaxLanes];
  // The tile's accumulated pixels, row-major tileSize x tileSize.
  Rgb acc[kMaxLanes];
};
static_assert(sizeof(TileWork) == 82496);

// The memory a plan holds.
size_t PlanBytes(const LookupPlan& p) {
  return p.start.capacity() * sizeof(uint32_t) + p.value.capacity() * sizeof(uint32_t) +
         p.weight.capacity() * sizeof(float);
}

// An allocator that default-initialises what resize() adds: the hits' arrays are not zeroed
// first (about 60 MB at 1280 x 720, a serial 40 ms), and their pages are first touched where
// the render's threads write them (SaveHits).
template <class T>
struct DefaultInitAllocator : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = DefaultInitAllocator<U>;
  };
  DefaultInitAllocator() = default;
  template <class U>
  explicit DefaultInitAllocator(const DefaultInitAllocator<U>&) noexcept {}
  template <class U>
  void construct(U* p) noexcept(std::is_nothrow_default_constructible_v<U>) {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};

}  // namespace

/// The hits of every tile and sample of one view, as UnpackHits leaves them in a TileWork.
struct PrimaryHits::Store {
  struct alignas(64) Tile {
    float px[kMaxLanes], py[kMaxLanes], pz[kMaxLanes];
    float nx[kMaxLanes], ny[kMaxLanes], nz[kMaxLanes];
    float gx[kMaxLanes], gy[kMaxLanes], gz[kMaxLanes];
    float vx[kMaxLanes], vy[kMaxLanes], vz[kMaxLanes];
    float ar[kMaxLanes], ag[kMaxLanes], ab[kMaxLanes];
    int32_t material[kMaxLanes];  ///< index into the scene's materials, -1 for no hit
    bool anySpecular = false;
    LookupPlan plan;  ///< the indirect light's lookups at the hits (of the light plan.source)
  };
  // The view the hits are of.
  uint64_t renderer = 0;
  Camera camera;
  int width = 0, height = 0, spp = 0, tileSize = 0;
  uint32_t seed = 0;
  bool complete = false;  ///< tiles hold the view's hits (a render cut short leaves it false)
  /// Per tile (row-major), its samples in turn; a tile's hits are written by SaveHits before
  /// they are read (complete).
  std::vector<Tile, DefaultInitAllocator<Tile>> tiles;
  /// Bytes of the tiles' plans beyond an empty plan's, at most planLimit (maxBytes less the
  /// hits' and the empty plans'): a plan that does not fit is not kept, and its tile's lookups
  /// are made every frame (Tile::plan.source is then kNoPlan).
  std::atomic<size_t> planBytes{0};
  size_t planLimit = 0;
  static constexpr uint64_t kNoPlan = ~uint64_t{0};
  /// Tiles this render may still plan (PrimaryHits' planFrames): a tile past them makes its
  /// lookups and is planned in a later render.
  std::atomic<int64_t> plansLeft{0};

  [[nodiscard]] bool Is(uint64_t r, const Camera& c, const RenderOptions& o) const {
    return renderer == r && c.position == camera.position && c.target == camera.target &&
           c.up == camera.up && c.fovYDeg == camera.fovYDeg && o.width == width &&
           o.height == height && o.spp == spp && o.tileSize == tileSize && o.seed == seed;
  }
};

PrimaryHits::PrimaryHits(size_t maxBytes, int planFrames)
    : maxBytes_(maxBytes), planFrames_(std::max(1, planFrames)) {}
PrimaryHits::~PrimaryHits() = default;
PrimaryHits::PrimaryHits(PrimaryHits&&) noexcept = default;
PrimaryHits& PrimaryHits::operator=(PrimaryHits&&) noexcept = default;

size_t PrimaryHits::bytes() const {
  if (!store_) return 0;
  size_t bytes = store_->tiles.capacity() * sizeof(Store::Tile);
  for (const Store::Tile& t : store_->tiles) bytes += PlanBytes(t.plan);
  return bytes;
}

void PrimaryHits::Clear() {
  store_.reset();
}

namespace {

using TileHits = PrimaryHits::Store::Tile;

void Append(RayPackets& packets, const RayHit16& rays, const PacketMask& valid) {
  packets.rays.push_back(rays);
  packets.valid.push_back(valid);
}

int ActiveCount(const int32_t valid[kPacket]) {
  int n = 0;
  for (int i = 0; i < kPacket; ++i) n += valid[i] != 0;
  return n;
}

/// Camera rays for packet k of the tile at (tx0, ty0): the pinhole of scene.h, the direction of
/// image point (px / W, py / H) being dirBase + dirStepX px + dirStepY py (PinholeCamera's
/// Direction, expanded). Directions are not normalised: Embree does not need it and the hit
/// point org + t dir is the same; UnpackHits normalises the view direction. Returns the number
/// of lanes inside the image.
int GeneratePrimary(const FrameContext& f, TileWork& w, int k, int tx0, int ty0, int sample) {
  const RenderOptions& o = f.options;
  const int blocksPerRow = o.tileSize / kPacketSide;
  const int x0 = tx0 + (k % blocksPerRow) * kPacketSide;
  const int y0 = ty0 + (k / blocksPerRow) * kPacketSide;
  RayHit16& r = w.primary[k];
  alignas(64) float sx[kPacket], sy[kPacket];  // image position in pixels
  if (o.spp == 1) {
    for (int l = 0; l < kPacket; ++l) {
      sx[l] = static_cast<float>(x0 + l % kPacketSide) + 0.5f;
      sy[l] = static_cast<float>(y0 + l / kPacketSide) + 0.5f;
    }
  } else {
    // Stratified jitter: sample s sits in stratum (s % strataX, s / strataX) of the pixel, at a
    // random offset in it drawn from a hash of (seed, pixel, sample), so renders repeat exactly.
    const float cx = static_cast<float>(sample % f.strataX);
    const float cy = static_cast<float>(sample / f.strataX);
    for (int l = 0; l < kPacket; ++l) {
      const auto px = static_cast<uint64_t>(x0 + l % kPacketSide);
      const auto py = static_cast<uint64_t>(y0 + l / kPacketSide);
      const uint64_t h =
          Mix64((uint64_t{o.seed} << 32) ^ (py << 16 | px) ^ (static_cast<uint64_t>(sample) << 40));
      const float jx = static_cast<float>(h & 0xffffffu) * 0x1p-24f;
      const float jy = static_cast<float>((h >> 24) & 0xffffffu) * 0x1p-24f;
      sx[l] = static_cast<float>(px) + (cx + jx) / static_cast<float>(f.strataX);
      sy[l] = static_cast<float>(py) + (cy + jy) / static_cast<float>(f.strataY);
    }
  }
  const Vec3 b = f.dirBase, ex = f.dirStepX, ey = f.dirStepY, org = f.camera.origin;
  for (int l = 0; l < kPacket; ++l) {
    r.dirX[l] = b.x + ex.x * sx[l] + ey.x * sy[l];
    r.dirY[l] = b.y + ex.y * sx[l] + ey.y * sy[l];
    r.dirZ[l] = b.z + ex.z * sx[l] + ey.z * sy[l];
    r.orgX[l] = org.x, r.orgY[l] = org.y, r.orgZ[l] = org.z;
    r.tnear[l] = 0, r.time[l] = 0, r.tfar[l] = kInfinity;
    r.mask[l] = 0xffffffffu, r.id[l] = static_cast<uint32_t>(l), r.flags[l] = 0;
    r.geometry[l] = kNoHit;  // Embree writes the hit fields only on a hit
  }
  int32_t* valid = w.valid[k].lanes;
  if (x0 + kPacketSide <= o.width && y0 + kPacketSide <= o.height) {
    for (int l = 0; l < kPacket; ++l) valid[l] = -1;
    return kPacket;
  }
  int active = 0;
  for (int l = 0; l < kPacket; ++l) {
    const bool inside = x0 + l % kPacketSide < o.width && y0 + l / kPacketSide < o.height;
    valid[l] = inside ? -1 : 0;
    active += inside;
  }
  return active;
}

/// Scene::ShadingNormal(t, u, v), inlined, with the triangle's geometric normal ng given.
inline Vec3 ShadingNormal(const Scene& scene, uint32_t t, Vec3 ng, float u, float v) {
  const Triangle& tri = scene.triangles[t];
  const Vec3 n = Normalize(scene.normals[tri.v[0]] * (1 - u - v) + scene.normals[tri.v[1]] * u +
                           scene.normals[tri.v[2]] * v);
  if (!IsFinite(n) || LengthSquared(n) == 0) return ng;
  return Dot(n, ng) < 0 ? -n : n;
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
    const bool hit = w.valid[i / kPacket].lanes[l] && r.geometry[l] != kNoHit;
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
        (info.material & Renderer::kSmooth) ? ShadingNormal(f.scene, t, ng, r.u[l], r.v[l]) : ng;
    w.gx[i] = ng.x, w.gy[i] = ng.y, w.gz[i] = ng.z;
    w.nx[i] = n.x, w.ny[i] = n.y, w.nz[i] = n.z;
    const Material* m = &f.scene.materials[info.material & ~Renderer::kSmooth];
    w.material[i] = m;
    const Rgb rho = f.scene.Albedo(*m, t, r.u[l], r.v[l]);
    w.ar[i] = rho.r, w.ag[i] = rho.g, w.ab[i] = rho.b;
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
      const float inv = 1 / std::sqrt(dx * dx + dy * dy + dz * dz);
      w.vx[i] = -dx * inv, w.vy[i] = -dy * inv, w.vz[i] = -dz * inv;
      // Two-sided: turn both normals towards the viewer.
      const float sign = w.gx[i] * dx + w.gy[i] * dy + w.gz[i] * dz > 0 ? -1.0f : 1.0f;
      w.gx[i] *= sign, w.gy[i] *= sign, w.gz[i] *= sign;
      w.nx[i] *= sign, w.ny[i] *= sign, w.nz[i] *= sign;
    }
  }
}

/// The per-lane surface arrays of the first lanes, from a TileWork to a TileHits or back.
template <class To, class From>
void CopySurfaces(To& to, const From& from, int lanes) {
  auto copy = [lanes](float* dst, const float* src) { std::copy(src, src + lanes, dst); };
  copy(to.px, from.px), copy(to.py, from.py), copy(to.pz, from.pz);
  copy(to.nx, from.nx), copy(to.ny, from.ny), copy(to.nz, from.nz);
  copy(to.gx, from.gx), copy(to.gy, from.gy), copy(to.gz, from.gz);
  copy(to.vx, from.vx), copy(to.vy, from.vy), copy(to.vz, from.vz);
  copy(to.ar, from.ar), copy(to.ag, from.ag), copy(to.ab, from.ab);
  to.anySpecular = from.anySpecular;
}

/// Keeps the surfaces at the primary hits that UnpackHits left in w.
void SaveHits(const FrameContext& f, const TileWork& w, int lanes, TileHits& t) {
  CopySurfaces(t, w, lanes);
  const Material* materials = f.scene.materials.data();
  for (int i = 0; i < lanes; ++i)
    t.material[i] = w.hit[i] ? static_cast<int32_t>(w.material[i] - materials) : -1;
  t.plan = LookupPlan{};  // the lookups of other hits (and their memory given back)
}

/// The surfaces at the primary hits from SaveHits, and the sample's radiance started with
/// emission or the background, as UnpackHits leaves them.
void LoadHits(const FrameContext& f, TileWork& w, int lanes, const TileHits& t) {
  CopySurfaces(w, t, lanes);
  const Rgb background = f.options.background;
  for (int i = 0; i < lanes; ++i) {
    const int32_t m = t.material[i];
    w.hit[i] = m >= 0 ? -1 : 0;
    w.material[i] = m >= 0 ? &f.scene.materials[m] : nullptr;
    const Rgb e = m < 0 ? background : (f.direct ? w.material[i]->emission : Rgb{});
    w.lr[i] = e.r, w.lg[i] = e.g, w.lb[i] = e.b;
  }
}

/// Copies the hit points, geometric normals and lane numbers of the lanes with lit[i] != 0 to
/// the front of the compacted arrays (cpx..., shadowLane), in lane order; returns their number.
int CompactLitLanes(TileWork& w, int lanes) {
  int count = 0;
#if defined(__AVX512F__)
  // Compress in registers and store whole vectors (the memory form of vcompressps is slow on
  // some CPUs); the arrays have 16 spare entries for the overhang.
  const __m512i laneStep = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  for (int i = 0; i < lanes; i += kPacket) {
    const __m512i lit = _mm512_load_si512(w.lit + i);
    const __mmask16 m = _mm512_test_epi32_mask(lit, lit);
    if (!m) continue;
    auto put = [&](float* dst, const float* src) {
      _mm512_storeu_ps(dst + count, _mm512_maskz_compress_ps(m, _mm512_load_ps(src + i)));
    };
    put(w.cpx, w.px), put(w.cpy, w.py), put(w.cpz, w.pz);
    put(w.cgx, w.gx), put(w.cgy, w.gy), put(w.cgz, w.gz), put(w.cinv, w.invDist);
    const __m512i index = _mm512_add_epi32(_mm512_set1_epi32(i), laneStep);
    _mm512_storeu_si512(w.shadowLane + count, _mm512_maskz_compress_epi32(m, index));
    count += __builtin_popcount(m);
  }
#else
  for (int i = 0; i < lanes; ++i) {
    w.cpx[count] = w.px[i], w.cpy[count] = w.py[i], w.cpz[count] = w.pz[i];
    w.cgx[count] = w.gx[i], w.cgy[count] = w.gy[i], w.cgz[count] = w.gz[i];
    w.cinv[count] = w.invDist[i];
    w.shadowLane[count] = i;
    count += w.lit[i] != 0;
  }
#endif
  return count;
}

/// Direct light of one light at every lane (thesis §3: direct light is ray traced): the
/// irradiance factor of each lane (vectorised), shadow rays for the lanes the light reaches,
/// compacted into full packets and traced, then diffuse + specular shading of the lanes that
/// are not blocked.
void ShadeLight(const FrameContext& f, TileWork& w, int lanes, const Light& light, TileCounters& c,
                RayPackets* capture) {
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
    w.invDist[i] = inv;
    w.wx[i] = wx, w.wy[i] = wy, w.wz[i] = wz;
    w.lit[i] = ok ? -1 : 0;
  }

  if (o.shadows) {
    const uint64_t s0 = Ticks();
    // Compact the lanes that need a shadow ray into dense packets.
    const int count = CompactLitLanes(w, lanes);
    const int packets = (count + kPacket - 1) / kPacket;
    for (int k = 0; k < packets; ++k) {
      RayHit16& r = w.shadow[k];
      int32_t* valid = w.shadowValid[k].lanes;
      const int j0 = k * kPacket;
      for (int l = 0; l < kPacket; ++l) {
        const int j = j0 + l;
        // The shadow ray leaves the surface offset by eps along the geometric normal; its
        // direction is the unnormalised segment to the light, t = 1 at the light, and it stops
        // eps short of the light (t = 1 - eps / d). Lanes past count hold stale data and are
        // inactive.
        const float ox = w.cpx[j] + w.cgx[j] * eps, oy = w.cpy[j] + w.cgy[j] * eps;
        const float oz = w.cpz[j] + w.cgz[j] * eps;
        r.orgX[l] = ox, r.orgY[l] = oy, r.orgZ[l] = oz;
        r.dirX[l] = lx - ox, r.dirY[l] = ly - oy, r.dirZ[l] = lz - oz;
        r.tnear[l] = 0, r.time[l] = 0, r.tfar[l] = std::max(0.0f, 1 - eps * w.cinv[j]);
        r.mask[l] = 0xffffffffu, r.id[l] = static_cast<uint32_t>(l), r.flags[l] = 0;
        valid[l] = j < count ? -1 : 0;
      }
      if (capture) Append(*capture, r, w.shadowValid[k]);
      f.tracer.Occluded16(valid, r);
    }
    c.shadow += Ticks() - s0;
    // Blocked lanes get no light.
    for (int j = 0; j < count; ++j)
      if (w.shadow[j / kPacket].tfar[j % kPacket] < 0) w.lit[w.shadowLane[j]] = 0;
    c.shadowRays += static_cast<uint64_t>(count);
  }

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

/// Adds rho E / pi to the lanes idx[k] for the indirect irradiance e[k].
void AddIndirect(TileWork& w, std::span<const int> idx, const Rgb* e) {
  for (size_t k = 0; k < idx.size(); ++k) {
    const int i = idx[k];
    w.lr[i] += w.ar[i] * e[k].r * (1 / kPi);
    w.lg[i] += w.ag[i] * e[k].g * (1 / kPi);
    w.lb[i] += w.ab[i] * e[k].b * (1 / kPi);
  }
}

/// Indirect light from the plug at every hit: rho * E_ind / pi (thesis §3.3), 16 at a time; or,
/// with kept hits (of store) and a light that plans its lookups, the hits' plan evaluated (made
/// first when the hits or the light are new, and kept if it fits store's limit).
void ShadeIndirect(const FrameContext& f, TileWork& w, int lanes, TileHits* hits,
                   PrimaryHits::Store* store) {
  const uint64_t source = hits ? f.indirect->PlanSource() : 0;
  if (source != 0 && hits->plan.source != PrimaryHits::Store::kNoPlan) {
    int idx[kMaxLanes];
    int count = 0;
    for (int i = 0; i < lanes; ++i)
      if (w.hit[i]) idx[count++] = i;
    LookupPlan& plan = hits->plan;
    if (plan.source != source && store->plansLeft.fetch_sub(1, std::memory_order_relaxed) > 0) {
      Vec3 ps[kMaxLanes], ns[kMaxLanes];
      for (int k = 0; k < count; ++k) {
        const int i = idx[k];
        ps[k] = {w.px[i], w.py[i], w.pz[i]};
        ns[k] = {w.nx[i], w.ny[i], w.nz[i]};
      }
      const size_t before = PlanBytes(plan);  // (planned for another light, or empty)
      plan.start.assign(1, 0);
      plan.value.clear();
      plan.weight.clear();
      plan.value.reserve(size_t{16} * count), plan.weight.reserve(size_t{16} * count);
      f.indirect->Plan(std::span<const Vec3>(ps, count), std::span<const Vec3>(ns, count), plan);
      plan.source = source;
      // The counted bytes are those beyond an empty plan's (see Store::planLimit); the vectors
      // only grow, so a new plan adds after - before.
      const size_t after = PlanBytes(plan), empty = PlanBytes(LookupPlan{});
      if (store->planBytes.fetch_add(after - before) + (after - before) > store->planLimit) {
        store->planBytes.fetch_sub(after - empty);  // this tile's, all of them
        plan = LookupPlan{};
        plan.source = PrimaryHits::Store::kNoPlan;
      }
    }
    if (plan.source == source) {
      Rgb e[kMaxLanes];
      f.indirect->Evaluate(plan, std::span<Rgb>(e, count));
      AddIndirect(w, std::span<const int>(idx, count), e);
      return;
    }
  }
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
    AddIndirect(w, std::span<const int>(idx, count), e);
  }
}

/// Renders one tile: for each sample, primary packets, hits, each light, indirect, then the
/// box filter into the tile's pixels. With hits (the tile's samples in turn): the hits are read
/// from there when reuse, else kept there.
void RenderTile(const FrameContext& f, TileWork& w, int tx0, int ty0, TileCounters& c,
                RayCapture* capture, PrimaryHits::Store* store, TileHits* hits, bool reuse) {
  const RenderOptions& o = f.options;
  const int tile = o.tileSize;
  const int packets = (tile / kPacketSide) * (tile / kPacketSide);
  const int lanes = packets * kPacket;
  std::fill(w.acc, w.acc + tile * tile, Rgb{});
  for (int sample = 0; sample < o.spp; ++sample) {
    const uint64_t t0 = Ticks();
    if (reuse) {
      LoadHits(f, w, lanes, hits[sample]);
      c.primary += Ticks() - t0;
    } else {
      for (int k = 0; k < packets; ++k) {
        const int active = GeneratePrimary(f, w, k, tx0, ty0, sample);
        if (active == 0) continue;  // block outside the image
        if (capture) Append(capture->primary, w.primary[k], w.valid[k]);
        f.tracer.Intersect16(w.valid[k].lanes, w.primary[k]);
        c.primaryRays += static_cast<uint64_t>(active);
      }
      c.primary += Ticks() - t0;
      UnpackHits(f, w, lanes);
      if (hits) SaveHits(f, w, lanes, hits[sample]);
    }
    if (f.direct)
      for (const Light& light : f.lights)
        ShadeLight(f, w, lanes, light, c, capture ? &capture->shadow : nullptr);
    if (f.indirectOn) {
      const uint64_t i0 = Ticks();
      ShadeIndirect(f, w, lanes, reuse ? &hits[sample] : nullptr, store);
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

uint64_t NextRendererId() {
  static std::atomic<uint64_t> next{1};
  return next.fetch_add(1, std::memory_order_relaxed);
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
    : tracer_(tracer),
      id_(NextRendererId()),
      scene_(tracer.scene()),
      epsilon_(RayEpsilon(tracer.scene())) {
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
  RenderImpl(image, camera, lights, options, indirect, stats, nullptr, nullptr);
  return image;
}

void Renderer::RenderInto(Image& image, const Camera& camera, std::span<const Light> lights,
                          const RenderOptions& options, const IndirectLight* indirect,
                          RenderStats* stats, PrimaryHits* hits) const {
  RenderImpl(image, camera, lights, options, indirect, stats, nullptr, hits);
}

RayCapture Renderer::CaptureRays(const Camera& camera, std::span<const Light> lights,
                                 const RenderOptions& options) const {
  Image image;
  RayCapture capture;
  RenderImpl(image, camera, lights, options, nullptr, nullptr, &capture, nullptr);
  return capture;
}

void Renderer::RenderImpl(Image& image, const Camera& camera, std::span<const Light> lights,
                          const RenderOptions& options, const IndirectLight* indirect,
                          RenderStats* stats, RayCapture* capture, PrimaryHits* hits) const {
  ValidateRenderOptions(options);
  ValidateLights(lights, "Renderer");
  const auto wallStart = std::chrono::steady_clock::now();
  const uint64_t tickStart = Ticks();
  if (image.width != options.width || image.height != options.height)
    image = Image(options.width, options.height);

  const int rows = StrataRows(options.spp);
  FrameContext frame{scene_,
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
                     1.0f / static_cast<float>(options.spp)};
  // PinholeCamera::Direction(x / W, y / H) = dirBase + dirStepX x + dirStepY y.
  const PinholeCamera& pc = frame.camera;
  frame.dirBase = pc.forward - pc.right * (pc.tanHalfY * pc.aspect) + pc.up * pc.tanHalfY;
  frame.dirStepX = pc.right * (2 * pc.tanHalfY * pc.aspect / static_cast<float>(options.width));
  frame.dirStepY = pc.up * (-2 * pc.tanHalfY / static_cast<float>(options.height));

  const int tile = options.tileSize;
  const int tilesX = (options.width + tile - 1) / tile;
  const int tilesY = (options.height + tile - 1) / tile;
  const int tiles = tilesX * tilesY;
  std::vector<RayCapture> captures(capture ? tiles : 0);
  // The primary hits: read when hits holds this view; kept there when the view repeats (and
  // fits), so that a moving camera pays nothing for hits it would never read again.
  PrimaryHits::Store* store = nullptr;
  bool reuse = false;
  if (hits && !capture) {
    if (!hits->store_) hits->store_ = std::make_unique<PrimaryHits::Store>();
    PrimaryHits::Store& s = *hits->store_;
    const size_t count = static_cast<size_t>(tiles) * static_cast<size_t>(options.spp);
    if (!s.Is(id_, camera, options)) {
      s.complete = false;
      s.renderer = id_, s.camera = camera, s.width = options.width, s.height = options.height;
      s.spp = options.spp, s.tileSize = options.tileSize, s.seed = options.seed;
    } else if (s.complete) {
      store = &s, reuse = true;
      const auto count64 = static_cast<int64_t>(count);
      s.plansLeft = (count64 + hits->planFrames_ - 1) / hits->planFrames_;
    } else if (count * sizeof(TileHits) <= hits->maxBytes_) {
      s.tiles.resize(count);
      s.planBytes = 0;  // (SaveHits empties the plans)
      const size_t fixed = count * (sizeof(TileHits) + PlanBytes(LookupPlan{}));
      s.planLimit = hits->maxBytes_ > fixed ? hits->maxBytes_ - fixed : 0;
      store = &s;
    }
  }
  std::atomic<uint64_t> primary{0}, shadow{0}, indirectTicks{0}, total{0}, primaryRays{0},
      shadowRays{0};
  std::atomic<int> done{0};
  std::vector<uint64_t> tileTotal(stats ? tiles : 0), tilePrimary(stats ? tiles : 0),
      tileShadow(stats ? tiles : 0);
  tbb::enumerable_thread_specific<std::unique_ptr<TileWork>> work(
      [] { return std::make_unique<TileWork>(); });

  tbb::parallel_for(tbb::blocked_range<int>(0, tiles), [&](const tbb::blocked_range<int>& range) {
    TileWork& w = *work.local();
    for (int t = range.begin(); t != range.end(); ++t) {
      const uint64_t start = Ticks();
      const int tx0 = (t % tilesX) * tile, ty0 = (t / tilesX) * tile;
      TileCounters c;
      RenderTile(frame, w, tx0, ty0, c, capture ? &captures[t] : nullptr, store,
                 store ? &store->tiles[static_cast<size_t>(t) * options.spp] : nullptr, reuse);
      const int xEnd = std::min(tx0 + tile, options.width);
      const int yEnd = std::min(ty0 + tile, options.height);
      for (int y = ty0; y < yEnd; ++y)
        std::copy(w.acc + (y - ty0) * tile, w.acc + (y - ty0) * tile + (xEnd - tx0),
                  &image.At(tx0, y));
      c.total = Ticks() - start;
      if (stats) tileTotal[t] = c.total, tilePrimary[t] = c.primary, tileShadow[t] = c.shadow;
      primary += c.primary, shadow += c.shadow, indirectTicks += c.indirect, total += c.total;
      primaryRays += c.primaryRays, shadowRays += c.shadowRays;
      const int finished = ++done;
      if (options.progress) options.progress(static_cast<double>(finished) / tiles);
    }
  });

  if (store) store->complete = true;
  if (capture) {
    for (RayCapture& tc : captures) {
      for (int k = 0; k < 2; ++k) {
        RayPackets& dst = k == 0 ? capture->primary : capture->shadow;
        const RayPackets& src = k == 0 ? tc.primary : tc.shadow;
        dst.tileStart.push_back(static_cast<uint32_t>(dst.rays.size()));
        dst.rays.insert(dst.rays.end(), src.rays.begin(), src.rays.end());
        dst.valid.insert(dst.valid.end(), src.valid.begin(), src.valid.end());
      }
    }
  }
  if (capture) {
    capture->primary.tileStart.push_back(static_cast<uint32_t>(capture->primary.rays.size()));
    capture->shadow.tileStart.push_back(static_cast<uint32_t>(capture->shadow.rays.size()));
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
    stats->threads = WorkerThreads();
    auto seconds = [secondsPerTick](const std::vector<uint64_t>& ticks) {
      std::vector<float> out(ticks.size());
      for (size_t t = 0; t < ticks.size(); ++t)
        out[t] = static_cast<float>(static_cast<double>(ticks[t]) * secondsPerTick);
      return out;
    };
    stats->tileSeconds = seconds(tileTotal);
    stats->tilePrimarySeconds = seconds(tilePrimary);
    stats->tileShadowSeconds = seconds(tileShadow);
  }
}

}  // namespace lcgi
