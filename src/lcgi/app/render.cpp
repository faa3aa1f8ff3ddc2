// `lcgi render <scene> -o out.png|out.exr`: renders one image of a scene.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "lcgi/app/command.h"
#include "lcgi/app/gioptions.h"
#include "lcgi/app/sceneargs.h"
#include "lcgi/app/validators.h"
#include "lcgi/render/image.h"
#include "lcgi/render/renderer.h"
#include "lcgi/rt/raytracer.h"
#include "lcgi/util/error.h"

namespace lcgi::app {
namespace {

struct RenderArgs {
  SceneArgs scene;
  std::string output;         ///< -o: .png or .exr
  int width = 1280;           ///< pixels
  int height = 720;           ///< pixels
  int spp = 1;                ///< samples per pixel
  uint32_t seed = 0;          ///< jitter seed
  bool directOnly = false;    ///< emission + direct light only
  bool indirectOnly = false;  ///< indirect light only
  bool noShadows = false;     ///< skip shadow rays
  bool noSpecular = false;    ///< skip the Phong term
  float exposure = 0;         ///< PNG exposure, stops
  bool floatExr = false;      ///< 32-bit EXR channels instead of half
  std::string compare;        ///< reference image to compare with
  float tolerance = 0.01f;    ///< largest relative L1 difference accepted by --compare
  GiArgs gi;                  ///< --gi and the pre-process / Lightcuts options (gioptions.h)
};

/// Prints "lcgi render: 42%" on stderr, over itself, once the render has taken a second.
class Progress {
 public:
  void operator()(double fraction) {
    const auto now = std::chrono::steady_clock::now();
    if (now - start_ < std::chrono::seconds(1)) return;
    std::unique_lock lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock() || now - last_ < std::chrono::milliseconds(200)) return;
    last_ = now;
    std::fprintf(stderr, "\rlcgi render: %3d%%", static_cast<int>(fraction * 100));
    printed_ = true;
  }
  /// Ends the progress line, if one was printed.
  void Finish() {
    if (printed_) std::fprintf(stderr, "\rlcgi render: 100%%\n");
  }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_{};
  std::mutex mutex_;
  bool printed_ = false;
};

void AddOptions(CLI::App& app, RenderArgs& a) {
  AddSceneOptions(app, a.scene);
  app.add_option("-o,--output", a.output, "output image: .png (tone-mapped sRGB) or .exr (linear)")
      ->required();
  app.add_option("--width", a.width, "image width, pixels (1..16384)")->capture_default_str();
  app.add_option("--height", a.height, "image height, pixels (1..16384)")->capture_default_str();
  app.add_option("--spp", a.spp, "samples per pixel, stratified and jittered (1..65536)")
      ->capture_default_str();
  app.add_option("--seed", a.seed, "seed of the sample jitter")
      ->capture_default_str()
      ->check(Unsigned());
  CLI::Option* direct =
      app.add_flag("--direct-only", a.directOnly, "emission and direct light only");
  app.add_flag("--indirect-only", a.indirectOnly, "indirect light only")->excludes(direct);
  app.add_flag("--no-shadows", a.noShadows, "light is never blocked (no shadow rays)");
  app.add_flag("--no-specular", a.noSpecular, "leave out the Phong specular term");
  app.add_option("--exposure", a.exposure, "PNG exposure in stops: pixels are scaled by 2^E")
      ->capture_default_str();
  app.add_flag("--float", a.floatExr, "EXR: 32-bit float channels instead of half");
  app.add_option("--compare", a.compare,
                 "reference image (.exr or .png); exits 2 when the relative L1 difference is "
                 "above --tolerance");
  app.add_option("--tolerance", a.tolerance, "largest relative L1 difference for --compare")
      ->capture_default_str();
  a.gi.termCacheMb = 0;  // one frame: stored terms would only cost
  AddGiOptions(app, a.gi);
}

int Run(const RenderArgs& a) {
  // Check everything cheap before the scene is loaded, so a bad option costs nothing and
  // leaves any existing output file alone.
  RenderOptions options;
  options.width = a.width;
  options.height = a.height;
  options.spp = a.spp;
  options.seed = a.seed;
  options.shadows = !a.noShadows;
  options.specular = !a.noSpecular;
  options.terms = a.directOnly     ? LightingTerms::kDirectOnly
                  : a.indirectOnly ? LightingTerms::kIndirectOnly
                                   : LightingTerms::kAll;
  try {
    ValidateRenderOptions(options);
  } catch (const Error& e) {
    throw Error(std::string("--") + e.what());
  }
  if (!std::isfinite(a.exposure) || std::abs(a.exposure) > 64)
    throw Error("--exposure: " + std::to_string(a.exposure) + " is not in [-64, 64] stops");
  if (!(a.tolerance >= 0)) throw Error("--tolerance: must be a number >= 0");
  CheckImagePath(a.output);
  std::optional<Image> reference;
  if (!a.compare.empty()) reference = ReadImage(a.compare);
  if (reference && (reference->width != a.width || reference->height != a.height))
    throw Error(a.compare + ": the reference is " + std::to_string(reference->width) + "x" +
                std::to_string(reference->height) + ", the render " + std::to_string(a.width) +
                "x" + std::to_string(a.height));

  const Scene scene = LoadSceneFromArgs(a.scene);
  const auto start = std::chrono::steady_clock::now();
  const RayTracer tracer(scene);
  const double bvhSeconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const Renderer renderer(tracer);

  // Indirect light (--gi; --indirect-only implies it): pre-process or cache, VPL update, cuts.
  const IndirectLight* indirect = nullptr;
  std::unique_ptr<GiSession> gi;
  if ((a.gi.enabled || a.indirectOnly) && !a.directOnly) {
    gi = std::make_unique<GiSession>(scene, tracer, a.gi);
    GiFrameStats s;
    gi->Update(scene.lights, &s);
    indirect = &gi->indirect();
    const Precomputed& pre = gi->precomputed();
    std::printf("gi: %zu points, %zu VPLs (%s); VPL update %.1f ms, tree %.1f ms, %s %.1f ms%s\n",
                pre.points.size(), pre.vpls.size(), gi->origin().c_str(), s.vplMs, s.treeMs,
                s.bruteForce ? "brute force" : "lightcuts", s.cutsMs,
                s.bruteForce ? "" : (", mean cut " + std::to_string(s.meanCut)).c_str());
  }

  Progress progress;
  options.progress = [&progress](double f) { progress(f); };
  RenderStats stats;
  const Image image = renderer.Render(scene.camera, scene.lights, options, indirect, &stats);
  progress.Finish();

  ImageWriteOptions write;
  write.exposure = a.exposure;
  write.halfFloat = !a.floatExr;
  WriteImage(a.output, image, write);
  const double perThread = 1e3 / stats.threads;
  std::printf(
      "%s: %dx%d, %d spp, %zu triangles, %zu lights; BVH %.1f ms, render %.1f ms (primary %.1f, "
      "shadow %.1f, indirect %.1f, shading %.1f ms per thread), %.2f M primary + %.2f M shadow "
      "rays\n",
      a.output.c_str(), a.width, a.height, a.spp, scene.triangles.size(), scene.lights.size(),
      bvhSeconds * 1e3, stats.totalSeconds * 1e3, stats.primarySeconds * perThread,
      stats.shadowSeconds * perThread, stats.indirectSeconds * perThread,
      stats.shadingSeconds * perThread, stats.primaryRays * 1e-6, stats.shadowRays * 1e-6);
  if (reference) {
    const double d = RelativeL1(image, *reference);
    std::printf("compare %s: relative L1 difference %.6f (tolerance %g)\n", a.compare.c_str(), d,
                a.tolerance);
    if (!(d <= a.tolerance)) {
      std::fprintf(stderr, "lcgi: %s: the render differs from the reference by %.6f > %g\n",
                   a.compare.c_str(), d, a.tolerance);
      return 2;
    }
  }
  return 0;
}

const Registrar kRegistrar{{"render", "render one image of a scene (PNG or EXR)",
                            [](CLI::App& app) -> std::function<int()> {
                              auto args = std::make_shared<RenderArgs>();
                              AddOptions(app, *args);
                              return [args] { return Run(*args); };
                            }}};

}  // namespace
}  // namespace lcgi::app
