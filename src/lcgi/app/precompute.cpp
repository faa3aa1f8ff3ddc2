// `lcgi precompute <scene> -o scene.lcgi`: runs the pre-process and writes the cache file.
#include <signal.h>
#include <unistd.h>

#include <tbb/global_control.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "lcgi/app/command.h"
#include "lcgi/app/gioptions.h"
#include "lcgi/app/sceneargs.h"
#include "lcgi/precompute/cache.h"
#include "lcgi/precompute/precompute.h"
#include "lcgi/rt/raytracer.h"
#include "lcgi/util/error.h"

namespace lcgi::app {

namespace {

/// A one-line progress bar with ETA on stderr, redrawn in place; only when stderr is a terminal.
class ProgressBar {
 public:
  ProgressBar() : enabled_(::isatty(STDERR_FILENO) == 1) {}
  ~ProgressBar() { Finish(); }

  void operator()(std::string_view stage, double fraction) {
    if (!enabled_) return;
    const auto now = std::chrono::steady_clock::now();
    if (stage != stage_) {
      Finish();
      stage_ = stage;
      start_ = now;
    }
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    char eta[32] = "";
    if (fraction > 0.02 && fraction < 1)
      std::snprintf(eta, sizeof(eta), " ETA %.0f s", elapsed * (1 - fraction) / fraction);
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(fraction * kWidth + 0.5);
    std::string bar(static_cast<size_t>(filled), '#');
    bar.resize(kWidth, ' ');
    std::fprintf(stderr, "\r%-12.*s [%s] %3.0f%% %5.1f s%-12s", static_cast<int>(stage_.size()),
                 stage_.data(), bar.c_str(), 100 * fraction, elapsed, eta);
    std::fflush(stderr);
    drawn_ = true;
  }

  void Finish() {
    if (drawn_) std::fputc('\n', stderr);
    drawn_ = false;
  }

 private:
  bool enabled_;
  bool drawn_ = false;
  std::string stage_;
  std::chrono::steady_clock::time_point start_;
};

/// The signal (SIGINT, SIGTERM) that asked the pre-process to stop, or 0. The handler only
/// stores it; the progress callback throws Interrupted at the next report, so the stages unwind
/// and the cache file is never touched (the old one stays as it was). A second signal of the
/// same kind ends the process at once (SA_RESETHAND), still before the cache file is renamed.
std::atomic<int> gStopSignal{0};
static_assert(std::atomic<int>::is_always_lock_free);

extern "C" void OnStopSignal(int sig) {
  gStopSignal.store(sig, std::memory_order_relaxed);
}

struct Interrupted : Error {
  using Error::Error;
};

void InstallStopHandlers() {
  struct sigaction action = {};
  action.sa_handler = OnStopSignal;
  action.sa_flags = SA_RESETHAND;
  sigemptyset(&action.sa_mask);
  ::sigaction(SIGINT, &action, nullptr);
  ::sigaction(SIGTERM, &action, nullptr);
}

void ThrowIfStopped(std::string_view stage, const std::string& output) {
  if (const int sig = gStopSignal.load(std::memory_order_relaxed))
    throw Interrupted(std::string(sig == SIGINT ? "interrupted (SIGINT)" : "stopped (SIGTERM)") +
                      " during " + std::string(stage) + "; " + output +
                      " was not written (an existing file is unchanged)");
}

struct Args {
  SceneArgs scene;
  std::string output;
  PrecomputeOptions options;
  std::optional<int> threads;
  bool quiet = false;
};

int Run(const Args& args) {
  std::unique_ptr<tbb::global_control> threads;
  if (args.threads)
    threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                    static_cast<size_t>(*args.threads));
  const auto start = std::chrono::steady_clock::now();
  InstallStopHandlers();
  // Fail fast, before the scene is even loaded, when the requested counts cannot fit in memory
  // (the pre-process checks again with the counts it found, before allocating the visibility).
  if (args.options.pointSpacing == 0 && args.options.vplSpacing == 0)
    CheckPrecomputeMemory(args.options.points, args.options.vpls, args.options.memoryLimit);
  const Scene scene = LoadSceneFromArgs(args.scene);
  const RayTracer tracer(scene);
  ProgressBar bar;
  ProgressFn progress = [&bar, &args](std::string_view stage, double f) {
    ThrowIfStopped(stage, args.output);
    if (!args.quiet) bar(stage, f);
  };
  Precomputed pre;
  try {
    pre = Precompute(scene, tracer, args.options, progress);
    ThrowIfStopped("the pre-process", args.output);
    SaveCache(args.output, pre, {.progress = progress});
  } catch (const Interrupted& e) {
    bar.Finish();
    std::fprintf(stderr, "lcgi: %s\n", e.what());
    return 128 + gStopSignal.load();
  }
  bar.Finish();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!args.quiet) {
    const PrecomputeStats& s = pre.stats;
    std::printf(
        "%s: %zu sources, %zu points (spacing %.4g m, %.2f s), %zu VPLs (spacing %.4g m, %.2f s)\n",
        scene.name.c_str(), s.sources, pre.points.size(), pre.parameters.pointSpacing,
        s.pointSeconds, pre.vpls.size(), pre.parameters.vplSpacing, s.vplSeconds);
    for (const auto& [name, d] : {std::pair{"points", s.pointDarts}, std::pair{"vpls", s.vplDarts}})
      std::printf(
          "  %s: %llu darts (%llu missed, %llu needed AO), %u by the normal rule, %d run(s)%s\n",
          name, static_cast<unsigned long long>(d.darts), static_cast<unsigned long long>(d.misses),
          static_cast<unsigned long long>(d.aoCandidates), d.byNormalRule, d.iterations,
          d.budgetReached ? ", dart budget reached" : "");
    std::printf("light trees %.2f s; visibility %.2f s (%.3g rays, %.3g rays/s, %.1f%% visible)\n",
                s.treeSeconds, s.visibility.seconds, static_cast<double>(s.visibility.rays),
                s.visibility.seconds > 0
                    ? static_cast<double>(s.visibility.rays) / s.visibility.seconds
                    : 0.0,
                s.visibility.pairs ? 100.0 * static_cast<double>(s.visibility.visible) /
                                         static_cast<double>(s.visibility.pairs)
                                   : 0.0);
    std::printf("wrote %s in %.2f s\n", args.output.c_str(), seconds);
  }
  return 0;
}

const Registrar kRegistrar{
    {"precompute", "runs the pre-process (points, VPLs, light trees, visibility) into a cache file",
     [](CLI::App& app) -> std::function<int()> {
       auto args = std::make_shared<Args>();
       AddSceneOptions(app, args->scene);
       app.add_option("-o,--output", args->output, "cache file to write")->required();
       AddPrecomputeOptions(app, args->options, "--seed");
       app.add_option("--threads", args->threads, "worker threads (default: all cores)")
           ->check(CLI::Range(1, 1024));
       app.add_flag("-q,--quiet", args->quiet, "no progress bar, no summary");
       return [args] { return Run(*args); };
     }}};

}  // namespace

}  // namespace lcgi::app
