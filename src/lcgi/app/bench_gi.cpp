// `lcgi bench gi <scene>`: the per-frame stage (VPL update, tree refresh, cuts) against the brute
// force on the same points in the same run, over VPL counts, error thresholds and bounds.
//
// For each VPL count the pre-process runs once (not timed here: `bench precompute` does that).
// For each bound and tau, the frame is updated `--frames` times at poses along the scene's light
// animation, spread over its period; with `--step S`, at consecutive poses S seconds of
// animation apart as the viewer shows them (bench frame's motion), where `--temporal-cuts`
// starts each group's cut from its cut of the frame before (the first frame from the root). The
// reported times are medians over the frames. The brute force (vectorised, and
// once the scalar loop, the thesis' baseline) runs on the same points and VPL intensities, and the
// cut result's error is measured against it per point on luminance. Where the cut time goes:
// group_nodes is the mean number of 16-wide node evaluations per group of 16 receivers (bound
// and estimate), group_bounds of those the bounds computed (not kept from the frame before),
// group_start_nodes the nodes of the cut kept from the frame before that a group started from
// (temporal cuts), group_exact_lights the mean number of lights per group summed exactly (the
// small clusters of CutOptions::exactLeaves, each light for the group's 16 receivers).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "lcgi/app/bench.h"
#include "lcgi/app/gioptions.h"
#include "lcgi/app/sceneargs.h"
#include "lcgi/app/validators.h"
#include "lcgi/app/viewanimation.h"
#include "lcgi/precompute/cachedprecompute.h"
#include "lcgi/precompute/precompute.h"
#include "lcgi/rt/raytracer.h"
#include "lcgi/runtime/bruteforce.h"
#include "lcgi/runtime/gipipeline.h"
#include "lcgi/runtime/lanes.h"
#include "lcgi/runtime/lightcuts.h"
#include "lcgi/runtime/receivergroups.h"
#include "lcgi/runtime/vplenergy.h"
#include "lcgi/util/error.h"
#include "lcgi/util/threads.h"

namespace lcgi::app {
namespace {

struct BenchGiArgs {
  SceneArgs scene;
  uint32_t points = 20000;
  std::string vpls = "617,6506";
  std::string tau = "0.02";
  std::string bounds = "sphere,box";
  int frames = 3;
  uint64_t seed = 1;
  bool scalar = true;           ///< also time the scalar brute force (thesis baseline)
  bool reuseCuts = true;        ///< CutOptions::reuseCuts
  uint32_t termCacheMb = 256;   ///< GiOptions::termCacheBytes, MB
  bool visibilityBound = true;  ///< CutOptions::visibilityBound
  std::string cacheDir;         ///< --cache-dir: pre-processes kept there across runs
  double step = 0;              ///< animation time between frames, s; 0: spread over the period
  bool temporalCuts = false;    ///< GiOptions::temporalCuts
  bool keepCells = true;        ///< VplEnergyOptions::keepCells
};

// A comma-separated list of numbers in [lo, hi] (whole numbers for an integral T). Read as
// double first: an unsigned extraction would wrap "-5" around to 4294967291.
template <class T>
std::vector<T> ParseList(const std::string& text, const std::string& option, double lo, double hi) {
  std::vector<T> out;
  for (const std::string& item : SplitList(text, option)) {
    std::stringstream is(item);
    double v = 0;
    if (!(is >> v) || !is.eof()) throw Error(option + ": '" + item + "' is not a number");
    if (std::is_integral_v<T> && v != std::floor(v))
      throw Error(option + ": '" + item + "' is not a whole number");
    if (!(v >= lo && v <= hi)) {
      char range[64];
      std::snprintf(range, sizeof(range), "[%.9g, %.9g]", lo, hi);
      throw Error(option + ": " + item + " is not in " + range);
    }
    out.push_back(static_cast<T>(v));
  }
  return out;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

template <class F>
double TimeMs(F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

/// Mean and 99th percentile of the per-point relative luminance error of e against ref, over
/// the points whose reference is above 1e-3 of the mean reference (dark points have no
/// meaningful relative error).
std::pair<double, double> RelativeError(std::span<const Rgb> e, std::span<const Rgb> ref) {
  double mean = 0;
  for (const Rgb& r : ref) mean += r.Luminance();
  mean /= std::max<size_t>(1, ref.size());
  std::vector<double> err;
  for (size_t j = 0; j < ref.size(); ++j) {
    const double r = ref[j].Luminance();
    if (r > 1e-3 * mean) err.push_back(std::abs(e[j].Luminance() - r) / r);
  }
  if (err.empty()) return {0, 0};
  double sum = 0;
  for (double x : err) sum += x;
  std::sort(err.begin(), err.end());
  return {sum / err.size(), err[std::min(err.size() - 1, err.size() * 99 / 100)]};
}

int Run(const BenchGiArgs& args) {
  const Scene scene = LoadSceneFromArgs(args.scene);
  const RayTracer tracer(scene);
  const auto vplCounts = ParseList<uint32_t>(args.vpls, "--vpls", 1, 1e7);
  const auto taus = ParseList<float>(args.tau, "--tau", 0, 10);
  const std::vector<std::string> bounds = SplitList(args.bounds, "--bound");
  for (const std::string& b : bounds)
    if (b != "sphere" && b != "box") throw Error("--bound: '" + b + "' is not sphere or box");
  if (args.temporalCuts && args.step == 0)
    throw Error(
        "--temporal-cuts: needs --step (consecutive frames; the default poses are far apart)");
  const int threads = WorkerThreads();
  if (!args.cacheDir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(args.cacheDir, ec);
    if (!std::filesystem::is_directory(args.cacheDir))
      throw Error("--cache-dir: " + args.cacheDir + " is not a folder and cannot be made one" +
                  (ec ? " (" + ec.message() + ")" : std::string()));
  }
  for (uint32_t m : vplCounts) {
    PrecomputeOptions po;
    po.points = args.points;
    po.vpls = m;
    po.seed = args.seed;
    Precomputed pre;
    bool read = false;  // from --cache-dir
    if (args.cacheDir.empty()) {
      pre = Precompute(scene, tracer, po);
    } else {
      const std::string path = (std::filesystem::path(args.cacheDir) /
                                CacheFileName(scene.name, args.points, m, args.seed))
                                   .string();
      CachedPrecompute cached = LoadOrPrecompute(path, scene, tracer, po);
      if (!cached.stale.empty()) std::fprintf(stderr, "lcgi: %s; rebuilt\n", cached.stale.c_str());
      pre = std::move(cached.pre);
      read = cached.read;
    }
    // Poses along the animation, or the static light (no animation, or a pose given with
    // --light-time or the --light-* overrides); with --step, the viewer's motion from
    // --light-time on.
    const bool path = scene.animation.enabled && !args.scene.lightTime;
    std::vector<std::vector<Light>> poses;
    for (int f = 0; f < args.frames; ++f) {
      if (args.step > 0) {
        poses.push_back(
            MovingLights(scene, PathStart(args.scene) + static_cast<float>(f * args.step)));
      } else {
        poses.push_back(path ? LightsAt(scene, scene.animation.period * (f + 0.5f) / args.frames)
                             : scene.lights);
      }
    }
    // Brute force reference, per pose.
    GiOptions bo;
    bo.method = GiMethod::kBruteForce;
    GiPipeline brute(tracer, pre, bo);
    std::vector<std::vector<Rgb>> reference;
    std::vector<double> bruteMs, bruteCpu;
    for (const auto& lights : poses) {
      GiFrameStats s;
      reference.push_back(brute.Update(lights, &s));
      bruteMs.push_back(s.cutsMs);
      bruteCpu.push_back(s.cutsCpuMs);
    }
    const double pairs = static_cast<double>(pre.points.size()) * pre.vpls.size();
    const double bruteMedian = Median(bruteMs), bruteCpuMedian = Median(bruteCpu);
    double scalarMs = 0;
    if (args.scalar) {
      std::vector<Rgb> out(pre.points.size());
      BruteForceOptions so;
      so.vectorised = false;
      scalarMs = TimeMs([&] {
        BruteForceIrradiance(brute.vpls(), brute.vplIntensity(), pre.points, pre.visibility, out,
                             so);
      });
    }
    for (const std::string& b : bounds)
      for (float tau : taus) {
        GiOptions o;
        o.method = GiMethod::kLightcuts;
        o.cuts.tau = tau;
        o.cuts.bound = b == "box" ? Bound::kBox : Bound::kSphere;
        o.cuts.reuseCuts = args.reuseCuts;
        o.cuts.visibilityBound = args.visibilityBound;
        o.termCacheBytes = size_t{args.termCacheMb} << 20;
        o.temporalCuts = args.temporalCuts;
        o.energy.keepCells = args.keepCells;
        GiPipeline cuts(tracer, pre, o);
        std::vector<double> vplMs, treeMs, cutMs, cutCpu, frameCpu, meanCut, errMean, errP99;
        std::vector<double> vplCpu, shadowCpu, escapeCpu, cellsCpu, sites, cellsKept, freshMs,
            freshCells;
        double nodes = 0, exactLights = 0, groupNodes = 0, exactStored = 0, firstCuts = 0,
               startNodes = 0, boundEvaluations = 0;
        int restarts = 0;
        size_t termBytes = 0;  // the most the term cache held after a frame
        for (size_t f = 0; f < poses.size(); ++f) {
          GiFrameStats s;
          const std::vector<Rgb>& e = cuts.Update(poses[f], &s);
          vplMs.push_back(s.vplMs);
          vplCpu.push_back(s.vplCpuMs);
          shadowCpu.push_back(s.energy.shadowMs);
          escapeCpu.push_back(s.energy.escapeMs);
          cellsCpu.push_back(s.energy.cellsMs);
          sites.push_back(s.energy.sites + s.energy.escapeSites + s.energy.hitSamples);
          cellsKept.push_back(s.energy.cellsKept);
          if (args.keepCells) {  // the same VPL update with every cell searched, side by side
            VplEnergyStats fresh;
            freshMs.push_back(TimeMs(
                [&] { (void)ComputeVplPower(tracer, pre.vpls, poses[f], o.energy, &fresh); }));
            freshCells.push_back(fresh.cellsMs);
          }
          treeMs.push_back(s.treeMs);
          cutMs.push_back(s.cutsMs);
          if (f == 0) firstCuts = s.cutsMs;
          cutCpu.push_back(s.cutsCpuMs);
          frameCpu.push_back(s.vplCpuMs + s.treeCpuMs + s.cutsCpuMs);
          meanCut.push_back(s.meanCut);
          restarts += s.cuts.termCacheRestarted;
          termBytes = std::max(termBytes, cuts.termCache().bytes());
          nodes += s.meanCut * pre.points.size();
          const double groups =
              std::ceil(static_cast<double>(s.cuts.receivers) / ReceiverGroups::kLanes);
          if (groups > 0) {
            exactLights += static_cast<double>(s.cuts.exactLights) / groups / poses.size();
            exactStored += static_cast<double>(s.cuts.exactLightsStored) / groups / poses.size();
            groupNodes += static_cast<double>(s.cuts.groupEvaluations - s.cuts.exactLights) /
                          groups / poses.size();
            startNodes += static_cast<double>(s.cuts.startNodes) / groups / poses.size();
            boundEvaluations +=
                static_cast<double>(s.cuts.boundEvaluations) / groups / poses.size();
          }
          const auto [mean, p99] = RelativeError(e, reference[f]);
          errMean.push_back(mean);
          errP99.push_back(p99);
        }
        const double cutMedian = Median(cutMs), cutCpuMedian = Median(cutCpu);
        double meanCutAll = 0;
        for (double c : meanCut) meanCutAll += c / meanCut.size();
        nlohmann::json j = {
            {"bench", "gi"},
            {"scene", scene.name},
            {"points", pre.points.size()},
            {"vpls", pre.vpls.size()},
            {"tau", tau},
            {"bound", b},
            {"cut_reuse", args.reuseCuts && CutReuseBuilt()},
            {"simd", lanes::kIsa},
            {"visibility_bound", args.visibilityBound},
            {"frames", poses.size()},
            {"step", args.step},
            {"temporal_cuts", args.temporalCuts},
            {"pre_process", read ? "read" : "built"},
            {"threads", threads},
            {"vpl_update_ms", Median(vplMs)},
            {"vpl_update_cpu_ms", Median(vplCpu)},
            {"vpl_shadow_cpu_ms", Median(shadowCpu)},
            {"vpl_escape_cpu_ms", Median(escapeCpu)},
            {"vpl_cells_cpu_ms", Median(cellsCpu)},
            {"voronoi_sites", Median(sites)},
            {"kept_cells", args.keepCells},
            {"voronoi_cells_kept", Median(cellsKept)},
            {"vpl_update_searched_ms", freshMs.empty() ? 0 : Median(freshMs)},
            {"vpl_cells_searched_cpu_ms", freshCells.empty() ? 0 : Median(freshCells)},
            {"tree_refresh_ms", Median(treeMs)},
            {"cuts_ms", cutMedian},
            {"frame_ms", Median(vplMs) + Median(treeMs) + cutMedian},
            {"brute_ms", bruteMedian},
            {"speedup", cutMedian > 0 ? bruteMedian / cutMedian : 0},
            {"brute_ns_per_pair", bruteMedian * 1e6 * threads / pairs},
            {"mean_cut", meanCutAll},
            {"ns_per_cut_node", nodes > 0 ? cutMedian * 1e6 * threads / (nodes / poses.size()) : 0},
            {"group_nodes", groupNodes},
            {"group_exact_lights", exactLights},
            {"group_exact_stored", exactStored},
            {"group_start_nodes", startNodes},
            {"group_bounds", boundEvaluations},
            {"first_cuts_ms", firstCuts},
            {"term_cache", cuts.usesStoredTerms()},
            {"term_cache_mb", static_cast<double>(termBytes) / (1 << 20)},
            {"term_cache_restarts", restarts},
            {"cuts_cpu_ms", cutCpuMedian},
            {"brute_cpu_ms", bruteCpuMedian},
            {"speedup_cpu", cutCpuMedian > 0 ? bruteCpuMedian / cutCpuMedian : 0},
            {"frame_cpu_ms", Median(frameCpu)},
            {"err_mean", Median(errMean)},
            {"err_p99", Median(errP99)},
        };
        if (args.scalar) {
          j["scalar_brute_ms"] = scalarMs;
          j["speedup_vs_scalar"] = cutMedian > 0 ? scalarMs / cutMedian : 0;
        }
        PrintJsonLine(j);
      }
  }
  return 0;
}

const BenchRegistrar kRegistrar{
    {"gi", "times VPL update, tree refresh and Lightcuts against brute force",
     [](CLI::App& app) -> std::function<int()> {
       auto args = std::make_shared<BenchGiArgs>();
       AddSceneOptions(app, args->scene);
       app.add_option("--points", args->points, "target point count")
           ->capture_default_str()
           ->check(CLI::Range(1u, 10000000u));
       app.add_option("--vpls", args->vpls, "comma-separated VPL counts")->capture_default_str();
       app.add_option("--tau", args->tau, "comma-separated error thresholds")
           ->capture_default_str();
       app.add_option("--bound", args->bounds, "comma-separated bounds: sphere, box")
           ->capture_default_str();
       app.add_option("--frames", args->frames, "light poses measured per configuration")
           ->capture_default_str()
           ->check(CLI::Range(1, 1000));
       app.add_option("--seed", args->seed, "pre-process seed")
           ->capture_default_str()
           ->check(Unsigned());
       app.add_flag("!--no-scalar", args->scalar, "skip the scalar brute-force baseline");
       AddCutSwitches(app, args->reuseCuts, args->visibilityBound);
       AddKeptCellsOption(app, args->keepCells);
       AddTermCacheOption(app, args->termCacheMb);
       app.add_option("--step", args->step,
                      "animation time between frames, s: consecutive poses as the viewer moves "
                      "the light (0: poses spread over the animation's period)")
           ->check(FiniteRange(0, 1e6, "s"))
           ->capture_default_str();
       AddTemporalCutsOption(app, args->temporalCuts);
       app.add_option("--cache-dir", args->cacheDir,
                      "keep the pre-processes in this folder and reuse them (one file per scene, "
                      "point count, VPL count and seed; a stale file is rebuilt)");
       return [args] { return Run(*args); };
     }}};

}  // namespace
}  // namespace lcgi::app
