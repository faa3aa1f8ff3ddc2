// The renderer: primary rays from a pinhole camera, direct light from every real light with
// shadow rays, Lambert diffuse plus normalised Phong specular plus emission, and a plug for
// indirect light (IndirectLight) evaluated at the primary hits. Tile-parallel (oneTBB); rays
// travel in coherent 16-wide packets (RayTracer::Intersect16 / Occluded16).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "lcgi/render/image.h"
#include "lcgi/render/indirectlight.h"
#include "lcgi/rt/raytracer.h"
#include "lcgi/scene/scene.h"

namespace lcgi {

/// Which light terms a render adds up.
enum class LightingTerms : uint8_t {
  kAll,           ///< emission + direct + indirect (indirect only when an IndirectLight is given)
  kDirectOnly,    ///< emission + direct light
  kIndirectOnly,  ///< indirect light only (black without an IndirectLight)
};

/// Options of one render; the defaults render a 1280x720 direct-light frame with shadows.
struct RenderOptions {
  int width = 1280;  ///< image width, pixels
  int height = 720;  ///< image height, pixels
  /// Samples per pixel. 1 = the pixel centre ((i + 0.5) / W, (j + 0.5) / H); N > 1 = N
  /// stratified jittered samples (a divisor grid of N strata, one jittered sample in each),
  /// box-filtered; deterministic for a seed.
  int spp = 1;
  uint32_t seed = 0;                          ///< seed of the sample jitter
  LightingTerms terms = LightingTerms::kAll;  ///< which terms to add
  bool specular = true;                       ///< add the Phong specular term of the materials
  bool shadows = true;                        ///< trace shadow rays (false: light is never blocked)
  Rgb background{0.0f};                       ///< radiance of primary rays that escape, W/(m^2 sr)
  int tileSize = 16;                          ///< square tiles of 8 or 16 pixels, one task each
  /// Called after each finished tile with the fraction of the image done, from worker threads
  /// (must be thread-safe and quick). Empty = no progress reports.
  std::function<void(double)> progress;
};

/// Where the time of one render went. The stage times are summed over the worker threads
/// (thread-seconds, measured with the time-stamp counter); totalSeconds is wall-clock.
struct RenderStats {
  double totalSeconds = 0;     ///< wall-clock time of the whole render, s
  double primarySeconds = 0;   ///< camera rays and their hits (or reading kept hits), thread-s
  double shadowSeconds = 0;    ///< shadow ray set-up + Occluded16, thread-s
  double indirectSeconds = 0;  ///< IndirectLight calls, thread-s
  double shadingSeconds = 0;   ///< the rest: hit unpacking, BRDF, accumulation, thread-s
  uint64_t primaryRays = 0;    ///< camera rays traced (0 when PrimaryHits held them)
  uint64_t shadowRays = 0;     ///< shadow rays traced (unlit points need none)
  int threads = 1;             ///< worker threads available to the render
  /// Per tile, in row-major tile order: the whole tile's, the primary and the shadow stage
  /// times, thread-s (for benchmarks that compare tile by tile).
  std::vector<float> tileSeconds, tilePrimarySeconds, tileShadowSeconds;
};

/// The activity mask of a 16-ray packet: -1 active, 0 inactive. Embree reads it with aligned
/// 64-byte loads, hence the alignment.
struct alignas(64) PacketMask {
  int32_t lanes[16] = {};
};
static_assert(sizeof(PacketMask) == 64);

/// 16-ray packets in Embree's layout with their masks, as traced.
struct RayPackets {
  std::vector<RayHit16> rays;
  std::vector<PacketMask> valid;
  /// The packets of tile t (row-major tile order) are [tileStart[t], tileStart[t + 1]).
  std::vector<uint32_t> tileStart;
  /// Number of active rays over all packets.
  [[nodiscard]] uint64_t RayCount() const;
};

/// The exact packets one render traced, captured before each trace call (for benchmarks that
/// trace the same rays with raw Embree calls).
struct RayCapture {
  RayPackets primary;
  RayPackets shadow;
};

/// The primary hits of one view, kept by a caller whose frames change only the lights (the
/// viewer, `animate` and `bench frame` while the camera stays): a render handed it traces
/// no camera rays when it holds the render's view (the same renderer, camera, image size,
/// samples, seed and tile size); otherwise it traces them, and keeps their hits when the view
/// is the one of the render before (a moving camera keeps nothing). The image is the same
/// either way. With an IndirectLight that plans its lookups (PlanSource, e.g. the
/// point set's interpolation) the hits' lookups are kept too, as weights of its values, and
/// evaluated with each frame's values (the same to rounding). About 64 bytes a sample for the
/// hits (59 MB at 1280 x 720 with one sample per pixel) and 8 bytes a weight for the lookups;
/// a view of more than maxBytes of hits is rendered without it, and the lookups' plans count
/// against maxBytes too: a tile whose plan does not fit makes its lookups every frame (the
/// image is the same to rounding; which tiles keep theirs depends on the threads' order). The
/// plans of a view are made over planFrames renders, at most 1 / planFrames of its tiles in
/// each (the others make their lookups), so that no frame pays for all of them (with 8, those
/// frames cost about what a frame of a moving camera does). One render at a time may use it,
/// and the scene must not change meanwhile (as for the Renderer itself).
class PrimaryHits {
 public:
  explicit PrimaryHits(size_t maxBytes = size_t{512} << 20, int planFrames = 8);
  ~PrimaryHits();
  PrimaryHits(PrimaryHits&&) noexcept;
  PrimaryHits& operator=(PrimaryHits&&) noexcept;

  /// Bytes held.
  [[nodiscard]] size_t bytes() const;
  /// Forgets the hits (and gives their memory back).
  void Clear();

  struct Store;  ///< (internal: the renderer's)

 private:
  friend class Renderer;
  std::unique_ptr<Store> store_;
  size_t maxBytes_;
  int planFrames_;
};

/// Renders one scene through its RayTracer. Shading of a primary hit at x with unit shading
/// normal n (Scene::ShadingNormal, turned with the geometric normal towards the viewer, so
/// surfaces are lit from either side), view direction v (towards the camera), for each light
/// at l with w = (x - l) / d, d = |x - l|, w_i = -w, and E = I(w) max(0, dot(n, w_i)) / d^2 * V
/// (W/m^2, V = 1 unless a shadow ray from x + eps n_g to l is blocked; eps = RayEpsilon):
///
///   L = Le + sum over lights of [rho / pi + ks (s + 2) / (2 pi) max(0, dot(r, v))^s] E
///         + rho E_ind / pi
///
/// with r = 2 dot(n, w_i) n - w_i the mirror direction of w_i, ks and s the material's Phong
/// specular reflectance and exponent (the normalised Phong lobe of Lafortune and Willems 1994,
/// "Using the modified Phong reflectance model for physically based rendering": it reflects at
/// most ks of the incident power), Le the material's emission and E_ind the indirect irradiance
/// from the IndirectLight (thesis §3.3: indirect light interpolated at the primary hits).
class Renderer {
 public:
  /// The tracer must outlive the renderer; the scene is tracer.scene().
  explicit Renderer(const RayTracer& tracer);

  /// Renders an image of the scene seen by camera, lit by lights (the scene's lights or a pose
  /// of them, e.g. LightsAt(scene, t)). indirect may be null. Thread-safe for concurrent calls.
  [[nodiscard]] Image Render(const Camera& camera, std::span<const Light> lights,
                             const RenderOptions& options, const IndirectLight* indirect = nullptr,
                             RenderStats* stats = nullptr) const;

  /// The same into an existing image (resized to options.width x options.height), so an
  /// interactive loop reuses the allocation; with hits, the camera rays of a view it holds are
  /// not traced again (PrimaryHits).
  void RenderInto(Image& image, const Camera& camera, std::span<const Light> lights,
                  const RenderOptions& options, const IndirectLight* indirect = nullptr,
                  RenderStats* stats = nullptr, PrimaryHits* hits = nullptr) const;

  /// Renders as Render() does and returns the packets it traced, in tile order.
  [[nodiscard]] RayCapture CaptureRays(const Camera& camera, std::span<const Light> lights,
                                       const RenderOptions& options) const;

  [[nodiscard]] const RayTracer& tracer() const { return tracer_; }

  /// What shading needs of a triangle, in one 16-byte load (internal).
  struct TriangleShading {
    Vec3 ng;            ///< Scene::GeometricNormal
    uint32_t material;  ///< material index, | kSmooth when the vertex normals vary
  };
  static constexpr uint32_t kSmooth = 0x80000000u;

 private:
  void RenderImpl(Image& image, const Camera& camera, std::span<const Light> lights,
                  const RenderOptions& options, const IndirectLight* indirect, RenderStats* stats,
                  RayCapture* capture, PrimaryHits* hits) const;

  const RayTracer& tracer_;
  uint64_t id_;  ///< tells the renderers apart for PrimaryHits
  const Scene& scene_;
  float epsilon_ = 0;                       ///< shadow ray offset, m (RayEpsilon of the scene)
  std::vector<TriangleShading> triangles_;  ///< per triangle of the scene
};

/// Checks render options, throwing Error naming the field: width and height in [1, 16384], spp
/// in [1, 65536], tileSize 8 or 16.
void ValidateRenderOptions(const RenderOptions& options);

}  // namespace lcgi
