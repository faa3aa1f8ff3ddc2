// `lcgi bench rays <scene>`: ray throughput of the renderer against raw Embree packets on the
// same rays, and the time of a full direct-light frame.
//
// Method. The exact packets of one direct-light frame are captured (Renderer::CaptureRays).
// Then, `frames` times, the renderer renders the frame and the captured packets are traced
// again by raw rtcIntersect16 / rtcOccluded16 calls (RayTracer::raw()), tile by tile in a
// tbb::parallel_for over the same threads. The renderer's stage timers (RenderStats) give per
// tile the time spent generating and tracing its camera rays (primary) and building and tracing
// its shadow rays (shadow); the raw pass times each tile's trace calls the same way (time-stamp
// counter). Each tile's time is the minimum over the frames, which removes the time the thread
// spent preempted on a busy machine; the sum over tiles is the thread-time of one frame, and
// throughput is rays per frame / (that thread-time / threads). The ratios thus compare the cost
// per ray of the renderer's real code path with the bare trace calls on the same rays.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "lcgi/app/bench.h"
#include "lcgi/app/sceneargs.h"
#include "lcgi/render/renderer.h"
#include "lcgi/rt/raytracer.h"
#include "lcgi/util/error.h"
#include "lcgi/util/ticks.h"

namespace lcgi::app {
namespace {

struct BenchRaysArgs {
  SceneArgs scene;
  int width = 1280;  ///< pixels
  int height = 720;  ///< pixels
  int frames = 10;   ///< measured frames (after one warm-up frame)
};

/// Traces the captured packets once with raw Embree calls, tile by tile; returns the wall time
/// and stores each tile's trace time (s) in tileSeconds. work is scratch space for the packets
/// (copied in before the timed part: tracing overwrites them).
double TraceRaw(const RayTracer& tracer, const RayPackets& packets, bool closestHit,
                std::vector<RayHit16>& work, std::vector<double>& tileSeconds) {
  const RayTracer::Raw raw = tracer.raw();
  work.assign(packets.rays.begin(), packets.rays.end());
  const int tiles = static_cast<int>(packets.tileStart.size()) - 1;
  std::vector<uint64_t> ticks(tiles);
  const auto wall0 = std::chrono::steady_clock::now();
  const uint64_t tick0 = Ticks();
  tbb::parallel_for(tbb::blocked_range<int>(0, tiles), [&](const tbb::blocked_range<int>& r) {
    for (int t = r.begin(); t != r.end(); ++t) {
      const uint64_t t0 = Ticks();
      for (uint32_t i = packets.tileStart[t]; i != packets.tileStart[t + 1]; ++i) {
        if (closestHit)
          raw.Intersect16(packets.valid[i].lanes, work[i]);
        else
          raw.Occluded16(packets.valid[i].lanes, work[i]);
      }
      ticks[t] = Ticks() - t0;
    }
  });
  const uint64_t tickSpan = Ticks() - tick0;
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const double secondsPerTick = tickSpan > 0 ? wall / static_cast<double>(tickSpan) : 0.0;
  tileSeconds.resize(tiles);
  for (int t = 0; t < tiles; ++t) tileSeconds[t] = static_cast<double>(ticks[t]) * secondsPerTick;
  return wall;
}

/// Keeps the element-wise minimum of the per-tile times.
template <typename T>
void KeepMin(std::vector<double>& best, const std::vector<T>& times) {
  if (best.empty()) best.assign(times.size(), std::numeric_limits<double>::infinity());
  for (size_t t = 0; t < times.size(); ++t)
    best[t] = std::min(best[t], static_cast<double>(times[t]));
}

double Sum(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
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

  // The packets of one frame; the capture and one raw pass also warm up.
  const RayCapture capture = renderer.CaptureRays(scene.camera, scene.lights, options);
  const uint64_t primaryRays = capture.primary.RayCount(), shadowRays = capture.shadow.RayCount();
  std::vector<RayHit16> work;
  std::vector<double> tileSeconds;
  (void)TraceRaw(tracer, capture.primary, true, work, tileSeconds);

  // Renderer frames and raw passes alternate, so both see the same machine load.
  std::vector<double> rendererTile, rendererPrimary, rendererShadow, rawPrimary, rawShadow;
  std::vector<double> frameSeconds, rawPrimaryWall, rawShadowWall;
  RenderStats sum;
  Image image;
  for (int f = 0; f < a.frames; ++f) {
    RenderStats s;
    renderer.RenderInto(image, scene.camera, scene.lights, options, nullptr, &s);
    if (s.primaryRays != primaryRays || s.shadowRays != shadowRays)
      throw Error("bench rays: the renderer traced other rays than the captured frame");
    frameSeconds.push_back(s.totalSeconds);
    sum.primarySeconds += s.primarySeconds;
    sum.shadowSeconds += s.shadowSeconds;
    sum.shadingSeconds += s.shadingSeconds;
    sum.threads = s.threads;
    KeepMin(rendererTile, s.tileSeconds);
    KeepMin(rendererPrimary, s.tilePrimarySeconds);
    KeepMin(rendererShadow, s.tileShadowSeconds);
    rawPrimaryWall.push_back(TraceRaw(tracer, capture.primary, true, work, tileSeconds));
    KeepMin(rawPrimary, tileSeconds);
    rawShadowWall.push_back(TraceRaw(tracer, capture.shadow, false, work, tileSeconds));
    KeepMin(rawShadow, tileSeconds);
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
    const uint64_t rays = primary ? primaryRays : shadowRays;
    const double renderer = mrays(rays, Sum(primary ? rendererPrimary : rendererShadow));
    const double bare = mrays(rays, Sum(primary ? rawPrimary : rawShadow));
    const double wall = Median(primary ? rawPrimaryWall : rawShadowWall);
    nlohmann::json j = common;
    j["measure"] = primary ? "primary" : "shadow";
    j["rays_per_frame"] = rays;
    j["renderer_mrays_per_s"] = renderer;
    j["raw_mrays_per_s"] = bare;
    j["raw_wall_mrays_per_s"] = wall > 0 ? static_cast<double>(rays) / wall * 1e-6 : 0.0;
    j[primary ? "primary_ratio" : "shadow_ratio"] = bare > 0 ? renderer / bare : 0.0;
    PrintJsonLine(j);
  }
  nlohmann::json frame = common;
  const double median = Median(frameSeconds);
  const double best = *std::min_element(frameSeconds.begin(), frameSeconds.end());
  double mean = 0;
  for (double s : frameSeconds) mean += s / a.frames;
  frame["measure"] = "frame";
  frame["bvh_ms"] = bvhSeconds * 1e3;
  frame["frame_ms_median"] = median * 1e3;
  frame["frame_ms_mean"] = mean * 1e3;
  frame["frame_ms_min"] = best * 1e3;
  frame["fps"] = median > 0 ? 1 / median : 0.0;
  frame["fps_best"] = best > 0 ? 1 / best : 0.0;
  // The frame's thread-time from each tile's fastest render over the frames, spread over the
  // threads: what a frame costs on an otherwise idle machine (ignores load imbalance).
  const double idle = Sum(rendererTile) / threads;
  frame["frame_ms_from_tile_minima"] = idle * 1e3;
  frame["fps_from_tile_minima"] = idle > 0 ? 1 / idle : 0.0;
  // Where a frame's time goes, per thread (thread-seconds / threads, mean over frames), ms.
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
