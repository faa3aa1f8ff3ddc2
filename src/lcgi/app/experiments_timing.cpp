// The time experiments of the thesis' §5.2: Lightcuts time over the light's animation (§5.2.1,
// Fig 5.3), against the brute force over the VPL count (§5.2.2, Figs 5.6-5.9) and with
// bounding spheres against bounding boxes (§5.2.3, Figs 5.10-5.11).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <numeric>

#include "lcgi/app/experiments_sections.h"
#include "lcgi/runtime/bruteforce.h"
#include "lcgi/util/error.h"

namespace lcgi::app::exp {

std::vector<Light> PoseAt(const Scene& scene, float t) {
  return scene.animation.enabled ? LightsAt(scene, t) : scene.lights;
}

float FrameTime(const Scene& scene, int f, int n) {
  const float period = scene.animation.enabled ? scene.animation.period : 1.0f;
  return period * static_cast<float>(f) / static_cast<float>(std::max(1, n));
}

GiOptions CutsOptions(float tau, Bound bound) {
  GiOptions o;
  o.method = GiMethod::kLightcuts;
  o.cuts.tau = tau;
  o.cuts.bound = bound;
  return o;
}

GiOptions BruteOptions() {
  GiOptions o;
  o.method = GiMethod::kBruteForce;
  return o;
}

std::string TauName(float tau) {
  return Num(tau, 3);
}

namespace {

/// The best (least CPU) of the frame's cuts and `extra` re-runs.
StageTime BestCuts(TimedPipeline& p, const FrameTimes& first, int extra) {
  StageTime best = first.cuts;
  if (extra > 0) {
    const StageTime again = p.RerunCuts(extra);
    if (again.cpu < best.cpu) best = again;
  }
  return best;
}

double Mean(const std::vector<double>& v) {
  return v.empty() ? 0 : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

/// The index at which the series (of equal length) are nearest their means, by the sum of the
/// relative deviations; the first such index. The thesis' "average" configuration, picked here
/// by the mean cut size: the thesis picked by time, which the cut size follows, but times move
/// between runs and machines and cut sizes do not, so the pose is the same in every run.
size_t NearestToMeans(std::initializer_list<const std::vector<double>*> series) {
  size_t n = SIZE_MAX;
  std::vector<double> means;
  for (const std::vector<double>* v : series) {
    n = std::min(n, v->size());
    means.push_back(std::max(1e-9, Mean(*v)));
  }
  size_t best = 0;
  double bestScore = INFINITY;
  for (size_t i = 0; i < n; ++i) {
    double score = 0;
    size_t k = 0;
    for (const std::vector<double>* v : series) score += std::abs((*v)[i] / means[k++] - 1);
    if (score < bestScore) bestScore = score, best = i;
  }
  return best;
}

/// A whitespace-separated data file for gnuplot: a header of quoted column names, then rows;
/// missing values are "-".
void WriteDat(const fs::path& path, const std::vector<std::string>& header,
              const std::vector<std::vector<double>>& rows) {
  std::string text;
  for (size_t i = 0; i < header.size(); ++i) text += (i ? " \"" : "\"") + header[i] + "\"";
  text += "\n";
  for (const auto& row : rows) {
    for (size_t i = 0; i < row.size(); ++i) {
      if (i) text += ' ';
      text += std::isfinite(row[i]) ? Num(row[i], 7) : "-";
    }
    text += "\n";
  }
  WriteTextFile(path, text);
}

/// "2, 3, 4" for gnuplot column lists.
std::string Columns(int from, int to) {
  std::string s;
  for (int c = from; c <= to; ++c) {
    if (!s.empty()) s += ' ';
    s += std::to_string(c);
  }
  return "'" + s + "'";
}

/// "+10.9%": a relative to b.
std::string Percent(double a, double b) {
  return b > 0 ? (a >= b ? "+" : "") + Fixed(100 * (a / b - 1), 1) + "%" : "-";
}

std::string Ratio(double a, double b) {
  return b > 0 ? Fixed(a / b, 2) + "x" : "-";
}

}  // namespace

float AveragePose(Context& ctx, const std::string& name) {
  if (auto it = ctx.averagePose.find(name); it != ctx.averagePose.end()) return it->second;
  const Workspace::Loaded* L = ctx.workspace->Get(name);
  if (!L || !L->scene.animation.enabled) return ctx.averagePose[name] = 0;
  const Plan& p = ctx.plan;
  auto pre = ctx.workspace->Pre(name, p.points, p.poseVpls);
  TimedPipeline cuts(*L->tracer, *pre, CutsOptions(0.02f, Bound::kSphere));
  std::vector<double> cut;
  std::vector<float> ts;
  for (int f = 0; f < p.poseFrames; ++f) {
    const float t = FrameTime(L->scene, f, p.poseFrames);
    cut.push_back(cuts.Update(PoseAt(L->scene, t)).meanCut);
    ts.push_back(t);
  }
  const float t = ts[NearestToMeans({&cut})];
  Log("%s: average light pose at t = %.2f s (of %d frames)", name.c_str(), t, p.poseFrames);
  return ctx.averagePose[name] = t;
}

// ---------------------------------------------------------------------------------------------
// §5.2.1

void RunSweep(Context& ctx) {
  const Plan& p = ctx.plan;
  ctx.Md("## §5.2.1 Time as a function of the light position (Fig 5.3)\n");
  const Workspace::Loaded* L = ctx.workspace->Get(p.sweepScene);
  if (!L) {
    ctx.Md("Skipped: " + ctx.workspace->SkipReason(p.sweepScene) + "\n");
    return;
  }
  const Scene& scene = L->scene;
  ctx.Md("Scene " + p.sweepScene + ", " + Num(p.points) + " points requested, tau 0.02, sphere " +
         "bounds; the light follows the scene's animation over one period (" +
         Num(scene.animation.period) + " s) in " + Num(p.sweepFrames) +
         " frames. Per frame: CPU time of the VPL update, the tree refresh and the cuts (best of " +
         Num(p.sweepRepeats) + " runs of the cuts).\n");
  CsvWriter csv(ctx.Csv("sweep"),
                {"scene", "vpls_requested", "vpls", "points", "frame", "t_s", "tau",
                 "vpl_update_cpu_ms", "vpl_update_wall_ms", "tree_refresh_cpu_ms",
                 "tree_refresh_wall_ms", "cuts_cpu_ms", "cuts_wall_ms", "mean_cut"});
  struct Series {
    uint32_t requested = 0;
    size_t vpls = 0, points = 0;
    std::vector<double> t, vpl, tree, cuts, cut;
  };
  std::vector<Series> series;
  for (uint32_t m : p.sweepVpls) {
    auto pre = ctx.workspace->Pre(p.sweepScene, p.points, m);
    TimedPipeline cuts(*L->tracer, *pre, CutsOptions(0.02f, Bound::kSphere));
    Series s;
    s.requested = m;
    s.vpls = pre->vpls.size();
    s.points = pre->points.size();
    for (int f = 0; f < p.sweepFrames; ++f) {
      const float t = FrameTime(scene, f, p.sweepFrames);
      const FrameTimes ft = cuts.Update(PoseAt(scene, t));
      const StageTime c = BestCuts(cuts, ft, p.sweepRepeats - 1);
      s.t.push_back(t);
      s.vpl.push_back(ft.vpl.cpu);
      s.tree.push_back(ft.tree.cpu);
      s.cuts.push_back(c.cpu);
      s.cut.push_back(ft.meanCut);
      csv.Row({p.sweepScene, Num(m), Num(s.vpls), Num(s.points), Num(f), Num(t, 4), "0.02",
               Num(ft.vpl.cpu, 4), Num(ft.vpl.wall, 4), Num(ft.tree.cpu, 4), Num(ft.tree.wall, 4),
               Num(c.cpu, 4), Num(c.wall, 4), Num(ft.meanCut, 5)});
      if ((f + 1) % 20 == 0 || f + 1 == p.sweepFrames)
        Log("5.2.1 %s %zu VPLs: frame %d/%d", p.sweepScene.c_str(), s.vpls, f + 1, p.sweepFrames);
    }
    series.push_back(std::move(s));
  }
  csv.Close();

  // The table: extremes and their ratio, per VPL set.
  ctx.Md(
      "| VPLs | points | mean VPL update ms | mean tree ms | mean cuts ms | cheapest frame "
      "(t) | dearest frame (t) | dearest / cheapest | mean cut min..max |");
  ctx.Md("|---|---|---|---|---|---|---|---|---|");
  for (const Series& s : series) {
    const auto [lo, hi] = std::minmax_element(s.cuts.begin(), s.cuts.end());
    const auto [clo, chi] = std::minmax_element(s.cut.begin(), s.cut.end());
    const size_t ilo = static_cast<size_t>(lo - s.cuts.begin());
    const size_t ihi = static_cast<size_t>(hi - s.cuts.begin());
    ctx.Md("| " + Num(s.vpls) + " | " + Num(s.points) + " | " + Fixed(Mean(s.vpl), 1) + " | " +
           Fixed(Mean(s.tree), 2) + " | " + Fixed(Mean(s.cuts), 1) + " | " + Fixed(*lo, 1) +
           " ms (" + Fixed(s.t[ilo], 1) + " s) | " + Fixed(*hi, 1) + " ms (" + Fixed(s.t[ihi], 1) +
           " s) | " + Ratio(*hi, *lo) + " | " + Fixed(*clo, 1) + ".." + Fixed(*chi, 1) + " |");
  }
  ctx.Md("\nCPU times are summed over the " + Num(ctx.threads) +
         " worker threads (divide by the thread count for an idle machine's wall-clock time).\n");
  if (series.size() >= 2) {
    const Series& a = series.front();
    const Series& b = series.back();
    const size_t ilo =
        static_cast<size_t>(std::min_element(b.cuts.begin(), b.cuts.end()) - b.cuts.begin());
    const size_t ihi =
        static_cast<size_t>(std::max_element(b.cuts.begin(), b.cuts.end()) - b.cuts.begin());
    // Correlation of the two curves (the thesis: "both graphs follow the same pattern").
    const double ma = Mean(a.cuts), mb = Mean(b.cuts);
    double sab = 0, saa = 0, sbb = 0;
    for (size_t i = 0; i < std::min(a.cuts.size(), b.cuts.size()); ++i) {
      sab += (a.cuts[i] - ma) * (b.cuts[i] - mb);
      saa += (a.cuts[i] - ma) * (a.cuts[i] - ma);
      sbb += (b.cuts[i] - mb) * (b.cuts[i] - mb);
    }
    const double corr = saa > 0 && sbb > 0 ? sab / std::sqrt(saa * sbb) : 0;
    ctx.Md("| | ours | thesis |");
    ctx.Md("|---|---|---|");
    for (const Series& s : series) {
      const auto [lo, hi] = std::minmax_element(s.cuts.begin(), s.cuts.end());
      ctx.Md("| dearest / cheapest pose, " + Num(s.vpls) + " VPLs | " + Ratio(*hi, *lo) +
             " | about 3x |");
    }
    ctx.Md("| " + Num(b.vpls) + " / " + Num(a.vpls) + " VPLs (" + Ratio(b.vpls, a.vpls) +
           "), cuts time at the cheapest pose (t = " + Fixed(b.t[ilo], 1) + " s) | " +
           Ratio(b.cuts[ilo], a.cuts[ilo]) + " | 3x (t = 11.5 s) |");
    ctx.Md("| the same at the dearest pose (t = " + Fixed(b.t[ihi], 1) + " s) | " +
           Ratio(b.cuts[ihi], a.cuts[ihi]) + " | 3.4x (t = 24.0 s) |");
    ctx.Md("| mean over the frames | " + Ratio(Mean(b.cuts), Mean(a.cuts)) + " | - |");
    ctx.Md("| correlation of the two curves | " + Fixed(corr, 2) +
           " | \"approximately the same pattern\" |\n");
    // The thesis' average pose: the frame nearest both mean cut sizes.
    const size_t best = NearestToMeans({&a.cut, &b.cut});
    ctx.averagePose[p.sweepScene] = static_cast<float>(a.t[best]);
    ctx.Md("The frame nearest both mean cut sizes (t = " + Fixed(a.t[best], 2) +
           " s; the thesis found t = 13.2 s, nearest its mean times) is the fixed pose of §5.2.2 "
           "on " +
           p.sweepScene + ".\n");
  }

  // Plots: Fig 5.3 (cuts time per frame, mean cut on the second axis) and the stages.
  std::vector<std::string> header{"t (s)"};
  for (const Series& s : series) header.push_back(Num(s.vpls) + " VPLs: cuts");
  for (const Series& s : series) header.push_back(Num(s.vpls) + " VPLs: mean cut");
  std::vector<std::string> stageHeader{"t (s)"};
  for (const Series& s : series) {
    stageHeader.push_back(Num(s.vpls) + " VPLs: VPL update");
    stageHeader.push_back(Num(s.vpls) + " VPLs: tree refresh");
    stageHeader.push_back(Num(s.vpls) + " VPLs: cuts");
  }
  std::vector<std::vector<double>> rows, stageRows;
  for (size_t f = 0; f < series[0].t.size(); ++f) {
    std::vector<double> r{series[0].t[f]}, sr{series[0].t[f]};
    for (const Series& s : series) r.push_back(s.cuts[f]);
    for (const Series& s : series) r.push_back(s.cut[f]);
    for (const Series& s : series) {
      sr.push_back(s.vpl[f]);
      sr.push_back(s.tree[f]);
      sr.push_back(s.cuts[f]);
    }
    rows.push_back(r);
    stageRows.push_back(sr);
  }
  const int n = static_cast<int>(series.size());
  WriteDat(ctx.Dat("sweep"), header, rows);
  ctx.Figure(ctx.plotter->Plot("lines", "sweep",
                               {{"datafile", GpString("plots/sweep.dat")},
                                {"plottitle", GpString("Lightcuts time over the light animation, " +
                                                       p.sweepScene + " (thesis Fig 5.3)")},
                                {"xlabel", GpString("light animation time (s)")},
                                {"ylabel", GpString("cuts CPU time (ms, all threads)")},
                                {"y2label", GpString("mean cut size (nodes)")},
                                {"y1cols", Columns(2, 1 + n)},
                                {"y2cols", Columns(2 + n, 1 + 2 * n)}}),
             "Cuts time per frame (solid, left axis) and mean cut size (dashed, right axis).");
  WriteDat(ctx.Dat("sweep_stages"), stageHeader, stageRows);
  ctx.Figure(ctx.plotter->Plot(
                 "lines", "sweep_stages",
                 {{"datafile", GpString("plots/sweep_stages.dat")},
                  {"plottitle", GpString("Per-frame stages over the animation, " + p.sweepScene)},
                  {"xlabel", GpString("light animation time (s)")},
                  {"ylabel", GpString("CPU time (ms, all threads)")},
                  {"y1cols", Columns(2, 1 + 3 * n)},
                  {"logy", "1"}}),
             "VPL update, tree refresh and cuts per frame.");
}

// ---------------------------------------------------------------------------------------------
// §5.2.2

namespace {

struct CountCell {
  size_t vpls = 0;
  double brute = NAN, scalar = NAN;
  std::vector<double> cuts, speedup, meanCut, errMean, errP99;
};

/// "~1900" from the speed-ups over the counts: the count where the speed-up crosses 1 for
/// good, interpolated on log(count).
std::string BreakEven(const std::vector<std::pair<double, double>>& countSpeedup) {
  if (countSpeedup.empty()) return "-";
  size_t first = countSpeedup.size();
  for (size_t i = countSpeedup.size(); i-- > 0;) {
    if (countSpeedup[i].second >= 1)
      first = i;
    else
      break;
  }
  if (first == countSpeedup.size()) return "> " + Num(countSpeedup.back().first);
  if (first == 0) return "< " + Num(countSpeedup.front().first);
  const auto [n0, s0] = countSpeedup[first - 1];
  const auto [n1, s1] = countSpeedup[first];
  const double f = s1 > s0 ? (1 - s0) / (s1 - s0) : 0.5;
  return "~" + Num(std::round(std::exp(std::log(n0) + f * (std::log(n1) - std::log(n0)))));
}

}  // namespace

void RunVplCounts(Context& ctx) {
  const Plan& p = ctx.plan;
  ctx.Md("## §5.2.2 Time as a function of the number of VPLs (Figs 5.6-5.9)\n");
  ctx.Md(
      "Per scene one light pose is fixed: the frame of a sweep of the light (§5.2.1's on its "
      "scene, else " +
      Num(p.poseFrames) +
      " frames) whose mean cut size is nearest the mean. The "
      "thesis chose its pose by the cuts time, which follows the cut size; the cut size does not "
      "depend on the machine, so the pose is the same in every run. For "
      "each VPL set the cuts run at each tau, the brute force (our vectorised AVX-512 or AVX2 sum, "
      "and once the scalar loop) on the same points and VPL intensities; times are the best "
      "CPU time of " +
      Num(p.repeats) +
      " runs. Errors are per point, relative, on luminance, against the brute force.\n");
  CsvWriter csv(ctx.Csv("vplcount"),
                {"scene", "vpls_requested", "vpls", "points", "pose_t_s", "tau", "cuts_cpu_ms",
                 "cuts_wall_ms", "brute_cpu_ms", "brute_wall_ms", "scalar_brute_cpu_ms", "speedup",
                 "speedup_vs_scalar", "mean_cut", "err_mean", "err_p99", "vpl_update_cpu_ms",
                 "tree_refresh_cpu_ms"});
  const size_t nt = p.taus.size();
  // results[scene][count index]
  std::map<std::string, std::vector<CountCell>> results;
  std::vector<std::string> scenes;
  for (const std::string& name : p.countScenes) {
    const Workspace::Loaded* L = ctx.workspace->Get(name);
    if (!L) {
      ctx.Md("- " + name + " skipped: " + ctx.workspace->SkipReason(name));
      continue;
    }
    scenes.push_back(name);
    const float t = AveragePose(ctx, name);
    const std::vector<Light> lights = PoseAt(L->scene, t);
    std::vector<CountCell>& cells = results[name];
    for (uint32_t m : p.vplCounts) {
      auto pre = ctx.workspace->Pre(name, p.points, m);
      CountCell cell;
      cell.vpls = pre->vpls.size();
      TimedPipeline brute(*L->tracer, *pre, BruteOptions());
      const FrameTimes bf = brute.Update(lights);
      const StageTime b = BestCuts(brute, bf, p.repeats - 1);
      cell.brute = b.cpu;
      if (pre->vpls.size() <= p.scalarMaxVpls) {
        std::vector<Rgb> out(pre->points.size());
        BruteForceOptions so;
        so.vectorised = false;
        Stopwatch w;
        BruteForceIrradiance(brute.vpls(), brute.intensity(), pre->points, pre->visibility, out,
                             so);
        cell.scalar = w.CpuMs();
      }
      for (float tau : p.taus) {
        TimedPipeline cuts(*L->tracer, *pre, CutsOptions(tau, Bound::kSphere));
        const FrameTimes ft = cuts.Update(lights);
        const StageTime c = BestCuts(cuts, ft, p.repeats - 1);
        const RelativeErrors err = RelativeError(cuts.irradiance(), brute.irradiance());
        cell.cuts.push_back(c.cpu);
        cell.speedup.push_back(c.cpu > 0 ? b.cpu / c.cpu : NAN);
        cell.meanCut.push_back(ft.meanCut);
        cell.errMean.push_back(err.mean);
        cell.errP99.push_back(err.p99);
        csv.Row({name, Num(m), Num(cell.vpls), Num(pre->points.size()), Num(t, 4), TauName(tau),
                 Num(c.cpu, 5), Num(c.wall, 5), Num(b.cpu, 5), Num(b.wall, 5),
                 std::isfinite(cell.scalar) ? Num(cell.scalar, 5) : "", Num(cell.speedup.back(), 4),
                 std::isfinite(cell.scalar) ? Num(cell.scalar / c.cpu, 4) : "", Num(ft.meanCut, 5),
                 Num(err.mean, 4), Num(err.p99, 4), Num(ft.vpl.cpu, 4), Num(ft.tree.cpu, 4)});
      }
      Log("5.2.2 %s %zu VPLs: brute %.1f ms, cuts %.1f..%.1f ms (CPU)", name.c_str(), cell.vpls,
          cell.brute, cell.cuts.back(), cell.cuts.front());
      cells.push_back(std::move(cell));
    }
  }
  csv.Close();

  // Per scene: a table and Fig 5.6-5.8.
  for (const std::string& name : scenes) {
    const std::vector<CountCell>& cells = results[name];
    ctx.Md("\n### " + name + " (pose t = " + Fixed(ctx.averagePose[name], 2) + " s)\n");
    std::string head = "| VPLs | brute ms | scalar ms |", rule = "|---|---|---|";
    for (float tau : p.taus) head += " tau " + TauName(tau) + ": ms / speed-up / cut |";
    for (size_t i = 0; i < nt; ++i) rule += "---|";
    ctx.Md(head);
    ctx.Md(rule);
    for (const CountCell& c : cells) {
      std::string row = "| " + Num(c.vpls) + " | " + Fixed(c.brute, 1) + " | " +
                        (std::isfinite(c.scalar) ? Fixed(c.scalar, 0) : "-") + " |";
      for (size_t i = 0; i < nt; ++i) {
        row += ' ';
        row += Fixed(c.cuts[i], 1) + " / " + Fixed(c.speedup[i], 2) + "x / " +
               Fixed(c.meanCut[i], 1) + " |";
      }
      ctx.Md(row);
    }
    std::string err = "\nMean (99th percentile) relative error at the largest set:";
    if (!cells.empty())
      for (size_t i = 0; i < nt; ++i)
        err += " tau " + TauName(p.taus[i]) + ": " + Fixed(100 * cells.back().errMean[i], 2) +
               "% (" + Fixed(100 * cells.back().errP99[i], 1) + "%)" + (i + 1 < nt ? ";" : ".");
    ctx.Md(err + "\n");
    std::vector<std::string> header{"VPLs", "brute force (SIMD)"};
    for (float tau : p.taus) header.push_back("tau = " + TauName(tau));
    header.push_back("brute force (scalar)");
    std::vector<std::vector<double>> rows;
    for (const CountCell& c : cells) {
      std::vector<double> r{static_cast<double>(c.vpls), c.brute};
      for (double x : c.cuts) r.push_back(x);
      r.push_back(c.scalar);
      rows.push_back(r);
    }
    WriteDat(ctx.Dat("vplcount_" + name), header, rows);
    ctx.Figure(ctx.plotter->Plot("lines", "vplcount_" + name,
                                 {{"datafile", GpString("plots/vplcount_" + name + ".dat")},
                                  {"plottitle", GpString("Lightcuts vs brute force, " + name +
                                                         " (thesis Figs 5.6-5.8)")},
                                  {"xlabel", GpString("number of VPLs")},
                                  {"ylabel", GpString("CPU time (ms, all threads)")},
                                  {"y1cols", Columns(2, 3 + static_cast<int>(nt))},
                                  {"logx", "1"},
                                  {"logy", "1"},
                                  {"points", "1"}}),
               "Time of the cuts per tau and of the brute force (" + name + ").");
  }

  // Fig 5.9: speed-up bars per tau, one cluster per VPL set, one bar per scene.
  if (!scenes.empty()) {
    for (int scalar = 0; scalar < 2; ++scalar) {
      std::string files, titles;
      for (size_t i = 0; i < nt; ++i) {
        const std::string dat =
            std::string(scalar ? "speedup_scalar_tau" : "speedup_tau") + TauName(p.taus[i]);
        std::vector<std::string> header{"VPLs"};
        for (const std::string& s : scenes) header.push_back(s);
        std::vector<std::vector<double>> rows;
        for (size_t k = 0; k < p.vplCounts.size(); ++k) {
          std::vector<double> r{static_cast<double>(p.vplCounts[k])};
          for (const std::string& s : scenes) {
            const CountCell& c = results[s][k];
            r.push_back(scalar ? c.scalar / c.cuts[i] : c.speedup[i]);
          }
          rows.push_back(r);
        }
        WriteDat(ctx.Dat(dat), header, rows);
        files += (files.empty() ? "" : " ") + ("plots/" + dat + ".dat");
        titles += (titles.empty() ? "" : " ") + ("tau=" + TauName(p.taus[i]));
      }
      const std::string name = scalar ? "speedup_scalar" : "speedup";
      ctx.Figure(
          ctx.plotter->Plot("bars", name,
                            {{"files", GpString(files)},
                             {"titles", GpString(titles)},
                             {"ncols", Num(1 + static_cast<double>(scenes.size()))},
                             {"ylabel", GpString(scalar ? "speed-up over the scalar brute force"
                                                        : "speed-up over the SIMD brute force")},
                             {"xlabel", GpString("VPLs (requested)")}}),
          scalar ? "Speed-up of Lightcuts over the scalar brute-force loop (the thesis' kind "
                   "of reference)."
                 : "Speed-up of Lightcuts over our vectorised brute force (thesis Fig 5.9: "
                   "bars above 1 mean Lightcuts is faster).");
    }
  }

  // The thesis' figures beside ours.
  auto cellAt = [&](const std::string& s, uint32_t requested) -> const CountCell* {
    if (!results.count(s)) return nullptr;
    for (size_t k = 0; k < p.vplCounts.size(); ++k)
      if (p.vplCounts[k] == requested && k < results[s].size()) return &results[s][k];
    return nullptr;
  };
  auto tauIndex = [&](float tau) -> size_t {
    for (size_t i = 0; i < nt; ++i)
      if (std::abs(p.taus[i] - tau) < 1e-6f) return i;
    return nt;
  };
  const size_t t002 = tauIndex(0.02f), t01 = tauIndex(0.1f), t02 = tauIndex(0.2f);
  ctx.Md("\n### Against the thesis\n");
  ctx.Md("| figure | ours (vs SIMD brute force) | ours (vs scalar brute force) | thesis |");
  ctx.Md("|---|---|---|---|");
  auto speedRow = [&](const std::string& s, uint32_t m, size_t ti, const std::string& thesis) {
    const CountCell* c = cellAt(s, m);
    if (!c || ti >= nt) return;
    ctx.Md("| " + s + ", " + Num(c->vpls) + " VPLs, tau " + TauName(p.taus[ti]) + ": speed-up | " +
           Fixed(c->speedup[ti], 2) + "x | " +
           (std::isfinite(c->scalar) ? Fixed(c->scalar / c->cuts[ti], 1) + "x" : "-") + " | " +
           thesis + " |");
  };
  speedRow("colourful", 6506, t002, "1.93x");
  speedRow("colourful", 6506, t02, "3.84x");
  speedRow("buddha", 6506, t002, "2.6x");
  speedRow("buddha", 6506, t02, "10.3x");
  speedRow("maze", 617, t002, "> 1 (Lightcuts faster at 600 for every tau)");
  speedRow("maze", 300, t02, "< 1 (brute force faster at 300)");
  speedRow("colourful", 617, t02, "< 1 (brute force faster at 617, every tau)");
  speedRow("buddha", 300, t02, "< 1 (brute force faster at 300 even at tau 0.2)");
  for (const std::string& s : scenes)
    for (size_t ti : {t002, t02}) {
      if (ti >= nt) continue;
      std::vector<std::pair<double, double>> simd, sc;
      for (const CountCell& c : results[s]) {
        simd.emplace_back(static_cast<double>(c.vpls), c.speedup[ti]);
        if (std::isfinite(c.scalar))
          sc.emplace_back(static_cast<double>(c.vpls), c.scalar / c.cuts[ti]);
      }
      const std::string thesis = s == "colourful" ? (ti == t002 ? "~1900 (above 1900)" : "< 1900")
                                 : s == "buddha"  ? (ti == t002 ? "~2000" : "300..600")
                                                  : "300..600";
      ctx.Md("| " + s + ", tau " + TauName(p.taus[ti]) + ": break-even VPL count | " +
             BreakEven(simd) + " | " + BreakEven(sc) + " | " + thesis + " |");
    }
  for (const std::string& s : {std::string("buddha"), std::string("colourful")}) {
    const CountCell* c = cellAt(s, 617);
    if (c && t002 < nt && t02 < nt)
      ctx.Md("| " + s + ", " + Num(c->vpls) + " VPLs: time at tau 0.02 / at tau 0.2 | " +
             Ratio(c->cuts[t002], c->cuts[t02]) + " | | " + (s == "buddha" ? "2.3x" : "1.2x") +
             " |");
  }
  {
    const CountCell* a = cellAt("maze", 3546);
    const CountCell* b = cellAt("maze", 6506);
    if (a && b)
      for (size_t ti : {t01, t02})
        if (ti < nt)
          ctx.Md("| maze, tau " + TauName(p.taus[ti]) + ": time at " + Num(b->vpls) + " / at " +
                 Num(a->vpls) + " VPLs | " + Ratio(b->cuts[ti], a->cuts[ti]) +
                 " | | almost flat (about 1x) |");
  }
  ctx.Md("");
}

// ---------------------------------------------------------------------------------------------
// §5.2.3

namespace {

struct BoundRun {
  std::vector<double> cpu, cut;
  /// Mean cut size of the plain algorithm (CutOptions::exactLeaves = 1: every cluster of the
  /// cut is one node estimate, as in the thesis), for cut sizes that compare with the thesis'.
  std::vector<double> plainCut;
};

/// Runs the frames of scene `name` with both bounds at each tau; rows into csv.
/// Returns runs[tau index][0 = sphere, 1 = box], or empty when the scene is missing.
std::vector<std::array<BoundRun, 2>> RunBoundFrames(Context& ctx, const std::string& name,
                                                    int frames, const std::vector<float>& taus,
                                                    CsvWriter& csv) {
  const Plan& p = ctx.plan;
  const Workspace::Loaded* L = ctx.workspace->Get(name);
  if (!L) return {};
  auto pre = ctx.workspace->Pre(name, p.points, p.boundsVpls);
  std::vector<std::array<BoundRun, 2>> runs(taus.size());
  std::vector<std::unique_ptr<TimedPipeline>> pipes, plain;
  for (float tau : taus)
    for (Bound b : {Bound::kSphere, Bound::kBox}) {
      pipes.push_back(std::make_unique<TimedPipeline>(*L->tracer, *pre, CutsOptions(tau, b)));
      GiOptions o = CutsOptions(tau, b);
      o.cuts.exactLeaves = 1;
      plain.push_back(std::make_unique<TimedPipeline>(*L->tracer, *pre, o));
    }
  for (int f = 0; f < frames; ++f) {
    const float t = FrameTime(L->scene, f, frames);
    const std::vector<Light> lights = PoseAt(L->scene, t);
    for (size_t i = 0; i < taus.size(); ++i)
      for (int b = 0; b < 2; ++b) {
        TimedPipeline& pipe = *pipes[2 * i + b];
        const FrameTimes ft = pipe.Update(lights);
        const StageTime c = BestCuts(pipe, ft, p.sweepRepeats - 1);
        runs[i][b].cpu.push_back(c.cpu);
        runs[i][b].cut.push_back(ft.meanCut);
        const double plainCut = plain[2 * i + b]->Update(lights).meanCut;
        runs[i][b].plainCut.push_back(plainCut);
        csv.Row({name, Num(pre->vpls.size()), Num(pre->points.size()), Num(f), Num(t, 4),
                 TauName(taus[i]), b ? "box" : "sphere", Num(c.cpu, 5), Num(c.wall, 5),
                 Num(ft.meanCut, 5), Num(plainCut, 5)});
      }
    if ((f + 1) % 25 == 0 || f + 1 == frames)
      Log("5.2.3 %s: frame %d/%d", name.c_str(), f + 1, frames);
  }
  return runs;
}

double Sum(const std::vector<double>& v) {
  return std::accumulate(v.begin(), v.end(), 0.0);
}

}  // namespace

void RunBounds(Context& ctx) {
  const Plan& p = ctx.plan;
  ctx.Md("## §5.2.3 Bounding spheres against bounding boxes (Figs 5.10-5.11)\n");
  ctx.Md("Both light trees of one pre-process (" + Num(p.points) + " points, " + Num(p.boundsVpls) +
         " VPLs requested): the sphere tree (built with the sphere metric, eq. 4.25) cut with "
         "sphere bounds, the box tree (box metric, eq. 4.24) cut with box bounds, over one period "
         "of the light animation. Times are cuts CPU times, summed over the frames for the "
         "ratio.\n");
  CsvWriter csv(ctx.Csv("bounds"), {"scene", "vpls", "points", "frame", "t_s", "tau", "bound",
                                    "cuts_cpu_ms", "cuts_wall_ms", "mean_cut", "mean_cut_plain"});
  const auto colourful = RunBoundFrames(ctx, p.boundsScene, p.boundsFrames, p.boundsTaus, csv);
  std::map<std::string, std::vector<std::array<BoundRun, 2>>> maze;
  for (const std::string& s : p.mazeScenes)
    maze[s] = RunBoundFrames(ctx, s, p.mazeFrames, {0.02f}, csv);
  csv.Close();

  if (colourful.empty()) {
    ctx.Md("- " + p.boundsScene + " skipped: " + ctx.workspace->SkipReason(p.boundsScene));
  } else {
    ctx.Md("### " + p.boundsScene + ", " + Num(p.boundsFrames) + " frames\n");
    ctx.Md(
        "| tau | mean cut sphere | mean cut box | sphere cut vs box | plain algorithm: cut sphere "
        "/ box (sphere vs box) | cuts ms sphere | cuts ms box | box time / sphere time | thesis |");
    ctx.Md("|---|---|---|---|---|---|---|---|---|");
    for (size_t i = 0; i < p.boundsTaus.size(); ++i) {
      const BoundRun& s = colourful[i][0];
      const BoundRun& b = colourful[i][1];
      const double cs = Mean(s.cut), cb = Mean(b.cut);
      const std::string thesis = std::abs(p.boundsTaus[i] - 0.02f) < 1e-6f
                                     ? "sphere cuts 5-7.5% larger, sphere 1.3x faster"
                                 : std::abs(p.boundsTaus[i] - 0.2f) < 1e-6f ? "sphere 1.26x faster"
                                                                            : "-";
      ctx.Md("| " + TauName(p.boundsTaus[i]) + " | " + Fixed(cs, 1) + " | " + Fixed(cb, 1) + " | " +
             (cb > 0 ? (cs >= cb ? "+" : "") + Fixed(100 * (cs / cb - 1), 1) + "%" : "-") + " | " +
             Fixed(Mean(s.plainCut), 1) + " / " + Fixed(Mean(b.plainCut), 1) + " (" +
             Percent(Mean(s.plainCut), Mean(b.plainCut)) + ") | " + Fixed(Mean(s.cpu), 2) + " | " +
             Fixed(Mean(b.cpu), 2) + " | " + Ratio(Sum(b.cpu), Sum(s.cpu)) + " | " + thesis + " |");
    }
    ctx.Md("");
    std::vector<std::vector<double>> rows;
    for (size_t f = 0; f < colourful[0][0].cpu.size(); ++f)
      rows.push_back({static_cast<double>(f), colourful[0][0].cpu[f], colourful[0][1].cpu[f],
                      colourful[0][0].cut[f], colourful[0][1].cut[f]});
    WriteDat(ctx.Dat("bounds_" + p.boundsScene),
             {"frame", "time, sphere", "time, box", "cut, sphere", "cut, box"}, rows);
    ctx.Figure(ctx.plotter->Plot(
                   "lines", "bounds_" + p.boundsScene,
                   {{"datafile", GpString("plots/bounds_" + p.boundsScene + ".dat")},
                    {"plottitle", GpString("Sphere vs box bounds, " + p.boundsScene + ", tau " +
                                           TauName(p.boundsTaus[0]) + " (thesis Fig 5.10)")},
                    {"xlabel", GpString("frame")},
                    {"ylabel", GpString("cuts CPU time (ms, all threads)")},
                    {"y2label", GpString("mean cut size (nodes)")},
                    {"y1cols", Columns(2, 3)},
                    {"y2cols", Columns(4, 5)}}),
               "Cuts time (solid, left axis) and mean cut size (dashed, right axis) per frame.");
  }

  std::vector<std::string> present;
  for (const std::string& s : p.mazeScenes)
    if (!maze[s].empty())
      present.push_back(s);
    else
      ctx.Md("- " + s + " skipped: " + ctx.workspace->SkipReason(s));
  if (present.empty()) return;
  ctx.Md("### " +
         [&] {
           std::string s;
           for (const std::string& x : present) s += (s.empty() ? "" : " and ") + x;
           return s;
         }() +
         ", " + Num(p.mazeFrames) + " frames, tau 0.02\n");
  ctx.Md(
      "| scene | mean cut box | mean cut sphere | plain algorithm: cut box / sphere | cuts ms box "
      "| cuts ms sphere | box time / sphere time | thesis (box cut, sphere cut, box time / sphere "
      "time) |");
  ctx.Md("|---|---|---|---|---|---|---|---|");
  for (const std::string& s : present) {
    const BoundRun& sp = maze[s][0][0];
    const BoundRun& bx = maze[s][0][1];
    const std::string thesis = s == "maze" ? "25.4, 28.7, 1.33x" : "31.2, 29, 1.59x";
    ctx.Md("| " + s + " | " + Fixed(Mean(bx.cut), 1) + " | " + Fixed(Mean(sp.cut), 1) + " | " +
           Fixed(Mean(bx.plainCut), 1) + " / " + Fixed(Mean(sp.plainCut), 1) + " | " +
           Fixed(Mean(bx.cpu), 2) + " | " + Fixed(Mean(sp.cpu), 2) + " | " +
           Ratio(Sum(bx.cpu), Sum(sp.cpu)) + " | " + thesis + " |");
  }
  if (present.size() == 2) {
    const BoundRun& b0 = maze[present[0]][0][1];
    const BoundRun& b1 = maze[present[1]][0][1];
    const BoundRun& s0 = maze[present[0]][0][0];
    const BoundRun& s1 = maze[present[1]][0][0];
    ctx.Md("\nRotating the maze changes the box cuts by " +
           Fixed(100 * (Mean(b1.cut) / Mean(b0.cut) - 1), 1) +
           "% (thesis: +25%) and the sphere cuts by " +
           Fixed(100 * (Mean(s1.cut) / Mean(s0.cut) - 1), 1) +
           "% (thesis: about 1%); with the plain algorithm by " +
           Percent(Mean(b1.plainCut), Mean(b0.plainCut)) + " and " +
           Percent(Mean(s1.plainCut), Mean(s0.plainCut)) + ".");
  }
  ctx.Md("");
  std::vector<std::string> cutHeader{"frame"}, timeHeader{"frame"};
  for (const char* b : {"box", "sphere"})
    for (const std::string& s : present) {
      cutHeader.push_back(s + ", " + b);
      timeHeader.push_back(s + ", " + b);
    }
  std::vector<std::vector<double>> cutRows, timeRows;
  for (size_t f = 0; f < maze[present[0]][0][0].cut.size(); ++f) {
    std::vector<double> c{static_cast<double>(f)}, t{static_cast<double>(f)};
    for (int b : {1, 0})
      for (const std::string& s : present) {
        c.push_back(maze[s][0][b].cut[f]);
        t.push_back(maze[s][0][b].cpu[f]);
      }
    cutRows.push_back(c);
    timeRows.push_back(t);
  }
  const int k = static_cast<int>(2 * present.size());
  WriteDat(ctx.Dat("bounds_maze_cuts"), cutHeader, cutRows);
  ctx.Figure(ctx.plotter->Plot("lines", "bounds_maze_cuts",
                               {{"datafile", GpString("plots/bounds_maze_cuts.dat")},
                                {"plottitle", GpString("Mean cut size, maze and rotated maze "
                                                       "(thesis Fig 5.11)")},
                                {"xlabel", GpString("frame")},
                                {"ylabel", GpString("mean cut size (nodes)")},
                                {"y1cols", Columns(2, 1 + k)}}),
             "Mean cut size per frame with box and sphere bounds.");
  WriteDat(ctx.Dat("bounds_maze_time"), timeHeader, timeRows);
  ctx.Figure(ctx.plotter->Plot("lines", "bounds_maze_time",
                               {{"datafile", GpString("plots/bounds_maze_time.dat")},
                                {"plottitle", GpString("Cuts time, maze and rotated maze")},
                                {"xlabel", GpString("frame")},
                                {"ylabel", GpString("cuts CPU time (ms, all threads)")},
                                {"y1cols", Columns(2, 1 + k)}}),
             "Cuts time per frame with box and sphere bounds.");
}

}  // namespace lcgi::app::exp
