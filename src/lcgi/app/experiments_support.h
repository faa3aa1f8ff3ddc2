// What `lcgi experiments` (experiments.cpp) is built from: the output folder with its cached
// pre-processes, CSV tables, gnuplot plots, timed runs of the per-frame stage and image helpers
// for the difference images of the thesis' chapter 5.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "lcgi/precompute/cache.h"
#include "lcgi/precompute/cachedprecompute.h"
#include "lcgi/precompute/precompute.h"
#include "lcgi/render/image.h"
#include "lcgi/rt/raytracer.h"
#include "lcgi/runtime/gipipeline.h"
#include "lcgi/scene/scene.h"

namespace lcgi::app::exp {

namespace fs = std::filesystem;

/// Wall-clock and process CPU time (all threads) of a stretch of code.
class Stopwatch {
 public:
  Stopwatch() { Restart(); }
  void Restart();
  /// Wall-clock ms since the start.
  [[nodiscard]] double WallMs() const;
  /// Process CPU ms since the start, summed over all threads.
  [[nodiscard]] double CpuMs() const;

 private:
  std::chrono::steady_clock::time_point wall_;
  double cpu_ = 0;
};

/// Process CPU seconds so far (CLOCK_PROCESS_CPUTIME_ID), all threads.
[[nodiscard]] double ProcessCpuSeconds();

/// One stage's time, ms. cpu is process CPU time summed over the threads (robust on a shared
/// machine: other processes' load does not count); wall is elapsed time.
struct StageTime {
  double wall = 0;
  double cpu = 0;
};

/// One frame of the per-frame stage, timed stage by stage.
struct FrameTimes {
  StageTime vpl;   ///< VPL intensity update (shadow rays + Voronoi cells)
  StageTime tree;  ///< light tree refresh
  StageTime cuts;  ///< Lightcuts (or brute force) over the point set
  double meanCut = 0;
};

/// GiPipeline with its stages' times as FrameTimes and the cuts re-runnable on the same frame
/// for best-of-N timings: the experiments time what the product runs.
class TimedPipeline {
 public:
  /// tracer and pre must outlive the pipeline. options.method kAuto is not accepted.
  TimedPipeline(const RayTracer& tracer, const Precomputed& pre, const GiOptions& options);

  /// VPL update, tree refresh and cuts for these lights.
  FrameTimes Update(std::span<const Light> lights);
  /// Runs the cuts (or the brute force) again on the last Update's lighting, `repeat` times;
  /// returns the run with the least CPU time.
  StageTime RerunCuts(int repeat);

  /// The last result, W/m^2, RGB, indexed like Precomputed::points.
  [[nodiscard]] const std::vector<Rgb>& irradiance() const { return pipeline_.irradiance(); }
  [[nodiscard]] double meanCut() const { return meanCut_; }
  /// The VPLs in the leaf order of the tree in use, and their last intensities (W/sr, RGB).
  [[nodiscard]] std::span<const Vpl> vpls() const { return pipeline_.vpls(); }
  [[nodiscard]] std::span<const Rgb> intensity() const { return pipeline_.vplIntensity(); }
  [[nodiscard]] bool bruteForce() const { return pipeline_.usesBruteForce(); }

 private:
  GiPipeline pipeline_;
  double meanCut_ = 0;
};

/// Mean and 99th percentile of the per-point relative luminance error of e against ref, over
/// the points whose reference is above 1e-3 of the mean reference (as `bench gi`).
struct RelativeErrors {
  double mean = 0, p99 = 0;
};
[[nodiscard]] RelativeErrors RelativeError(std::span<const Rgb> e, std::span<const Rgb> ref);

/// A CSV table written as rows come (header first); the file is complete after Close() (it is
/// written to a temporary name and renamed).
class CsvWriter {
 public:
  CsvWriter(const fs::path& path, std::vector<std::string> header);
  ~CsvWriter();
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;

  /// One row of cells, as many as the header (else Error).
  void Row(const std::vector<std::string>& cells);
  /// Renames the temporary file to the path. Called by the destructor when not called.
  void Close();
  [[nodiscard]] size_t rows() const { return rows_; }
  [[nodiscard]] const fs::path& path() const { return path_; }

 private:
  fs::path path_, tmp_;
  size_t columns_ = 0, rows_ = 0;
  std::string text_;
  bool closed_ = false;
};

/// A number as a CSV or table cell: %.*g with `digits` significant digits (fixed for integers).
[[nodiscard]] std::string Num(double v, int digits = 6);
/// A number with `decimals` digits after the point.
[[nodiscard]] std::string Fixed(double v, int decimals);

/// Writes text to path via a temporary file and a rename.
void WriteTextFile(const fs::path& path, const std::string& text);

/// Runs gnuplot on a copy of a plot script from the scripts folder.
class Plotter {
 public:
  /// scripts: the folder holding the *.gp templates (bench/experiments); gnuplot is looked up
  /// on PATH. out: the output folder (the scripts run with it as working directory).
  Plotter(fs::path scripts, fs::path out);

  /// Writes out/plots/<name>.gp (the variables, one `name = value` line each, then the
  /// template <script>.gp) and runs gnuplot on it from out; the script writes
  /// plots/<name>.png. Returns the PNG's path relative to out, or "" when no plot was made
  /// (the reason is added to notes()).
  std::string Plot(const std::string& script, const std::string& name,
                   const std::vector<std::pair<std::string, std::string>>& variables);

  [[nodiscard]] bool available() const { return !gnuplot_.empty() && scriptsFound_; }
  /// "gnuplot 5.4 patchlevel 4" or why there are no plots.
  [[nodiscard]] const std::string& description() const { return description_; }
  [[nodiscard]] const std::vector<std::string>& notes() const { return notes_; }

 private:
  fs::path scripts_, out_;
  std::string gnuplot_, description_;
  bool scriptsFound_ = false;
  std::vector<std::string> notes_;
};

/// A gnuplot string literal: 'text' with quotes doubled.
[[nodiscard]] std::string GpString(const std::string& text);

/// Runs argv (argv[0] looked up on PATH) in folder cwd with stdout and stderr appended to log
/// and stdin from /dev/null; returns the exit status (-1 when it could not run or was killed).
int RunProgram(const std::vector<std::string>& argv, const fs::path& cwd, const fs::path& log);

/// The full path of program on PATH, or "" when there is none.
[[nodiscard]] std::string FindOnPath(const std::string& program);

/// Loaded scenes, their ray tracers and cached pre-processes.
class Workspace {
 public:
  /// cacheDir: where the pre-processes are kept (created when missing).
  Workspace(fs::path cacheDir, std::string meshDir, bool verbose);

  /// The scene and its tracer, loaded once; nullptr when the scene cannot be loaded (the
  /// reason, e.g. a missing mesh, is in SkipReason).
  struct Loaded {
    Scene scene;
    std::unique_ptr<RayTracer> tracer;
  };
  const Loaded* Get(const std::string& name);
  [[nodiscard]] std::string SkipReason(const std::string& name) const;

  /// The pre-process of scene `name` with these counts (seed 1): read from the cache folder
  /// when it holds a valid file, else built and saved there. The caller owns the result.
  [[nodiscard]] std::unique_ptr<Precomputed> Pre(const std::string& name, uint32_t points,
                                                 uint32_t vpls);
  /// The cache file of these counts.
  [[nodiscard]] fs::path CachePath(const std::string& name, uint32_t points, uint32_t vpls) const;

  /// CPU seconds spent building pre-processes (not reading them), for the report.
  [[nodiscard]] double buildSeconds() const { return buildCpuSeconds_; }
  [[nodiscard]] int built() const { return built_; }
  [[nodiscard]] int read() const { return read_; }

 private:
  fs::path cacheDir_;
  std::string meshDir_;
  bool verbose_ = true;
  std::map<std::string, std::unique_ptr<Loaded>> scenes_;
  std::map<std::string, std::string> skipped_;
  double buildCpuSeconds_ = 0;
  int built_ = 0, read_ = 0;
};

/// Progress and messages on stderr: "[lcgi experiments 12.3 s] <text>".
void Log(const char* format, ...) __attribute__((format(printf, 1, 2)));

// ---- images ----

/// The factor that maps the 99th percentile luminance of image to 0.8 (1 for a black image):
/// one exposure for all the renders of a scene, so they compare.
[[nodiscard]] float AutoScale(const Image& image);

/// The display value of a linear value times scale: sRGB-encoded and rounded to 8 bits, as a
/// PNG holds it (0..1 in steps of 1/255).
[[nodiscard]] float Display(float linear, float scale);

/// Difference image in display values, as the thesis makes them (§5.3): per channel
/// |display(a) - display(b)| times magnification, clamped to 1. The result holds linear values
/// whose PNG encoding is that display value (write it with exposure 0).
[[nodiscard]] Image DifferenceImage(const Image& a, const Image& b, float scale,
                                    float magnification);
/// The largest display difference of any channel of any pixel (0..1).
[[nodiscard]] float MaxDisplayDifference(const Image& a, const Image& b, float scale);
/// The mean display difference (0..1) over pixels and channels.
[[nodiscard]] double MeanDisplayDifference(const Image& a, const Image& b, float scale);

/// The image scaled by `scale` (linear), for writing renders with a common exposure.
[[nodiscard]] Image Scaled(const Image& image, float scale);
/// Images side by side (all of the first one's height; narrower ones padded black), with a
/// gap of `gap` black pixels.
[[nodiscard]] Image Montage(std::span<const Image> images, int gap = 4);

}  // namespace lcgi::app::exp
