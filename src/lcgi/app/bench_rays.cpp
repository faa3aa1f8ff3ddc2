// `lcgi bench rays <scene>`: ray throughput of the renderer against raw Embree packets on the
// same rays, and the time of a full direct-light frame.
//
// Method. The renderer renders `frames` direct-light frames; its stage timers (RenderStats)
// give the thread-seconds spent generating and tracing camera rays (primary) and setting up and
// tracing shadow rays (shadow). Then the exact packets of one such frame are captured
// (Renderer::CaptureRays) and traced again after each frame by raw rtcIntersect16 /
// rtcOccluded16 calls (RayTracer::raw()) in a tbb::parallel_for over the same threads, timed the
// same way (time-stamp counter around each chunk of 16 packets, summed over threads). Throughput
// is rays per thread-second times the thread count, so the ratios compare the cost per ray of
// the renderer's code path with the cost of the bare trace calls.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <limits>
#include <memory>
#include <string>

#include "lcgi/app/bench.h"
#include "lcgi/app/sceneargs.h"
#include "lcgi/render/renderer.h"
#include "lcgi/rt/raytracer.h"
#include "lcgi/util/error.h"

#if defined(__x86_64__) || defined(__i386__)
#include <x86intrin.h>
#endif

namespace lcgi::app {
namespace {

inline uint64_t Ticks() {
#if defined(__x86_64__) || defined(__i386__)
  return __rdtsc();
#else
  return static_cast<uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
#endif
}

struct BenchRaysArgs {
  SceneArgs scene;
  int width = 1280;  ///< pixels
  int height = 720;  ///< pixels
  int frames = 10;   ///< measured frames (after one warm-up frame)
};

struct RawResult {
  double threadSeconds = 0;  ///< summed over threads, s
  double wallSeconds = 0;    ///< s
  uint64_t rays = 0;
};

/// Traces the captured packets once with raw Embree calls, adding to result. work is scratch
/// space for the packets (they are copied in before the timed part: tracing changes them).
void TraceRaw(const RayTracer& tracer, const RayPackets& packets, bool closestHit,
              std::vector<RayHit16>& work, RawResult& result) {
  const RayTracer::Raw raw = tracer.raw();
  work.assign(packets.rays.begin(), packets.rays.end());
  std::atomic<uint64_t> ticks{0};
  const auto wall0 = std::chrono::steady_clock::now();
  const uint64_t tick0 = Ticks();
  tbb::parallel_for(tbb::blocked_range<size_t>(0, work.size(), 16),
                    [&](const tbb::blocked_range<size_t>& r) {
                      const uint64_t t0 = Ticks();
                      for (size_t i = r.begin(); i != r.end(); ++i) {
                        if (closestHit)
                          raw.Intersect16(packets.valid[i].lanes, work[i]);
                        else
                          raw.Occluded16(packets.valid[i].lanes, work[i]);
                      }
                      ticks += Ticks() - t0;
                    });
  const uint64_t tickSpan = Ticks() - tick0;
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const double secondsPerTick = tickSpan > 0 ? wall / static_cast<double>(tickSpan) : 0.0;
  result.threadSeconds += static_cast<double>(ticks) * secondsPerTick;
  result.wallSeconds += wall;
  result.rays += packets.RayCount();
}

int Run(const BenchRaysArgs& a) {
  if (a.frames < 1 || a.frames > 100000)
    throw Error("--frames: " + std::to_string(a.frames) + " is not in [1, 100000]");
  RenderOptions options;
  options.width = a.width;
  options.height = a.height;
  options.terms = LightingTerms::kDirectOnly;
  try {
    ValidateRenderOptions(options);
  } catch (const Error& e) {
    throw Error(std::string("--") + e.what());
  }
  const Scene scene = LoadSceneFromArgs(a.scene);
  const auto bvh0 = std::chrono::steady_clock::now();
  const RayTracer tracer(scene);
  const double bvhSeconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - bvh0).count();
  const Renderer renderer(tracer);

  // The exact packets of one frame, for the raw trace; the capture pass also warms up.
  const RayCapture capture = renderer.CaptureRays(scene.camera, scene.lights, options);
  std::vector<RayHit16> work;
  RawResult rawPrimary, rawShadow;
  TraceRaw(tracer, capture.primary, true, work, rawPrimary);  // warm-up
  rawPrimary = {};

  // Renderer frames and raw passes alternate, so both see the same machine load.
  RenderStats sum;
  double best = std::numeric_limits<double>::infinity();
  Image image;
  for (int f = 0; f < a.frames; ++f) {
    RenderStats s;
    renderer.RenderInto(image, scene.camera, scene.lights, options, nullptr, &s);
    sum.totalSeconds += s.totalSeconds;
    sum.primarySeconds += s.primarySeconds;
    sum.shadowSeconds += s.shadowSeconds;
    sum.shadingSeconds += s.shadingSeconds;
    sum.primaryRays += s.primaryRays;
    sum.shadowRays += s.shadowRays;
    sum.threads = s.threads;
    best = std::min(best, s.totalSeconds);
    TraceRaw(tracer, capture.primary, true, work, rawPrimary);
    TraceRaw(tracer, capture.shadow, false, work, rawShadow);
  }

  const double threads = sum.threads;
  auto mrays = [threads](uint64_t rays, double threadSeconds) {
    return threadSeconds > 0 ? static_cast<double>(rays) / (threadSeconds / threads) * 1e-6 : 0.0;
  };
  const nlohmann::json common = {{"bench", "rays"},
                                 {"scene", scene.name},
                                 {"triangles", scene.triangles.size()},
                                 {"lights", scene.lights.size()},
                                 {"width", a.width},
                                 {"height", a.height},
                                 {"frames", a.frames},
                                 {"threads", sum.threads}};
  for (int k = 0; k < 2; ++k) {
    const bool primary = k == 0;
    const RawResult& raw = primary ? rawPrimary : rawShadow;
    const uint64_t rays = primary ? sum.primaryRays : sum.shadowRays;
    const double renderer = mrays(rays, primary ? sum.primarySeconds : sum.shadowSeconds);
    const double bare = mrays(raw.rays, raw.threadSeconds);
    nlohmann::json j = common;
    j["measure"] = primary ? "primary" : "shadow";
    j["rays_per_frame"] = rays / static_cast<uint64_t>(a.frames);
    j["renderer_mrays_per_s"] = renderer;
    j["raw_mrays_per_s"] = bare;
    j["raw_wall_mrays_per_s"] =
        raw.wallSeconds > 0 ? static_cast<double>(raw.rays) / raw.wallSeconds * 1e-6 : 0.0;
    j[primary ? "primary_ratio" : "shadow_ratio"] = bare > 0 ? renderer / bare : 0.0;
    PrintJsonLine(j);
  }
  nlohmann::json frame = common;
  const double mean = sum.totalSeconds / a.frames;
  frame["measure"] = "frame";
  frame["bvh_ms"] = bvhSeconds * 1e3;
  frame["frame_ms_mean"] = mean * 1e3;
  frame["frame_ms_min"] = best * 1e3;
  frame["fps"] = mean > 0 ? 1 / mean : 0.0;
  // Where a frame's time goes, per thread (thread-seconds / threads), ms.
  frame["primary_ms"] = sum.primarySeconds / threads / a.frames * 1e3;
  frame["shadow_ms"] = sum.shadowSeconds / threads / a.frames * 1e3;
  frame["shading_ms"] = sum.shadingSeconds / threads / a.frames * 1e3;
  PrintJsonLine(frame);
  return 0;
}

const BenchRegistrar kRegistrar{
    {"rays",
     "renderer ray throughput vs raw Embree packets on the same rays, and direct-light frame time",
     [](CLI::App& app) -> std::function<int()> {
       auto args = std::make_shared<BenchRaysArgs>();
       AddSceneOptions(app, args->scene);
       app.add_option("--width", args->width, "image width, pixels")->capture_default_str();
       app.add_option("--height", args->height, "image height, pixels")->capture_default_str();
       app.add_option("--frames", args->frames, "measured frames")->capture_default_str();
       return [args] { return Run(*args); };
     }}};

}  // namespace
}  // namespace lcgi::app
