#include "lcgi/runtime/gipipeline.h"

#include <time.h>

#include <chrono>

#include "lcgi/runtime/bruteforce.h"
#include "lcgi/util/error.h"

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

GiInputs::GiInputs(const Precomputed& pre, bool bruteForce, const CutOptions& cuts) {
  if (!bruteForce && cuts.bound == Bound::kBox) {
    box = MakeBoxView(pre);
    vpls = &box.vpls;
    visibility = &box.visibility;
    tree = &pre.boxTree;
  } else {
    vpls = &pre.vpls;
    visibility = &pre.visibility;
    tree = &pre.sphereTree;
  }
  if (!bruteForce) groups = ReceiverGroups(pre.points, *visibility, ReadsInterleavedRows(cuts));
}

bool UsesStoredTerms(const GiOptions& options) {
  return options.termCacheBytes > 0 && options.cuts.reuseCuts && StoredTermsBuilt();
}

namespace {

bool UsesBruteForce(const Precomputed& pre, const GiOptions& options) {
  const uint32_t threshold =
      UsesStoredTerms(options) ? options.autoThresholdStoredTerms : options.autoThreshold;
  return options.method == GiMethod::kBruteForce ||
         (options.method == GiMethod::kAuto && pre.vpls.size() < threshold);
}

// The options in use: --bound auto uses sphere bounds for Lightcuts.
GiOptions Resolved(const GiOptions& options) {
  GiOptions o = options;
  if (o.method == GiMethod::kAuto) o.cuts.bound = Bound::kSphere;
  return o;
}

bool Calibrates(const GiOptions& options) {
  return options.method == GiMethod::kAuto && options.autoCalibrate;
}

}  // namespace

GiPipeline::GiPipeline(const RayTracer& tracer, const Precomputed& pre, const GiOptions& options)
    : tracer_(tracer),
      pre_(pre),
      options_(Resolved(options)),
      brute_(UsesBruteForce(pre, options)),
      storedTerms_((!brute_ || Calibrates(options)) && UsesStoredTerms(options)),
      auto_(brute_, {.calibrate = Calibrates(options),
                     .lightcutsWarmup = storedTerms_ ? 1u : 0u,
                     .probeInterval = options.autoProbeInterval}),
      in_(pre, brute_ && !Calibrates(options), options_.cuts),
      terms_(options_.termCacheBytes) {
  irradiance_.assign(pre.points.size(), Rgb{});
}

const std::vector<Rgb>& GiPipeline::Update(std::span<const Light> lights, GiFrameStats* stats) {
  GiFrameStats s;
  UpdateLighting(lights, &s);
  ComputeIrradiance(&s);
  if (stats) *stats = s;
  return irradiance_;
}

void GiPipeline::UpdateLighting(std::span<const Light> lights, GiFrameStats* stats) {
  ValidateLights(lights, "GiPipeline");
  GiFrameStats local;
  GiFrameStats& s = stats ? *stats : local;  // only the vpl, energy and tree fields are written
  if (options_.method == GiMethod::kAuto) brute_ = auto_.BeginFrame();
  const StageTimer vpl;
  s.energy = VplEnergyStats{};
  power_ = ComputeVplPower(tracer_, *in_.vpls, lights, options_.energy, &s.energy, &energyHistory_);
  intensity_ = VplIntensities(*in_.vpls, power_);
  vpl.Stop(s.vplMs, s.vplCpuMs);

  const StageTimer tree;
  if (!brute_) RefreshTree(*in_.tree, *in_.vpls, intensity_, lighting_);
  tree.Stop(s.treeMs, s.treeCpuMs);
  treeCpuMs_ = s.treeCpuMs;
}

const std::vector<Rgb>& GiPipeline::ComputeIrradiance(GiFrameStats* stats) {
  if (intensity_.size() != in_.vpls->size())
    throw Error("GiPipeline::ComputeIrradiance: no lighting yet (UpdateLighting first)");
  GiFrameStats local;
  GiFrameStats& s = stats ? *stats : local;  // only the cut fields are written
  s.bruteForce = brute_;
  s.meanCut = 0;
  s.cuts = CutStats{};
  const StageTimer cuts;
  if (brute_) {
    BruteForceOptions brute;
    brute.clamp = options_.cuts.clamp;
    BruteForceIrradiance(*in_.vpls, intensity_, pre_.points, *in_.visibility, irradiance_, brute);
  } else {
    lcgi::ComputeIrradiance(*in_.tree, lighting_, pre_.points, *in_.visibility, in_.groups,
                            options_.cuts, irradiance_, &s.cuts, storedTerms_ ? &terms_ : nullptr,
                            options_.temporalCuts ? &history_ : nullptr);
    s.meanCut = s.cuts.MeanCutSize();
  }
  cuts.Stop(s.cutsMs, s.cutsCpuMs);
  if (options_.method == GiMethod::kAuto) auto_.Report(s.cutsCpuMs + (brute_ ? 0 : treeCpuMs_));
  return irradiance_;
}

}  // namespace lcgi
