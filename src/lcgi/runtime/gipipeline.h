// The per-frame run-time stage (thesis Figure 3.2(b)): VPL intensity update -> light tree
// refresh -> Lightcuts (or the brute-force sum) at every point of the point set.
#pragma once

#include <span>
#include <vector>

#include "lcgi/precompute/precompute.h"
#include "lcgi/rt/raytracer.h"
#include "lcgi/runtime/automethod.h"
#include "lcgi/runtime/bounds.h"
#include "lcgi/runtime/lightcuts.h"
#include "lcgi/runtime/receivergroups.h"
#include "lcgi/runtime/treerefresh.h"
#include "lcgi/runtime/vplenergy.h"
#include "lcgi/scene/scene.h"

namespace lcgi {

/// How the irradiance of the points is computed.
enum class GiMethod : uint8_t {
  kLightcuts,   ///< Lightcuts with CutOptions::bound (sphere or box)
  kBruteForce,  ///< the exact sum over every visible VPL (vectorised)
  /// the faster of the brute force and Lightcuts (sphere) on this machine: at first the
  /// thresholds' choice, then both timed (GiOptions::autoCalibrate)
  kAuto,
};

/// Options of the run-time stage.
struct GiOptions {
  GiMethod method = GiMethod::kLightcuts;
  CutOptions cuts;  ///< tau, maximum cut, bound variant, visibility bound, clamp (both methods)
  VplEnergyOptions energy;  ///< the VPL intensity updater
  /// Lightcuts with cut reuse: bytes of exactly summed clusters' terms kept from frame to frame
  /// (ExactTermCache; 0 = none, the thesis' algorithm). The frame that stores them is slower
  /// (new memory: colourful, 6.5k VPLs, 1.6x), the later frames' exact sums are a dot product
  /// with the new intensities (2.5x faster cuts there); about 160 MB for 20k points and 6.5k
  /// VPLs.
  size_t termCacheBytes = 0;
  /// Lightcuts with cut reuse: each receiver group starts its shared cut from its cut of the last
  /// frame (CutHistory) instead of the tree's root, which skips most evaluations of the cut's
  /// ancestors and, with the clusters' bounds kept, most bound computations while the lights
  /// move a little (`lcgi bench frame colourful --vpls 65000`: cuts 69.5 -> 38.9 ms with
  /// sphere bounds, 82.2 -> 36.1 with boxes). A frame's result then depends on the frames before
  /// (within the same error bound); false: on its lights alone.
  bool temporalCuts = false;
  /// kAuto: below this many VPLs the vectorised brute force is as fast or faster. Measured on
  /// colourful, 20594 points, tau 0.02, sphere bounds, process CPU ms of brute force / Lightcuts
  /// (`lcgi bench gi colourful --vpls 3546,4800,6506 --frames 3 --no-scalar --bound sphere`).
  /// AVX-512 (Zen 4, commit 783b151): 3558 VPLs 11.9 / 14.1, 4769 VPLs 16.3 / 18.3, 6513 VPLs
  /// 21.4 / 19.7 (and 23.9 / 21.0, 24.3 / 23.3 in two more runs). AVX2 (Zen 1, two runs):
  /// 1913 VPLs 75.6 / 88.0 and 57.9 / 68.9, 3557 VPLs 126.7 / 138.0 and 134.4 / 136.8, 4769 VPLs
  /// 164.2 / 138.3 and 145.9 / 136.9. A build without 16-wide lanes keeps AVX-512's value
  /// (not measured there).
#if defined(__AVX512F__) || !defined(LCGI_LANES16)
  uint32_t autoThreshold = 6000;
#else
  uint32_t autoThreshold = 4000;
#endif
  /// kAuto with stored terms (UsesStoredTerms): this threshold instead. From the second frame on,
  /// an exactly summed cluster is a dot product of its stored terms with the new intensities, and
  /// on AVX2 that made Lightcuts faster than the brute force at every VPL count measured: process
  /// CPU ms of brute force / cuts (median of 8 frames; `lcgi bench gi <scene> --vpls
  /// 300,617,1000,1900,4000 --frames 8 --no-scalar --bound sphere --term-cache 256`, Zen 1):
  /// colourful 295 VPLs 12.7 / 4.7 and 15.7 / 6.5, 636 VPLs 25.4 / 9.2 and 28.7 / 11.1, 1913
  /// VPLs 91.1 / 27.1 and 69.6 / 26.1,
  /// 3557 VPLs 150.2 / 86.2 and 141.9 / 64.0, 6513 VPLs 260.0 / 191.3 and 284.6 / 182.0;
  /// cornell 627 VPLs 23.9 / 9.8, 1941 VPLs 77.2 / 23.9; maze 625 VPLs 17.0 / 7.8, 1927 VPLs
  /// 33.9 / 13.7. The first frame, which stores, is slower than the brute force (colourful 295
  /// VPLs 14.8 against 12.7 ms). AVX-512 keeps autoThreshold (not measured there).
#if defined(LCGI_LANES16) && !defined(__AVX512F__)
  uint32_t autoThresholdStoredTerms = 0;
#else
  uint32_t autoThresholdStoredTerms = autoThreshold;
#endif
  /// kAuto: the thresholds above choose the first frames' method; then the other method runs
  /// for a frame (Lightcuts for two with stored terms: the first stores them) and the one whose
  /// tree refresh and cuts (or brute force) took less process CPU time is kept, the other timed
  /// again every autoProbeInterval frames (AutoMethod). The thresholds were measured on two
  /// machines and were wrong on a third (Zen 3: at 6.5k VPLs the brute force took 0.8x the
  /// time of Lightcuts). Both methods' inputs are kept (the receiver groups: about the
  /// visibility's memory again). false: the thresholds alone, the same method every frame.
  bool autoCalibrate = true;
  uint32_t autoProbeInterval = 64;  ///< frames; 0: the other method is timed once only
};

/// Whether Lightcuts with these options keeps and reads stored terms (ExactTermCache): a term
/// cache, cut reuse (the only loop that reads it) and a build that keeps them
/// (StoredTermsBuilt). The method is not checked.
[[nodiscard]] bool UsesStoredTerms(const GiOptions& options);

/// Where one frame's time went, ms, and what the cuts did.
struct GiFrameStats {
  double vplMs = 0;    ///< VPL intensity update (shadow rays + Voronoi cells)
  double treeMs = 0;   ///< light tree refresh
  double cutsMs = 0;   ///< Lightcuts or brute force over the point set
  double meanCut = 0;  ///< mean cut size (0 for brute force)
  /// The same stages' process CPU time (summed over the threads; other processes on a shared
  /// machine do not inflate it), ms.
  double vplCpuMs = 0, treeCpuMs = 0, cutsCpuMs = 0;
  bool bruteForce = false;
  CutStats cuts;
  VplEnergyStats energy;  ///< what the VPL update did, with its stages' CPU time
};

/// What the run-time stage reads of a pre-process for one method and cut options: the VPLs,
/// their visibility and the light tree (in the box tree's leaf order for box bounds), and for
/// Lightcuts the receivers' groups (ReceiverGroups, made once; with cut reuse they hold the
/// visibility's rows interleaved: about the visibility's size again).
struct GiInputs {
  /// pre must outlive the inputs.
  GiInputs(const Precomputed& pre, bool bruteForce, const CutOptions& cuts);
  GiInputs(const GiInputs&) = delete;  // the pointers may point into box
  GiInputs& operator=(const GiInputs&) = delete;

  BoxView box;  ///< filled for box bounds only
  const std::vector<Vpl>* vpls = nullptr;
  const BitMatrix* visibility = nullptr;
  const LightTree* tree = nullptr;
  ReceiverGroups groups;  ///< empty for the brute force; the order alone without cut reuse
};

/// The run-time stage over one pre-process.
class GiPipeline {
 public:
  /// The tracer and pre must outlive the pipeline.
  GiPipeline(const RayTracer& tracer, const Precomputed& pre, const GiOptions& options);

  /// Recomputes the points' irradiance for these lights; returns it (W/m^2, RGB, indexed like
  /// Precomputed::points). The same as UpdateLighting then ComputeIrradiance.
  const std::vector<Rgb>& Update(std::span<const Light> lights, GiFrameStats* stats = nullptr);
  /// The stages before the cuts: the VPLs' power and intensities for these lights, and the tree
  /// refresh (Lightcuts only). Fills the vpl and tree fields of stats.
  void UpdateLighting(std::span<const Light> lights, GiFrameStats* stats = nullptr);
  /// The last stage on the current lighting (Lightcuts or the brute force over the points);
  /// may be run again on the same lighting (best-of-N timings; with temporalCuts a second run
  /// starts from the first one's cuts). Fills the cut fields of stats.
  const std::vector<Rgb>& ComputeIrradiance(GiFrameStats* stats = nullptr);

  /// The last Update's point irradiance, W/m^2, RGB.
  [[nodiscard]] const std::vector<Rgb>& irradiance() const { return irradiance_; }
  /// The last Update's VPL power, W, RGB, in the order of vpls().
  [[nodiscard]] const std::vector<Rgb>& vplPower() const { return power_; }
  /// The last Update's VPL intensities, W/sr, RGB, in the order of vpls().
  [[nodiscard]] const std::vector<Rgb>& vplIntensity() const { return intensity_; }
  /// The VPLs in the leaf order of the tree in use.
  [[nodiscard]] std::span<const Vpl> vpls() const { return *in_.vpls; }
  [[nodiscard]] const Precomputed& precomputed() const { return pre_; }
  /// Whether the last UpdateLighting chose the brute force (before the first: the first
  /// frame's method). Changes from frame to frame only with GiMethod::kAuto (autoCalibrate).
  [[nodiscard]] bool usesBruteForce() const { return brute_; }
  /// Whether the cuts keep and read stored terms (false while the brute force is in use).
  [[nodiscard]] bool usesStoredTerms() const { return storedTerms_ && !brute_; }
  /// GiMethod::kAuto's choice and timings so far.
  [[nodiscard]] const AutoMethod& autoMethod() const { return auto_; }
  [[nodiscard]] const GiOptions& options() const { return options_; }
  /// The exactly summed clusters' terms kept so far.
  [[nodiscard]] const ExactTermCache& termCache() const { return terms_; }

 private:
  const RayTracer& tracer_;
  const Precomputed& pre_;
  GiOptions options_;
  bool brute_ = false;        // this frame's method
  bool storedTerms_ = false;  // Lightcuts, when in use, keeps terms
  AutoMethod auto_;
  double treeCpuMs_ = 0;  // this frame's tree refresh
  GiInputs in_;
  TreeLighting lighting_;
  ExactTermCache terms_;
  CutHistory history_;
  VplEnergyHistory energyHistory_;  // the last frame's Voronoi cells
  std::vector<Rgb> power_, intensity_, irradiance_;
};

}  // namespace lcgi
