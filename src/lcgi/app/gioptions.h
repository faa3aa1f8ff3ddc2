// The options of everything that computes indirect light (`render --gi`, `bench gi`, `view`,
// `animate`): the pre-process (built, or read from a cache file) and the run-time stage.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "lcgi/app/command.h"
#include "lcgi/precompute/precompute.h"
#include "lcgi/render/pointsetlight.h"
#include "lcgi/runtime/gipipeline.h"
#include "lcgi/runtime/pointset.h"

namespace lcgi::app {

struct GiArgs {
  bool enabled = false;          ///< --gi
  std::string cache;             ///< --cache: read when valid, else built and written there
  bool rebuild = false;          ///< --rebuild: rebuild and overwrite --cache even when it is valid
  PrecomputeOptions pre;         ///< --points, --vpls, --point-spacing, --vpl-spacing, --pre-seed
  std::string bound = "sphere";  ///< --bound sphere|box|brute|auto
  GiOptions gi;                  ///< --tau, --max-cut, --no-visibility-bound
  bool nearest = false;          ///< --nearest: nearest-point lookup instead of interpolation
  /// --clamp: largest M * G of one VPL, 1/m^2: "auto" = 1 / s^2 with s the VPL spacing (a VPL
  /// stands for a patch about s wide, so nearer than s its 1/d^2 is no longer meaningful),
  /// "off", or a value.
  std::string clamp = "auto";
  bool quiet = false;  ///< no progress bar
  /// --term-cache: MB of exactly summed clusters' terms kept from frame to frame
  /// (GiOptions::termCacheBytes); worth it from a second frame on.
  uint32_t termCacheMb = 256;
};

/// Adds the pre-process options (counts, spacings, seed) to a command.
void AddPrecomputeOptions(CLI::App& app, PrecomputeOptions& options,
                          const std::string& seedName = "--seed");

/// Adds --gi (when withSwitch), --cache, --rebuild, the pre-process options, --tau, --bound,
/// --max-cut, --clamp, the cut switches, --no-kept-cells, --term-cache (default args.termCacheMb),
/// --nearest.
void AddGiOptions(CLI::App& app, GiArgs& args, bool withSwitch = true);
/// Adds --no-cut-reuse and --no-visibility-bound (CutOptions::reuseCuts, visibilityBound):
/// the parts of the cut loop that can be switched off for comparison.
void AddCutSwitches(CLI::App& app, bool& reuseCuts, bool& visibilityBound);
/// Adds --no-kept-cells (VplEnergyOptions::keepCells).
void AddKeptCellsOption(CLI::App& app, bool& keepCells);
/// Adds --term-cache MB.
void AddTermCacheOption(CLI::App& app, uint32_t& megabytes);
/// Adds --temporal-cuts / --no-temporal-cuts (GiOptions::temporalCuts; the default is the
/// caller's), for the commands that compute many frames.
void AddTemporalCutsOption(CLI::App& app, bool& temporalCuts);

/// The M * G clamp --clamp asks for with VPLs of this spacing (m): 0 = off.
[[nodiscard]] float ResolveClamp(const std::string& clamp, float vplSpacing);

/// The method a frame of --bound `bound` took, for logs and benchmarks: "brute", "sphere" or
/// "box" (auto takes sphere bounds when it takes Lightcuts).
[[nodiscard]] std::string FrameMethod(const std::string& bound, bool bruteForce);

/// The run-time options the GI options ask for over this pre-process: args.gi with the method
/// of --bound, the bytes of --term-cache and the clamp of --clamp (for pre's VPL spacing).
[[nodiscard]] GiOptions ResolveGiOptions(const GiArgs& args, const Precomputed& pre);

/// A ray tracer's indirect light: the pre-process, the run-time pipeline and the point lookup.
class GiSession {
 public:
  /// Loads args.cache when it is valid for this scene and these parameters; otherwise runs the
  /// pre-process (and writes args.cache when given). A cache made for another scene or other
  /// parameters is an Error unless --rebuild.
  GiSession(const Scene& scene, const RayTracer& tracer, const GiArgs& args);

  /// Recomputes the points' irradiance for these lights.
  void Update(std::span<const Light> lights, GiFrameStats* stats = nullptr);
  /// The renderer's plug; valid until the next Update.
  [[nodiscard]] const IndirectLight& indirect() const { return *light_; }
  [[nodiscard]] const Precomputed& precomputed() const { return *pre_; }
  [[nodiscard]] GiPipeline& pipeline() { return *pipeline_; }
  [[nodiscard]] const PointSet& pointSet() const { return *points_; }
  /// How the pre-process was obtained, for the log: "read <file>" or "built in 3.2 s".
  [[nodiscard]] const std::string& origin() const { return origin_; }

 private:
  std::unique_ptr<Precomputed> pre_;
  std::unique_ptr<GiPipeline> pipeline_;
  std::unique_ptr<PointSet> points_;
  std::unique_ptr<PointSetLight> light_;
  std::string origin_;
  Lookup lookup_ = Lookup::kInterpolate;
};

}  // namespace lcgi::app
