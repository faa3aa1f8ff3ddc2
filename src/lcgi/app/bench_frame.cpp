// `lcgi bench frame <scene>`: frames per second of the whole interactive loop with indirect light
// while the light moves: per frame the run-time stage (GiSession::Update: VPL update, tree
// refresh, cuts) at the next pose of the light animation, then a render with the indirect light.
// One untimed warm-up frame; then --frames frames at 1/30 s steps of animation time. Prints one
// JSON line: fps from the median frame, the mean, and the per-stage medians. The machine may be
// shared: the process CPU time of the GI update and of the render is reported too, with the frame
// rate the CPU time allows on idle cores (threads / CPU time per frame; an upper estimate).
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <vector>

#include "lcgi/app/bench.h"
#include "lcgi/app/gioptions.h"
#include "lcgi/app/sceneargs.h"
#include "lcgi/app/validators.h"
#include "lcgi/app/viewanimation.h"
#include "lcgi/render/renderer.h"
#include "lcgi/rt/raytracer.h"
#include "lcgi/util/error.h"
#include "lcgi/util/threads.h"

namespace lcgi::app {
namespace {

struct BenchFrameArgs {
  SceneArgs scene;
  GiArgs gi;
  int width = 1280;          ///< pixels
  int height = 720;          ///< pixels
  int frames = 30;           ///< measured frames
  double step = 1.0 / 30;    ///< animation time between frames, s
  bool primaryReuse = true;  ///< the camera rays' hits kept from frame to frame (PrimaryHits)
};

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0 : s / v.size();
}

/// CPU time of the process (user + system, all threads), s.
double ProcessCpuSeconds() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

int Run(const BenchFrameArgs& a) {
  RenderOptions options;
  options.width = a.width;
  options.height = a.height;
  try {
    ValidateRenderOptions(options);
  } catch (const Error& e) {
    throw Error(std::string("--") + e.what());
  }
  const Scene scene = LoadSceneFromArgs(a.scene);
  const RayTracer tracer(scene);
  const Renderer renderer(tracer);
  GiArgs gi = a.gi;
  gi.quiet = true;
  GiSession session(scene, tracer, gi);
  const Precomputed& pre = session.precomputed();
  Image image;
  PrimaryHits hits;
  using Clock = std::chrono::steady_clock;
  double giCpu = 0, renderCpu = 0;  // s, summed over the measured frames
  auto frame = [&](int f, GiFrameStats& s, RenderStats& r) {
    const std::vector<Light> lights =
        MovingLights(scene, PathStart(a.scene) + static_cast<float>(f * a.step));
    const double c0 = ProcessCpuSeconds();
    session.Update(lights, &s);
    const double c1 = ProcessCpuSeconds();
    renderer.RenderInto(image, scene.camera, lights, options, &session.indirect(), &r,
                        a.primaryReuse ? &hits : nullptr);
    giCpu += c1 - c0;
    renderCpu += ProcessCpuSeconds() - c1;
  };
  {
    GiFrameStats s;
    RenderStats r;
    frame(0, s, r);  // warm-up: first touches of the buffers
    giCpu = renderCpu = 0;
  }
  std::vector<double> total, vpl, tree, cuts, update, render, cut;
  int bruteFrames = 0;  // --bound auto chooses per frame
  const double cpu0 = ProcessCpuSeconds();
  const auto start = Clock::now();
  for (int f = 1; f <= a.frames; ++f) {
    GiFrameStats s;
    RenderStats r;
    const auto t0 = Clock::now();
    frame(f, s, r);
    total.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    vpl.push_back(s.vplMs);
    tree.push_back(s.treeMs);
    cuts.push_back(s.cutsMs);
    update.push_back(s.vplMs + s.treeMs + s.cutsMs);
    render.push_back(r.totalSeconds * 1e3);
    if (!s.bruteForce) cut.push_back(s.meanCut);
    bruteFrames += s.bruteForce;
  }
  const double wall = std::chrono::duration<double>(Clock::now() - start).count();
  const double cpu = ProcessCpuSeconds() - cpu0;
  const double median = Median(total);
  const bool brute = session.pipeline().usesBruteForce();  // the last frame's
  const int threads = WorkerThreads();
  const double cpuPerFrame = 1e3 * cpu / a.frames;  // ms
  PrintJsonLine({
      {"bench", "frame"},
      {"scene", scene.name},
      {"width", a.width},
      {"height", a.height},
      {"frames", a.frames},
      {"points", pre.points.size()},
      {"vpls", pre.vpls.size()},
      {"method", FrameMethod(a.gi.bound, brute)},
      {"bound", a.gi.bound},
      {"brute_frames", bruteFrames},
      {"temporal_cuts", a.gi.gi.temporalCuts},
      {"primary_reuse", a.primaryReuse},
      {"tau", a.gi.gi.cuts.tau},
      {"threads", threads},
      {"light_moves", true},
      {"own_animation", HasOwnAnimation(scene)},
      {"fps", median > 0 ? 1e3 / median : 0},
      {"fps_mean", wall > 0 ? a.frames / wall : 0},
      {"frame_ms_median", median},
      {"frame_ms_mean", Mean(total)},
      {"frame_ms_min", *std::min_element(total.begin(), total.end())},
      {"frame_ms_max", *std::max_element(total.begin(), total.end())},
      {"vpl_update_ms", Median(vpl)},
      {"tree_refresh_ms", Median(tree)},
      {"cuts_ms", Median(cuts)},
      {"render_ms", Median(render)},
      {"gi_ms", Median(vpl) + Median(tree) + Median(cuts)},
      {"gi_ms_max", *std::max_element(update.begin(), update.end())},
      {"render_ms_max", *std::max_element(render.begin(), render.end())},
      {"mean_cut", Mean(cut)},
      {"cpu_utilisation", wall > 0 ? cpu / wall : 0},
      {"gi_cpu_ms", 1e3 * giCpu / a.frames},
      {"render_cpu_ms", 1e3 * renderCpu / a.frames},
      {"frame_cpu_ms", cpuPerFrame},
      {"fps_idle_estimate", cpuPerFrame > 0 ? threads * 1e3 / cpuPerFrame : 0},
  });
  return 0;
}

const BenchRegistrar kRegistrar{
    {"frame", "frames per second with indirect light while the light moves",
     [](CLI::App& app) -> std::function<int()> {
       auto a = std::make_shared<BenchFrameArgs>();
       AddSceneOptions(app, a->scene);
       AddGiOptions(app, a->gi, /*withSwitch=*/false);
       a->gi.gi.temporalCuts = true;
       AddTemporalCutsOption(app, a->gi.gi.temporalCuts);
       app.add_option("--width", a->width, "image width, pixels")->capture_default_str();
       app.add_option("--height", a->height, "image height, pixels")->capture_default_str();
       app.add_option("--frames", a->frames, "measured frames")
           ->capture_default_str()
           ->check(CLI::Range(1, 100000));
       app.add_flag("!--no-primary-reuse", a->primaryReuse,
                    "trace the camera rays every frame instead of keeping their hits while the "
                    "camera stays (as view does)");
       app.add_option("--step", a->step, "animation time between frames, s")
           ->check(FiniteRange(0, 1e6, "s"))
           ->capture_default_str();
       return [a] { return Run(*a); };
     }}};

}  // namespace
}  // namespace lcgi::app
