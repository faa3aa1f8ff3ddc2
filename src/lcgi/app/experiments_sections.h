// The experiments of the thesis' chapter 5, one function per section, run by `lcgi experiments`
// (experiments.cpp): each writes its CSV tables, plots and images under the output folder and
// appends its part of the markdown report, with the thesis' figures beside ours.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "lcgi/app/experiments_support.h"

namespace lcgi::app::exp {

/// The sizes of a run: the thesis' own (full) or a reduced one (--quick) for the test suite.
struct Plan {
  bool quick = false;
  uint32_t points = 20000;  ///< point set size of every timing experiment (thesis: ~20k)
  std::vector<float> taus{0.02f, 0.05f, 0.1f, 0.2f};  ///< §5.2.2, §5.3 error thresholds
  int repeats = 3;  ///< fixed-pose timings: best CPU time of this many runs

  // §5.2.1 light-position sweep (Fig 5.3).
  std::string sweepScene = "colourful";
  std::vector<uint32_t> sweepVpls{617, 6506};
  int sweepFrames = 100;  ///< frames over one period of the light's animation
  int sweepRepeats = 2;   ///< cuts per frame: best of

  // §5.2.2 time vs VPL count (Figs 5.6-5.9).
  std::vector<std::string> countScenes{"colourful", "maze", "buddha"};
  std::vector<uint32_t> vplCounts{300, 617, 1900, 3546, 6506, 13000, 26000, 65000};
  uint32_t poseVpls = 1900;          ///< VPL set of the sweep that picks the average pose
  int poseFrames = 40;               ///< frames of that sweep
  uint32_t scalarMaxVpls = 1000000;  ///< time the scalar brute force up to this many VPLs

  // §5.2.3 sphere vs box (Figs 5.10-5.11).
  std::string boundsScene = "colourful";
  uint32_t boundsVpls = 1900;
  int boundsFrames = 50;
  std::vector<float> boundsTaus{0.02f, 0.2f};
  std::vector<std::string> mazeScenes{"maze", "maze-rotated"};
  int mazeFrames = 160;

  // §5.3 difference images (Figs 5.12-5.18).
  std::vector<std::string> diffScenes{"buddha", "maze", "colourful"};
  uint32_t diffVpls = 6506;
  int width = 400, height = 225;  ///< image size, pixels

  // §5.4-5.5 densities (Figs 5.19-5.21).
  std::string densityScene = "buddha";
  std::vector<uint32_t> densityPoints{2300, 4200, 8600, 18000};
  uint32_t densityVpls = 2368;
  std::string vplDensityScene = "colourful";
  std::vector<uint32_t> vplDensityVpls{617, 6506};

  // Memory: visibility compression, for every scene and these VPL counts.
  std::vector<std::string> memoryScenes{"colourful", "maze", "maze-rotated", "buddha"};
  std::vector<uint32_t> memoryVpls{1900, 6506, 65000};

  /// The reduced run of the test suite: the maze and the rotated maze, tiny counts, a few
  /// frames, small images.
  [[nodiscard]] static Plan Quick();
  /// Drops VPL counts above maxVpls (0 = keep all), for a medium run.
  void LimitVpls(uint32_t maxVpls);
};

/// What the sections share.
struct Context {
  Plan plan;
  fs::path out;  ///< output folder: csv/, plots/, images/, cache/, results.md
  Workspace* workspace = nullptr;
  Plotter* plotter = nullptr;
  int threads = 1;
  std::string report;                 ///< the markdown report so far
  std::vector<std::string> warnings;  ///< shown at the top of the report
  /// §5.2.2's fixed light pose per scene (animation time, s), chosen from a sweep.
  std::map<std::string, float> averagePose;

  /// Appends a line (or several) to the report.
  void Md(const std::string& text) { report += text + "\n"; }
  /// The CSV path csv/<name>.csv.
  [[nodiscard]] fs::path Csv(const std::string& name) const {
    return out / "csv" / (name + ".csv");
  }
  /// The path of plot data plots/<name>.dat.
  [[nodiscard]] fs::path Dat(const std::string& name) const {
    return out / "plots" / (name + ".dat");
  }
  /// Adds a plot (if drawn) to the report with a caption.
  void Figure(const std::string& png, const std::string& caption);
  /// Writes an image under images/ (PNG, exposure 0) and returns its path relative to out.
  std::string Picture(const std::string& name, const Image& image);
};

/// The lights of scene at animation time t (its static lights when it has no animation).
[[nodiscard]] std::vector<Light> PoseAt(const Scene& scene, float t);
/// Frame f of n over one period of the scene's animation, s.
[[nodiscard]] float FrameTime(const Scene& scene, int f, int n);
/// GiOptions of Lightcuts with this bound and tau, or of the brute force.
[[nodiscard]] GiOptions CutsOptions(float tau, Bound bound);
[[nodiscard]] GiOptions BruteOptions();
/// "0.02" for a tau.
[[nodiscard]] std::string TauName(float tau);

/// The animation time of scene whose Lightcuts time (sphere, tau 0.02, plan.poseVpls VPLs) is
/// nearest the mean over a sweep of plan.poseFrames frames (the thesis' "average" pose).
float AveragePose(Context& ctx, const std::string& scene);

void RunSweep(Context& ctx);        ///< §5.2.1
void RunVplCounts(Context& ctx);    ///< §5.2.2
void RunBounds(Context& ctx);       ///< §5.2.3
void RunDifferences(Context& ctx);  ///< §5.3
void RunDensities(Context& ctx);    ///< §5.4 and §5.5
void RunMemory(Context& ctx);       ///< visibility memory

}  // namespace lcgi::app::exp
