#include "lcgi/app/gioptions.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "lcgi/app/validators.h"
#include "lcgi/precompute/cache.h"
#include "lcgi/precompute/cachedprecompute.h"
#include "lcgi/util/error.h"

namespace lcgi::app {

void AddPrecomputeOptions(CLI::App& app, PrecomputeOptions& o, const std::string& seedName) {
  app.add_option("--points", o.points, "target number of points (when no spacing)")
      ->capture_default_str()
      ->check(CLI::Range(1u, kMaxPoints));
  app.add_option("--vpls", o.vpls, "target number of VPLs (when no spacing)")
      ->capture_default_str()
      ->check(CLI::Range(1u, kMaxVpls));
  app.add_option("--point-spacing", o.pointSpacing,
                 "base Poisson-disc radius of the points, m (overrides --points)")
      ->check(FinitePositive("m"));
  app.add_option("--vpl-spacing", o.vplSpacing,
                 "base Poisson-disc radius of the VPLs, m (overrides --vpls)")
      ->check(FinitePositive("m"));
  app.add_option(seedName, o.seed, "random seed of the pre-process")
      ->capture_default_str()
      ->check(Unsigned());
}

void AddGiOptions(CLI::App& app, GiArgs& args, bool withSwitch) {
  if (withSwitch) app.add_flag("--gi", args.enabled, "add one diffuse bounce of indirect light");
  app.add_option("--cache", args.cache,
                 "pre-process cache file: read when valid, else built and written");
  app.add_flag("--rebuild", args.rebuild, "rebuild the cache even when it is valid");
  AddPrecomputeOptions(app, args.pre, "--pre-seed");
  app.add_option("--tau", args.gi.cuts.tau, "Lightcuts relative error threshold")
      ->capture_default_str()
      ->check(FiniteRange(0, 10));
  app.add_option("--max-cut", args.gi.cuts.maxCut, "largest cut size")
      ->capture_default_str()
      ->check(CLI::Range(1u, 10000000u));
  app.add_option(
         "--bound", args.bound,
         "cluster bound: sphere, box, brute (exact sum) or auto (fastest for the VPL count)")
      ->capture_default_str()
      ->check(CLI::IsMember({"sphere", "box", "brute", "auto"}));
  app.add_option("--clamp", args.clamp,
                 "largest M*G of one VPL, 1/m^2: auto (1 / VPL spacing^2), off, or a value")
      ->capture_default_str()
      ->check(CLI::Validator(
          [](std::string& v) -> std::string {
            if (v == "auto" || v == "off") return "";
            char* end = nullptr;
            const float f = std::strtof(v.c_str(), &end);
            if (v.empty() || *end != '\0' || !std::isfinite(f) || !(f > 0))
              return "must be auto, off or a positive number (1/m^2), not '" + v + "'";
            return "";
          },
          "auto|off|VALUE"));
  AddCutSwitches(app, args.gi.cuts.reuseCuts, args.gi.cuts.visibilityBound);
  AddKeptCellsOption(app, args.gi.energy.keepCells);
  AddTermCacheOption(app, args.termCacheMb);
  app.add_flag("--nearest", args.nearest, "nearest-point lookup instead of interpolation");
}

void AddKeptCellsOption(CLI::App& app, bool& keepCells) {
  app.add_flag("!--no-kept-cells", keepCells,
               "every frame's Voronoi cells searched afresh (not started from the last "
               "frame's neighbours; the same light to rounding)");
}

void AddTermCacheOption(CLI::App& app, uint32_t& megabytes) {
  app.add_option("--term-cache", megabytes,
                 "MB of exactly summed clusters' light terms kept from frame to frame (0: none; "
                 "the first frame is slower, the later ones faster)")
      ->capture_default_str()
      ->check(CLI::Range(0u, 1u << 20));
}

void AddTemporalCutsOption(CLI::App& app, bool& temporalCuts) {
  app.add_flag("--temporal-cuts,!--no-temporal-cuts", temporalCuts,
               "start each group of points' cut from its cut of the last frame (faster while the "
               "light moves; a frame then depends on the frames before)")
      ->capture_default_str();
}

void AddCutSwitches(CLI::App& app, bool& reuseCuts, bool& visibilityBound) {
  app.add_flag("!--no-cut-reuse", reuseCuts,
               "every point refines its own cut from the root (no cut shared by 16 neighbours)");
  app.add_flag("!--no-visibility-bound", visibilityBound,
               "Lightcuts without the visibility bound (thesis 4.2.1: clusters with no "
               "visible light are no longer skipped)");
}

float ResolveClamp(const std::string& clamp, float vplSpacing) {
  if (clamp == "off") return 0;
  if (clamp == "auto") return vplSpacing > 0 ? 1 / (vplSpacing * vplSpacing) : 0;
  return std::strtof(clamp.c_str(), nullptr);
}

std::string FrameMethod(const std::string& bound, bool bruteForce) {
  if (bruteForce) return "brute";
  return bound == "auto" ? "sphere" : bound;
}

GiOptions ResolveGiOptions(const GiArgs& args, const Precomputed& pre) {
  GiOptions o = args.gi;
  o.cuts.clamp = ResolveClamp(args.clamp, pre.parameters.vplSpacing);
  o.termCacheBytes = size_t{args.termCacheMb} << 20;
  if (args.bound == "brute")
    o.method = GiMethod::kBruteForce;
  else if (args.bound == "auto")
    o.method = GiMethod::kAuto;
  else {
    o.method = GiMethod::kLightcuts;
    o.cuts.bound = args.bound == "box" ? Bound::kBox : Bound::kSphere;
  }
  return o;
}

namespace {

double SecondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

GiSession::GiSession(const Scene& scene, const RayTracer& tracer, const GiArgs& args) {
  const bool haveFile = !args.cache.empty() && std::filesystem::exists(args.cache);
  if (haveFile && !args.rebuild) {
    try {
      pre_ = std::make_unique<Precomputed>(LoadCache(args.cache, CacheValidFor(scene, args.pre)));
    } catch (const Error& e) {
      throw Error(std::string(e.what()) + " (--rebuild replaces the file)");
    }
    origin_ = "read " + args.cache;
  } else {
    const auto start = std::chrono::steady_clock::now();
    const bool bar = !args.quiet && ::isatty(STDERR_FILENO) == 1;
    ProgressFn progress;
    if (bar)
      progress = [](std::string_view stage, double f) {
        std::fprintf(stderr, "\rpre-process: %-12.*s %3.0f%%", static_cast<int>(stage.size()),
                     stage.data(), 100 * f);
        std::fflush(stderr);
      };
    pre_ = std::make_unique<Precomputed>(Precompute(scene, tracer, args.pre, progress));
    if (bar) std::fputc('\n', stderr);
    char buf[64];
    std::snprintf(buf, sizeof(buf), "built in %.2f s", SecondsSince(start));
    origin_ = buf;
    if (!args.cache.empty()) {
      SaveCache(args.cache, *pre_);
      origin_ += ", written to " + args.cache;
    }
  }
  pipeline_ = std::make_unique<GiPipeline>(tracer, *pre_, ResolveGiOptions(args, *pre_));
  points_ = std::make_unique<PointSet>(pre_->points);
  lookup_ = args.nearest ? Lookup::kNearest : Lookup::kInterpolate;
}

void GiSession::Update(std::span<const Light> lights, GiFrameStats* stats) {
  const std::vector<Rgb>& e = pipeline_->Update(lights, stats);
  if (light_) {
    light_->SetIrradiance(e);
  } else {
    light_ = std::make_unique<PointSetLight>(*points_, e, lookup_);
  }
}

}  // namespace lcgi::app
