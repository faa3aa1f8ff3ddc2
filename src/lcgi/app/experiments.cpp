// `lcgi experiments --out results/ [--quick]`: runs the experiments of the thesis' chapter 5 on
// its scenes (colourful, maze, maze-rotated, buddha; a scene whose mesh is missing is skipped
// with a note) and writes CSV tables (csv/), gnuplot plots (plots/: the script, its data and
// the PNG), images (images/) and a markdown report (results.md) with the thesis' figures beside
// ours. Pre-processes are cached under cache/, so a second run only redoes the per-frame work.
//
// The sections (experiments_sections.h): §5.2.1 light-position sweep, §5.2.2 time vs VPL count
// against the brute force, §5.2.3 sphere vs box bounds, §5.3 difference images, §5.4-5.5 point
// and VPL densities, and the visibility's memory with the thesis' compression and CRoaring.

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <functional>
#include <memory>
#include <set>
#include <sstream>
#include <string>

#include "lcgi/app/command.h"
#include "lcgi/app/experiments_sections.h"
#include "lcgi/app/validators.h"
#include "lcgi/util/error.h"
#include "lcgi/util/threads.h"

#ifndef LCGI_SOURCE_DIR
#define LCGI_SOURCE_DIR "."
#endif

namespace lcgi::app {
namespace {

using namespace exp;

struct ExperimentArgs {
  std::string out;     ///< --out: the output folder
  bool quick = false;  ///< --quick: the reduced run of the test suite
  std::string sections = "5.2.1,5.2.2,5.2.3,5.3,5.4,memory";  ///< --sections
  uint32_t maxVpls = 0;  ///< --max-vpls: drop larger VPL sets (a medium run); 0 = all
  std::string meshDir;   ///< --mesh-dir
  std::string scripts = std::string(LCGI_SOURCE_DIR) + "/bench/experiments";  ///< --scripts
};

/// The first "model name" of /proc/cpuinfo, or "unknown CPU".
std::string CpuModel() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("model name", 0) == 0) {
      const size_t colon = line.find(':');
      if (colon != std::string::npos) return line.substr(colon + 2);
    }
  return "unknown CPU";
}

/// The 1-, 5- and 15-minute load averages of /proc/loadavg.
std::string LoadAverage() {
  std::ifstream in("/proc/loadavg");
  std::string a, b, c;
  in >> a >> b >> c;
  return a.empty() ? "unknown" : a + " " + b + " " + c;
}

std::string UtcNow() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  ::gmtime_r(&t, &tm);
  char buf[64];
  std::strftime(buf, sizeof(buf), "%Y-%m-%d %H:%M UTC", &tm);
  return buf;
}

std::string Duration(double seconds) {
  char buf[64];
  if (seconds < 120)
    std::snprintf(buf, sizeof(buf), "%.1f s", seconds);
  else if (seconds < 7200)
    std::snprintf(buf, sizeof(buf), "%.1f min", seconds / 60);
  else
    std::snprintf(buf, sizeof(buf), "%.2f h", seconds / 3600);
  return buf;
}

int Run(const ExperimentArgs& args, const std::string& commandLine) {
  Plan plan = args.quick ? Plan::Quick() : Plan{};
  plan.LimitVpls(args.maxVpls);
  std::set<std::string> wanted;
  {
    const std::set<std::string> known{"5.2.1", "5.2.2", "5.2.3", "5.3", "5.4", "memory"};
    for (const std::string& s : SplitList(args.sections, "--sections")) {
      if (!known.count(s))
        throw Error("--sections: '" + s + "' is not one of 5.2.1, 5.2.2, 5.2.3, 5.3, 5.4, memory");
      wanted.insert(s);
    }
  }
  const fs::path out = args.out;
  for (const char* sub : {"csv", "plots", "images", "cache"}) {
    std::error_code ec;
    fs::create_directories(out / sub, ec);
    if (ec) throw Error(args.out + ": cannot create the folder " + sub + ": " + ec.message());
  }
  const auto start = std::chrono::steady_clock::now();
  const double cpuStart = ProcessCpuSeconds();
  const std::string startedAt = UtcNow(), loadStart = LoadAverage();

  Workspace workspace(out / "cache", args.meshDir, true);
  Plotter plotter(args.scripts, out);
  Context ctx;
  ctx.plan = plan;
  ctx.out = out;
  ctx.workspace = &workspace;
  ctx.plotter = &plotter;
  ctx.threads = WorkerThreads();
  Log("writing to %s (%s run, %d threads); %s", out.c_str(), plan.quick ? "quick" : "full",
      ctx.threads, plotter.description().c_str());

  // §5.1: the scenes (loaded once, kept for all sections).
  std::vector<std::string> scenes;
  auto add = [&](const std::string& s) {
    if (std::find(scenes.begin(), scenes.end(), s) == scenes.end()) scenes.push_back(s);
  };
  add(plan.sweepScene);
  for (const auto& s : plan.countScenes) add(s);
  add(plan.boundsScene);
  for (const auto& s : plan.mazeScenes) add(s);
  for (const auto& s : plan.diffScenes) add(s);
  add(plan.densityScene);
  add(plan.vplDensityScene);
  for (const auto& s : plan.memoryScenes) add(s);
  std::string scenesMd = "## §5.1 Scenes\n\n| scene | triangles | status |\n|---|---|---|\n";
  for (const std::string& s : scenes) {
    const Workspace::Loaded* L = workspace.Get(s);
    scenesMd += "| " + s + " | " + (L ? Num(L->scene.triangles.size()) : "-") + " | " +
                (L ? "used" : "skipped: " + workspace.SkipReason(s)) + " |\n";
    if (!L) ctx.warnings.push_back("scene " + s + " skipped: " + workspace.SkipReason(s));
  }

  const std::string mode = plan.quick     ? "quick (the reduced run of the test suite)"
                           : args.maxVpls ? "medium (VPL sets up to " + Num(args.maxVpls) + ")"
                                          : "full";
  auto header = [&](bool done) {
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::string h = "# Experiments of the thesis' chapter 5\n\n";
    if (!done) h += "**Run in progress: this report is partial.**\n\n";
    h += "Written by `lcgi experiments` (src/lcgi/app/experiments.cpp).\n\n";
    h += "- Command: `" + commandLine + "`\n";
    h += "- Mode: " + mode + "\n";
    h += "- Started " + startedAt + "; " + (done ? "took " : "running for ") + Duration(wall) +
         " wall-clock, " + Duration(ProcessCpuSeconds() - cpuStart) + " CPU\n";
    h += "- Machine: " + CpuModel() + ", " + Num(ctx.threads) +
         " worker threads; load average (1, 5, 15 min) " + loadStart + " at the start" +
         (done ? ", " + LoadAverage() + " at the end" : std::string()) + "\n";
    h += "- Pre-processes: " + Num(workspace.built()) + " built (" +
         Duration(workspace.buildSeconds()) + " CPU), " + Num(workspace.read()) +
         " read from cache/\n";
    h += "- Plots: " + plotter.description() + "\n";
    h += "- Timing: every time is process CPU time summed over the worker threads (best of "
         "several runs where stated), so that other processes on a shared machine do not "
         "inflate it; the CSVs also hold wall-clock times.\n";
    for (const std::string& w : ctx.warnings) h += "- **Warning:** " + w + "\n";
    for (const std::string& n : plotter.notes()) h += "- Plot note: " + n + "\n";
    return h + "\n" + scenesMd + "\n";
  };
  auto writeReport = [&](bool done) {
    WriteTextFile(out / "results.md", header(done) + ctx.report);
  };

  const std::vector<std::pair<std::string, std::function<void(Context&)>>> sections{
      {"5.2.1", RunSweep},     {"5.2.2", RunVplCounts}, {"5.2.3", RunBounds},
      {"5.3", RunDifferences}, {"5.4", RunDensities},   {"memory", RunMemory}};
  bool failed = false;
  for (const auto& [id, run] : sections) {
    if (!wanted.count(id)) continue;
    Log("section %s", id.c_str());
    try {
      run(ctx);
    } catch (const Error& e) {
      ctx.warnings.push_back("section " + id + " stopped: " + e.what());
      ctx.Md("\n**Section " + id + " stopped: " + e.what() + "**\n");
      Log("section %s stopped: %s", id.c_str(), e.what());
      failed = true;
    }
    writeReport(false);
  }

  // The files, for the reader and the test suite.
  ctx.Md("## Files\n");
  std::vector<fs::path> csvs;
  for (const auto& e : fs::directory_iterator(out / "csv"))
    if (e.path().extension() == ".csv") csvs.push_back(e.path());
  std::sort(csvs.begin(), csvs.end());
  for (const fs::path& c : csvs) {
    std::ifstream in(c);
    size_t lines = 0;
    for (std::string line; std::getline(in, line);) ++lines;
    ctx.Md("- `csv/" + c.filename().string() + "`: " + Num(lines ? lines - 1 : 0) + " rows");
  }
  ctx.Md(
      "- `plots/`: gnuplot scripts (`*.gp`), their data (`*.dat`) and plots (`*.png`); "
      "re-plot with `cd " +
      out.string() + " && gnuplot plots/<name>.gp`");
  ctx.Md("- `images/`: renders and difference images; `cache/`: the pre-processes");
  writeReport(true);
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  Log("done in %s: %s", Duration(wall).c_str(), (out / "results.md").c_str());
  return failed ? 1 : 0;
}

const Registrar kRegistrar{
    {"experiments", "run the thesis' chapter 5 experiments: CSVs, plots, images and a report",
     [](CLI::App& app) -> std::function<int()> {
       auto args = std::make_shared<ExperimentArgs>();
       app.add_option("--out", args->out,
                      "output folder (created): csv/, plots/, images/, "
                      "cache/ and results.md")
           ->required();
       app.add_flag("--quick", args->quick,
                    "reduced run: the maze scenes, tiny counts, a few frames, small images");
       app.add_option("--sections", args->sections,
                      "comma-separated sections to run: 5.2.1, 5.2.2, 5.2.3, 5.3, 5.4 (with 5.5), "
                      "memory")
           ->capture_default_str();
       app.add_option("--max-vpls", args->maxVpls,
                      "leave out VPL sets larger than this (a medium run); 0 = all")
           ->capture_default_str();
       app.add_option("--mesh-dir", args->meshDir,
                      "folder with the Stanford meshes (or $LCGI_MESH_DIR)");
       app.add_option("--scripts", args->scripts, "folder of the gnuplot scripts")
           ->capture_default_str();
       return [args] {
         std::string cmd = "lcgi experiments --out " + args->out;
         if (args->quick) cmd += " --quick";
         if (args->sections != ExperimentArgs{}.sections) cmd += " --sections " + args->sections;
         if (args->maxVpls) cmd += " --max-vpls " + std::to_string(args->maxVpls);
         if (!args->meshDir.empty()) cmd += " --mesh-dir " + args->meshDir;
         return Run(*args, cmd);
       };
     }}};

}  // namespace

namespace exp {

Plan Plan::Quick() {
  Plan p;
  p.quick = true;
  p.points = 1500;
  p.repeats = 1;
  p.sweepScene = "maze";
  p.sweepVpls = {150, 400};
  p.sweepFrames = 4;
  p.sweepRepeats = 1;
  p.countScenes = {"maze"};
  p.vplCounts = {150, 400};
  p.poseVpls = 400;
  p.poseFrames = 4;
  p.boundsScene = "maze";
  p.boundsVpls = 400;
  p.boundsFrames = 4;
  p.mazeFrames = 4;
  p.diffScenes = {"maze"};
  p.diffVpls = 400;
  p.width = 96;
  p.height = 54;
  p.densityScene = "maze";
  p.densityPoints = {300, 600, 1000, 1500};
  p.densityVpls = 150;
  p.vplDensityScene = "maze";
  p.vplDensityVpls = {150, 400};
  p.memoryScenes = {"maze", "maze-rotated"};
  p.memoryVpls = {400};
  return p;
}

void Plan::LimitVpls(uint32_t maxVpls) {
  if (!maxVpls) return;
  auto limit = [&](std::vector<uint32_t>& v) {
    std::vector<uint32_t> kept;
    for (uint32_t m : v)
      if (m <= maxVpls) kept.push_back(m);
    if (kept.empty() && !v.empty()) kept.push_back(*std::min_element(v.begin(), v.end()));
    v = kept;
  };
  limit(vplCounts);
  limit(memoryVpls);
  limit(sweepVpls);
  limit(vplDensityVpls);
  poseVpls = std::min(poseVpls, maxVpls);
  boundsVpls = std::min(boundsVpls, maxVpls);
  diffVpls = std::min(diffVpls, maxVpls);
  densityVpls = std::min(densityVpls, maxVpls);
}

void Context::Figure(const std::string& png, const std::string& caption) {
  if (png.empty()) {
    Md("*(" + caption + " Not drawn: see the plot notes at the top.)*\n");
    return;
  }
  Md("![" + caption + "](" + png + ")\n\n" + caption + "\n");
}

std::string Context::Picture(const std::string& name, const Image& image) {
  const std::string rel = "images/" + name + ".png";
  WriteImage((out / rel).string(), image);
  return rel;
}

}  // namespace exp
}  // namespace lcgi::app
