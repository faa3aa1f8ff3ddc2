#include "lcgi/runtime/gipipeline.h"

#include <time.h>

#include <chrono>

#include "lcgi/runtime/bruteforce.h"

namespace lcgi {

namespace {

/// Wall-clock and process CPU time (all threads) of one stage, ms.
class StageTimer {
 public:
  StageTimer() : wall_(std::chrono::steady_clock::now()), cpu_(CpuMs()) {}
  void Stop(double& wallMs, double& cpuMs) const {
    wallMs =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wall_).count();
    cpuMs = CpuMs() - cpu_;
  }

 private:
  static double CpuMs() {
    timespec t{};
    ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
  }
  std::chrono::steady_clock::time_point wall_;
  double cpu_;
};

}  // namespace

GiPipeline::GiPipeline(const RayTracer& tracer, const Precomputed& pre, const GiOptions& options)
    : tracer_(tracer), pre_(pre), options_(options) {
  brute_ = options.method == GiMethod::kBruteForce ||
           (options.method == GiMethod::kAuto && pre.vpls.size() < options.autoThreshold);
  if (options.method == GiMethod::kAuto) options_.cuts.bound = Bound::kSphere;
  if (!brute_ && options_.cuts.bound == Bound::kBox) {
    box_ = MakeBoxView(pre);
    vpls_ = &box_.vpls;
    visibility_ = &box_.visibility;
    tree_ = &pre.boxTree;
  } else {
    vpls_ = &pre.vpls;
    visibility_ = &pre.visibility;
    tree_ = &pre.sphereTree;
  }
  irradiance_.assign(pre.points.size(), Rgb{});
}

const std::vector<Rgb>& GiPipeline::Update(std::span<const Light> lights, GiFrameStats* stats) {
  GiFrameStats s;
  s.bruteForce = brute_;
  const StageTimer vpl;
  power_ = ComputeVplPower(tracer_, *vpls_, lights, options_.energy);
  intensity_ = VplIntensities(*vpls_, power_);
  vpl.Stop(s.vplMs, s.vplCpuMs);

  const StageTimer tree;
  if (!brute_) RefreshTree(*tree_, *vpls_, intensity_, lighting_);
  tree.Stop(s.treeMs, s.treeCpuMs);

  const StageTimer cuts;
  if (brute_) {
    BruteForceOptions brute;
    brute.clamp = options_.cuts.clamp;
    BruteForceIrradiance(*vpls_, intensity_, pre_.points, *visibility_, irradiance_, brute);
  } else {
    ComputeIrradiance(*tree_, lighting_, pre_.points, *visibility_, options_.cuts, irradiance_,
                      &s.cuts);
    s.meanCut = s.cuts.MeanCutSize();
  }
  cuts.Stop(s.cutsMs, s.cutsCpuMs);
  if (stats) *stats = s;
  return irradiance_;
}

}  // namespace lcgi
