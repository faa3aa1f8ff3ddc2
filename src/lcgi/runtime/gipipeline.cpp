#include "lcgi/runtime/gipipeline.h"

#include <chrono>

#include "lcgi/runtime/bruteforce.h"

namespace lcgi {

namespace {
double MsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}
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
  auto t0 = std::chrono::steady_clock::now();
  power_ = ComputeVplPower(tracer_, *vpls_, lights, options_.energy);
  intensity_ = VplIntensities(*vpls_, power_);
  s.vplMs = MsSince(t0);

  t0 = std::chrono::steady_clock::now();
  if (!brute_) RefreshTree(*tree_, *vpls_, intensity_, lighting_);
  s.treeMs = MsSince(t0);

  t0 = std::chrono::steady_clock::now();
  if (brute_) {
    BruteForceOptions brute;
    brute.clamp = options_.cuts.clamp;
    BruteForceIrradiance(*vpls_, intensity_, pre_.points, *visibility_, irradiance_, brute);
  } else {
    ComputeIrradiance(*tree_, lighting_, pre_.points, *visibility_, options_.cuts, irradiance_,
                      &s.cuts);
    s.meanCut = s.cuts.MeanCutSize();
  }
  s.cutsMs = MsSince(t0);
  if (stats) *stats = s;
  return irradiance_;
}

}  // namespace lcgi
