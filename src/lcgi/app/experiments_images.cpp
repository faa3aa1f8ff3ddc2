// The visual experiments of the thesis: difference images against the brute force (§5.3,
// Figs 5.12-5.18) and renders at several point and VPL densities (§5.4-5.5, Figs 5.19-5.21).
#include <algorithm>
#include <cmath>

#include "lcgi/app/experiments_sections.h"
#include "lcgi/render/pointsetlight.h"
#include "lcgi/render/renderer.h"
#include "lcgi/runtime/pointset.h"
#include "lcgi/util/rng.h"

namespace lcgi::app::exp {

namespace {

/// The thesis' magnification (§5.3): the largest integer factor that makes no 8-bit channel
/// clip, for a largest display difference maxDiff (0..1, in steps of 1/255); 255 when there is
/// no difference.
int Magnification(float maxDiff) {
  const long levels = std::lround(255.0f * maxDiff);
  return levels > 0 ? static_cast<int>(255 / levels) : 255;
}

/// Fig 5.19's picture of the point set: every surface shows the patch of its nearest point in
/// a colour of its own (E = pi * c, so the patches read c times the albedo).
class PointPatches final : public IndirectLight {
 public:
  explicit PointPatches(const PointSet& points) : points_(points) {}
  [[nodiscard]] Rgb Irradiance(Vec3 p, Vec3 n) const override {
    const int j = points_.Nearest(p, n);
    if (j < 0) return {};
    const uint64_t h = Mix64(static_cast<uint64_t>(j) + 1);
    auto channel = [&](int k) {
      return kPi * (0.25f + 0.75f * static_cast<float>((h >> (16 * k)) & 0xffff) / 65535.0f);
    };
    return {channel(0), channel(1), channel(2)};
  }

 private:
  const PointSet& points_;
};

RenderOptions Options(const Plan& p, LightingTerms terms) {
  RenderOptions o;
  o.width = p.width;
  o.height = p.height;
  o.terms = terms;
  return o;
}

std::string LookupName(Lookup l) {
  return l == Lookup::kNearest ? "nearest" : "interpolated";
}

std::string Join(const std::vector<std::string>& v, const std::string& sep) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// §5.3

void RunDifferences(Context& ctx) {
  const Plan& p = ctx.plan;
  ctx.Md("## §5.3 Visual analysis of the error (Figs 5.12-5.18)\n");
  ctx.Md("Indirect light only (direct light is the same in both and would only add rounding), " +
         Num(p.width) + "x" + Num(p.height) + " pixels, the scene's default light, " +
         Num(p.points) + " points and " + Num(p.diffVpls) +
         " VPLs requested. The reference is the brute-force sum at the same points. Difference "
         "images are |cut - reference| of the 8-bit sRGB renders (one exposure per scene) times "
         "a magnification: 'common' is the largest factor that clips no channel in any of the "
         "four (the thesis' Figs 5.15, 5.17, 5.18), 'own' the largest for each image alone "
         "(Fig 5.16). Nearest-point lookup as in the thesis; the same with interpolation for "
         "Fig 5.12.\n");
  CsvWriter csv(ctx.Csv("differences"), {"scene", "lookup", "vpls", "points", "tau", "mean_cut",
                                         "err_mean", "err_p99", "mean_diff_8bit", "max_diff_8bit",
                                         "rel_l1", "magnification_common", "magnification_own"});
  std::vector<std::string> tableRows;
  for (const std::string& name : p.diffScenes) {
    const Workspace::Loaded* L = ctx.workspace->Get(name);
    if (!L) {
      ctx.Md("- " + name + " skipped: " + ctx.workspace->SkipReason(name));
      continue;
    }
    const Scene& scene = L->scene;
    auto pre = ctx.workspace->Pre(name, p.points, p.diffVpls);
    const std::vector<Light>& lights = scene.lights;
    const PointSet points(pre->points);
    TimedPipeline brute(*L->tracer, *pre, BruteOptions());
    brute.Update(lights);
    std::vector<std::vector<Rgb>> irradiance;
    std::vector<double> meanCut;
    std::vector<RelativeErrors> errors;
    for (float tau : p.taus) {
      TimedPipeline cuts(*L->tracer, *pre, CutsOptions(tau, Bound::kSphere));
      cuts.Update(lights);
      irradiance.push_back(cuts.irradiance());
      meanCut.push_back(cuts.meanCut());
      errors.push_back(RelativeError(cuts.irradiance(), brute.irradiance()));
    }
    const Renderer renderer(*L->tracer);
    const RenderOptions ro = Options(p, LightingTerms::kIndirectOnly);
    float scale = 0;
    for (Lookup lookup : {Lookup::kNearest, Lookup::kInterpolate}) {
      const std::string ln = LookupName(lookup);
      const PointSetLight refLight(points, brute.irradiance(), lookup);
      const Image ref = renderer.Render(scene.camera, lights, ro, &refLight);
      if (scale == 0) scale = AutoScale(ref);
      std::vector<Image> renders;
      std::vector<float> maxDiff;
      for (size_t i = 0; i < p.taus.size(); ++i) {
        const PointSetLight light(points, irradiance[i], lookup);
        renders.push_back(renderer.Render(scene.camera, lights, ro, &light));
        maxDiff.push_back(MaxDisplayDifference(renders.back(), ref, scale));
      }
      const int common = Magnification(*std::max_element(maxDiff.begin(), maxDiff.end()));
      const std::string stem = name + "_" + ln;
      ctx.Picture(stem + "_reference", Scaled(ref, scale));
      std::vector<Image> scaled, diffCommon, diffOwn;
      std::vector<std::string> owns;
      for (size_t i = 0; i < p.taus.size(); ++i) {
        const std::string tn = TauName(p.taus[i]);
        const int own = Magnification(maxDiff[i]);
        std::string ownName = "x";
        ownName += Num(own) + " (tau " + tn + ")";
        owns.push_back(ownName);
        scaled.push_back(Scaled(renders[i], scale));
        diffCommon.push_back(DifferenceImage(renders[i], ref, scale, static_cast<float>(common)));
        diffOwn.push_back(DifferenceImage(renders[i], ref, scale, static_cast<float>(own)));
        ctx.Picture(stem + "_tau" + tn, scaled.back());
        ctx.Picture(stem + "_tau" + tn + "_diff_x" + Num(common), diffCommon.back());
        ctx.Picture(stem + "_tau" + tn + "_diff_own_x" + Num(own), diffOwn.back());
        const double meanDiff = MeanDisplayDifference(renders[i], ref, scale);
        csv.Row({name, ln, Num(pre->vpls.size()), Num(pre->points.size()), tn, Num(meanCut[i], 5),
                 Num(errors[i].mean, 4), Num(errors[i].p99, 4), Num(255 * meanDiff, 4),
                 Num(std::round(255 * maxDiff[i])), Num(RelativeL1(renders[i], ref), 4),
                 Num(common), Num(own)});
        tableRows.push_back("| " + name + " | " + ln + " | " + tn + " | " + Fixed(meanCut[i], 1) +
                            " | " + Fixed(100 * errors[i].mean, 2) + "% | " +
                            Fixed(100 * RelativeL1(renders[i], ref), 2) + "% | " +
                            Fixed(255 * meanDiff, 3) + " | " + Num(std::round(255 * maxDiff[i])) +
                            " | x" + Num(common) + " | x" + Num(own) + " |");
      }
      std::string taus;
      for (float tau : p.taus) taus += (taus.empty() ? "" : ", ") + TauName(tau);
      ctx.Md("### " + name + ", " + ln + " lookup\n");
      ctx.Figure(ctx.Picture("strip_" + stem + "_renders", Montage(scaled)),
                 "Indirect light at tau " + taus + " (left to right; thesis Figs 5.13-5.14).");
      ctx.Figure(ctx.Picture("strip_" + stem + "_diff_common", Montage(diffCommon)),
                 "Differences against the brute force, common magnification x" + Num(common) +
                     " (thesis Figs 5.15, 5.17, 5.18).");
      ctx.Figure(ctx.Picture("strip_" + stem + "_diff_own", Montage(diffOwn)),
                 "Differences, each image's own magnification: " + Join(owns, ", ") +
                     " (thesis Fig 5.16).");
    }
    Log("5.3 %s: difference images written", name.c_str());
  }
  csv.Close();
  ctx.Md(
      "| scene | lookup | tau | mean cut | mean rel. error at the points | rel. L1 of the "
      "image | mean diff (8-bit levels) | max diff (8-bit levels) | common magn. | own magn. |");
  ctx.Md("|---|---|---|---|---|---|---|---|---|---|");
  for (const std::string& r : tableRows) ctx.Md(r);
  ctx.Md(
      "\nThe thesis' magnifications (nearest lookup, its own exposure and VPL sets): Buddha x6 "
      "common and x42, x19, x10, x6 own (tau 0.02 .. 0.2); Maze x36 common; Colourful x23 "
      "common. A larger factor means a smaller largest difference.\n");
}

// ---------------------------------------------------------------------------------------------
// §5.4 and §5.5

void RunDensities(Context& ctx) {
  const Plan& p = ctx.plan;
  ctx.Md("## §5.4 Visual effects of the point density (Figs 5.19-5.20)\n");
  const Workspace::Loaded* L = ctx.workspace->Get(p.densityScene);
  if (!L) {
    ctx.Md("Skipped: " + ctx.workspace->SkipReason(p.densityScene) + "\n");
  } else {
    const Scene& scene = L->scene;
    // The thesis' Fig 5.20 pose: the light behind the statue, turned away from it, so the
    // statue is lit by the room alone.
    std::vector<Light> lights = scene.lights;
    std::string pose = "the scene's default light";
    if (p.densityScene == "buddha" && !lights.empty()) {
      Vec3 away = scene.camera.target - scene.camera.position;
      away.y = 0;
      away = Normalize(away);
      lights[0].position = scene.camera.target + away * 0.9f + Vec3{0, 0.3f, 0};
      lights[0].direction = away;
      pose = "the light behind the statue, turned away from it (as the thesis' Fig 5.20)";
    }
    ctx.Md(p.densityScene + ", " + Num(p.densityVpls) + " VPLs requested (the thesis: 2368), " +
           pose +
           ", tau 0.02, sphere bounds. Top: each point's patch (nearest-point lookup) in a "
           "colour of its own (the thesis shows the points as dots, Fig 5.19); then the "
           "interpolated indirect light alone and the full render (Fig 5.20).\n");
    CsvWriter csv(ctx.Csv("densities"), {"scene", "points_requested", "points", "vpls",
                                         "point_spacing_m", "cuts_cpu_ms", "mean_cut"});
    const Renderer renderer(*L->tracer);
    std::vector<Image> patches, indirect, full;
    std::vector<std::string> captions;
    for (uint32_t n : p.densityPoints) {
      auto pre = ctx.workspace->Pre(p.densityScene, n, p.densityVpls);
      TimedPipeline cuts(*L->tracer, *pre, CutsOptions(0.02f, Bound::kSphere));
      const FrameTimes ft = cuts.Update(lights);
      const PointSet points(pre->points);
      const PointPatches patchLight(points);
      const Image pi = renderer.Render(scene.camera, lights,
                                       Options(p, LightingTerms::kIndirectOnly), &patchLight);
      patches.push_back(Scaled(pi, AutoScale(pi)));
      const PointSetLight light(points, cuts.irradiance(), Lookup::kInterpolate);
      indirect.push_back(
          renderer.Render(scene.camera, lights, Options(p, LightingTerms::kIndirectOnly), &light));
      full.push_back(
          renderer.Render(scene.camera, lights, Options(p, LightingTerms::kAll), &light));
      csv.Row({p.densityScene, Num(n), Num(pre->points.size()), Num(pre->vpls.size()),
               Num(pre->parameters.pointSpacing, 4), Num(ft.cuts.cpu, 5), Num(ft.meanCut, 5)});
      captions.push_back(Num(pre->points.size()) + " points (spacing " +
                         Fixed(pre->parameters.pointSpacing, 3) + " m)");
      Log("5.4 %s: %zu points rendered", p.densityScene.c_str(), pre->points.size());
    }
    csv.Close();
    const float si = AutoScale(indirect.back()), sf = AutoScale(full.back());
    for (size_t i = 0; i < full.size(); ++i) {
      const std::string stem = p.densityScene + "_points" + Num(p.densityPoints[i]);
      ctx.Picture(stem + "_patches", patches[i]);
      indirect[i] = Scaled(indirect[i], si);
      full[i] = Scaled(full[i], sf);
      ctx.Picture(stem + "_indirect", indirect[i]);
      ctx.Picture(stem + "_full", full[i]);
    }
    const std::string list = Join(captions, ", ");
    ctx.Figure(ctx.Picture("strip_densities_patches", Montage(patches)),
               "Point sets: " + list +
                   " (thesis: 2292, 4216, 8614 and a fourth count lost in the text we have).");
    ctx.Figure(ctx.Picture("strip_densities_indirect", Montage(indirect)),
               "Interpolated indirect light at these densities.");
    ctx.Figure(ctx.Picture("strip_densities_full", Montage(full)),
               "Direct + indirect light at these densities (thesis Fig 5.20).");
  }

  ctx.Md("## §5.5 Visual effects of the VPL density (Fig 5.21)\n");
  const Workspace::Loaded* V = ctx.workspace->Get(p.vplDensityScene);
  if (!V) {
    ctx.Md("Skipped: " + ctx.workspace->SkipReason(p.vplDensityScene) + "\n");
    return;
  }
  const Scene& scene = V->scene;
  ctx.Md(p.vplDensityScene + ", " + Num(p.points) +
         " points requested, the scene's default light, tau 0.02, interpolated lookup.\n");
  CsvWriter csv(ctx.Csv("vpldensity"), {"scene", "vpls_requested", "vpls", "points",
                                        "vpl_update_cpu_ms", "cuts_cpu_ms", "mean_cut"});
  const Renderer renderer(*V->tracer);
  std::vector<Image> indirect, full;
  std::vector<std::string> captions;
  for (uint32_t m : p.vplDensityVpls) {
    auto pre = ctx.workspace->Pre(p.vplDensityScene, p.points, m);
    TimedPipeline cuts(*V->tracer, *pre, CutsOptions(0.02f, Bound::kSphere));
    const FrameTimes ft = cuts.Update(scene.lights);
    const PointSet points(pre->points);
    const PointSetLight light(points, cuts.irradiance(), Lookup::kInterpolate);
    indirect.push_back(renderer.Render(scene.camera, scene.lights,
                                       Options(p, LightingTerms::kIndirectOnly), &light));
    full.push_back(
        renderer.Render(scene.camera, scene.lights, Options(p, LightingTerms::kAll), &light));
    csv.Row({p.vplDensityScene, Num(m), Num(pre->vpls.size()), Num(pre->points.size()),
             Num(ft.vpl.cpu, 5), Num(ft.cuts.cpu, 5), Num(ft.meanCut, 5)});
    captions.push_back(Num(pre->vpls.size()) + " VPLs");
  }
  csv.Close();
  const float si = AutoScale(indirect.back()), sf = AutoScale(full.back());
  for (size_t i = 0; i < full.size(); ++i) {
    const std::string stem = p.vplDensityScene + "_vpls" + Num(p.vplDensityVpls[i]);
    indirect[i] = Scaled(indirect[i], si);
    full[i] = Scaled(full[i], sf);
    ctx.Picture(stem + "_indirect", indirect[i]);
    ctx.Picture(stem + "_full", full[i]);
  }
  const std::string list = Join(captions, " and ");
  ctx.Figure(ctx.Picture("strip_vpldensity_full", Montage(full)),
             "Direct + indirect light with " + list + " (thesis Fig 5.21: 617 and 6506).");
  ctx.Figure(ctx.Picture("strip_vpldensity_indirect", Montage(indirect)),
             "The indirect light alone with " + list + ".");
}

}  // namespace lcgi::app::exp
