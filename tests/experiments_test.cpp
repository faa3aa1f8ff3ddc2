// End-to-end test of `lcgi experiments --quick`: the reduced run of the thesis' chapter 5
// experiments writes well-formed CSV tables (headers, row counts that follow from the plan,
// finite numbers, figures that follow from each other), images of the expected size, plots when
// gnuplot is installed, and a report that covers every section and links only files that exist.
// A second run reads every pre-process from the cache.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cli_harness.h"
#include "lcgi/render/image.h"

namespace lcgi::test {
namespace {

/// A CSV table: header and rows of cells (no quoting is expected in these files).
struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  [[nodiscard]] size_t Column(const std::string& name) const {
    for (size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return i;
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
  [[nodiscard]] double Number(size_t row, const std::string& name) const {
    return std::stod(rows[row][Column(name)]);
  }
};

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.push_back("");
  return cells;
}

Table ReadCsv(const fs::path& path) {
  Table t;
  const std::vector<std::string> lines = Lines(ReadBytes(path));
  EXPECT_FALSE(lines.empty()) << path;
  if (lines.empty()) return t;
  t.header = SplitCsv(lines[0]);
  for (size_t i = 1; i < lines.size(); ++i) {
    t.rows.push_back(SplitCsv(lines[i]));
    EXPECT_EQ(t.rows.back().size(), t.header.size()) << path << " line " << i + 1;
  }
  return t;
}

/// Every cell of these columns parses as a finite number.
void ExpectNumbers(const Table& t, const std::vector<std::string>& columns, const fs::path& p) {
  for (const std::string& c : columns) {
    const size_t k = t.Column(c);
    for (size_t r = 0; r < t.rows.size(); ++r) {
      const std::string& cell = t.rows[r][k];
      size_t used = 0;
      double v = NAN;
      try {
        v = std::stod(cell, &used);
      } catch (const std::exception&) {
      }
      EXPECT_TRUE(used == cell.size() && std::isfinite(v))
          << p.filename() << " row " << r + 1 << " column " << c << ": '" << cell << "'";
    }
  }
}

bool OnPath(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::stringstream ss(path ? path : "");
  for (std::string dir; std::getline(ss, dir, ':');)
    if (!dir.empty() && ::access((dir + "/" + program).c_str(), X_OK) == 0) return true;
  return false;
}

class ExperimentsQuick : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // Per process: ctest runs every test of the suite in its own process, at the same time.
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("lcgi_experiments_quick_" + std::to_string(::getpid())));
    fs::remove_all(*dir_);
    fs::create_directories(*dir_);
    CliProcess p(*dir_, {"experiments", "--quick", "--out", (*dir_ / "results").string()}, "first");
    result_ = new CliResult(p.Wait(std::chrono::seconds(600)));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete result_;
  }
  static fs::path Out() { return *dir_ / "results"; }
  static fs::path* dir_;
  static CliResult* result_;
};
fs::path* ExperimentsQuick::dir_ = nullptr;
CliResult* ExperimentsQuick::result_ = nullptr;

TEST_F(ExperimentsQuick, RunsToTheEnd) {
  ASSERT_TRUE(result_->exited && result_->code == 0) << Describe(*result_) << "\n" << result_->err;
  EXPECT_NE(result_->err.find("[lcgi experiments"), std::string::npos) << "progress on stderr";
}

TEST_F(ExperimentsQuick, CsvTablesAreWellFormed) {
  ASSERT_TRUE(result_->exited && result_->code == 0) << result_->err;
  // Row counts follow from Plan::Quick: 2 VPL sets x 4 frames; 1 scene x 2 sets x 4 taus;
  // maze 4 frames x 2 taus x 2 bounds + (maze, maze-rotated) x 4 frames x 2 bounds; 1 scene x
  // 2 lookups x 4 taus; 4 densities; 2 VPL sets; 2 scenes x 1 set.
  const std::map<std::string, size_t> rows{{"sweep", 8},       {"vplcount", 8},  {"bounds", 32},
                                           {"differences", 8}, {"densities", 4}, {"vpldensity", 2},
                                           {"memory", 2}};
  for (const auto& [name, n] : rows) {
    const fs::path p = Out() / "csv" / (name + ".csv");
    ASSERT_TRUE(fs::exists(p)) << p;
    const Table t = ReadCsv(p);
    EXPECT_EQ(t.rows.size(), n) << p;
  }
  const Table sweep = ReadCsv(Out() / "csv" / "sweep.csv");
  ExpectNumbers(sweep, {"vpls", "points", "t_s", "vpl_update_cpu_ms", "cuts_cpu_ms", "mean_cut"},
                "sweep.csv");
  for (size_t r = 0; r < sweep.rows.size(); ++r) {
    EXPECT_GE(sweep.Number(r, "mean_cut"), 1);
    EXPECT_LE(sweep.Number(r, "mean_cut"), sweep.Number(r, "vpls"));
  }

  const Table counts = ReadCsv(Out() / "csv" / "vplcount.csv");
  ExpectNumbers(
      counts,
      {"vpls", "tau", "cuts_cpu_ms", "brute_cpu_ms", "speedup", "mean_cut", "err_mean", "err_p99"},
      "vplcount.csv");
  // §5.2.2's pose on the sweep's scene (maze in the quick plan) is the sweep's frame nearest the
  // mean cut sizes of its first and last VPL sets (the sum of relative deviations; the CSV's
  // rounding to 5 digits allows a near tie).
  {
    std::map<std::string, std::vector<size_t>> byRequested;
    for (size_t r = 0; r < sweep.rows.size(); ++r)
      byRequested[sweep.rows[r][sweep.Column("vpls_requested")]].push_back(r);
    ASSERT_EQ(byRequested.size(), 2u);
    std::vector<std::vector<size_t>> sets;
    for (const auto& [requested, rows] : byRequested) sets.push_back(rows);
    if (std::stod(byRequested.begin()->first) > std::stod(byRequested.rbegin()->first))
      std::swap(sets[0], sets[1]);
    ASSERT_EQ(sets[0].size(), sets[1].size());
    std::vector<double> score(sets[0].size(), 0);
    for (const std::vector<size_t>& rows : sets) {
      double mean = 0;
      for (size_t r : rows) mean += sweep.Number(r, "mean_cut") / static_cast<double>(rows.size());
      for (size_t f = 0; f < rows.size(); ++f)
        score[f] += std::abs(sweep.Number(rows[f], "mean_cut") / mean - 1);
    }
    const double best = *std::min_element(score.begin(), score.end());
    const std::string sweepScene = sweep.rows[0][sweep.Column("scene")];
    bool found = false;
    for (size_t r = 0; r < counts.rows.size(); ++r) {
      if (counts.rows[r][counts.Column("scene")] != sweepScene) continue;
      found = true;
      const double t = counts.Number(r, "pose_t_s");
      size_t frame = SIZE_MAX;
      for (size_t f = 0; f < sets[0].size(); ++f)
        if (std::abs(sweep.Number(sets[0][f], "t_s") - t) < 1e-3) frame = f;
      ASSERT_NE(frame, SIZE_MAX) << "pose t = " << t << " s is no frame of the sweep";
      EXPECT_LE(score[frame], best + 1e-3) << "pose t = " << t << " s";
    }
    EXPECT_TRUE(found) << "vplcount.csv has no row of " << sweepScene;
  }
  std::set<std::string> taus;
  for (size_t r = 0; r < counts.rows.size(); ++r) {
    taus.insert(counts.rows[r][counts.Column("tau")]);
    const double cuts = counts.Number(r, "cuts_cpu_ms"), brute = counts.Number(r, "brute_cpu_ms");
    if (cuts > 0) {
      EXPECT_NEAR(counts.Number(r, "speedup"), brute / cuts, 1e-3 * brute / cuts);
    }
    EXPECT_GE(counts.Number(r, "err_mean"), 0);
    EXPECT_GE(counts.Number(r, "err_p99"), 0);
    EXPECT_LE(counts.Number(r, "mean_cut"), counts.Number(r, "vpls"));
  }
  EXPECT_EQ(taus, (std::set<std::string>{"0.02", "0.05", "0.1", "0.2"}));
  // Lightcuts' guarantees, checked on what the run measured: the mean error against the brute
  // force stays below tau (each cut stops when every cluster's bound is below tau of the
  // estimate), and a larger tau never needs a larger mean cut (the same refinement order stops
  // earlier).
  std::map<std::string, std::map<double, double>> cutByTau;  // vpls -> tau -> mean cut
  for (size_t r = 0; r < counts.rows.size(); ++r) {
    const double tau = counts.Number(r, "tau");
    EXPECT_LT(counts.Number(r, "err_mean"), tau) << "vplcount.csv row " << r + 1;
    cutByTau[counts.rows[r][counts.Column("vpls")]][tau] = counts.Number(r, "mean_cut");
  }
  for (const auto& [vpls, cuts] : cutByTau) {
    double previous = INFINITY;
    for (const auto& [tau, cut] : cuts) {
      EXPECT_LE(cut, previous) << vpls << " VPLs, tau " << tau;
      previous = cut;
    }
  }

  const Table bounds = ReadCsv(Out() / "csv" / "bounds.csv");
  ExpectNumbers(bounds, {"frame", "cuts_cpu_ms", "mean_cut", "mean_cut_plain"}, "bounds.csv");
  std::map<std::string, int> perBound;
  for (const auto& row : bounds.rows) ++perBound[row[bounds.Column("bound")]];
  // The plain algorithm (no exactly summed clusters) never has a smaller cut: an exact cluster
  // is one node where the plain cut refines it into several.
  for (size_t r = 0; r < bounds.rows.size(); ++r) {
    EXPECT_GE(bounds.Number(r, "mean_cut_plain"), bounds.Number(r, "mean_cut")) << "row " << r + 1;
    EXPECT_LE(bounds.Number(r, "mean_cut_plain"), bounds.Number(r, "vpls")) << "row " << r + 1;
  }
  EXPECT_EQ(perBound["sphere"], 16);
  EXPECT_EQ(perBound["box"], 16);

  // The visibility's raw size is exact: points x ceil(VPLs / 64) words of 8 bytes.
  const Table memory = ReadCsv(Out() / "csv" / "memory.csv");
  ExpectNumbers(memory,
                {"vpls", "points", "set_fraction", "raw_bytes", "thesis_bytes",
                 "roaring_rows_bytes", "roaring_deltas_bytes"},
                "memory.csv");
  for (size_t r = 0; r < memory.rows.size(); ++r) {
    const double points = memory.Number(r, "points"), vpls = memory.Number(r, "vpls");
    EXPECT_EQ(memory.Number(r, "raw_bytes"), points * std::ceil(vpls / 64) * 8);
    EXPECT_GE(memory.Number(r, "set_fraction"), 0);
    EXPECT_LE(memory.Number(r, "set_fraction"), 1);
    EXPECT_GT(memory.Number(r, "thesis_bytes"), 0);
  }

  // Magnifications as the thesis defines them: the largest factor with no channel clipped, so
  // max_diff * m <= 255 < max_diff * (m + 1); the common one is the smallest of the four.
  const Table diff = ReadCsv(Out() / "csv" / "differences.csv");
  ExpectNumbers(
      diff,
      {"max_diff_8bit", "mean_diff_8bit", "magnification_common", "magnification_own", "rel_l1"},
      "differences.csv");
  std::map<std::string, double> minOwn;
  for (size_t r = 0; r < diff.rows.size(); ++r) {
    EXPECT_LT(diff.Number(r, "err_mean"), diff.Number(r, "tau")) << "differences.csv row " << r + 1;
    const double d = diff.Number(r, "max_diff_8bit"), own = diff.Number(r, "magnification_own");
    if (d > 0) {
      EXPECT_LE(d * own, 255);
      EXPECT_TRUE(own == 255 || d * (own + 1) > 255) << "row " << r + 1;
    }
    const std::string lookup = diff.rows[r][diff.Column("lookup")];
    minOwn[lookup] = minOwn.count(lookup) ? std::min(minOwn[lookup], own) : own;
  }
  for (size_t r = 0; r < diff.rows.size(); ++r)
    EXPECT_EQ(diff.Number(r, "magnification_common"), minOwn[diff.rows[r][diff.Column("lookup")]]);
}

TEST_F(ExperimentsQuick, ImagesAndPlotsExist) {
  ASSERT_TRUE(result_->exited && result_->code == 0) << result_->err;
  // Quick images are 96 x 54; strips put four side by side with 4-pixel gaps.
  const Image strip = ReadImage((Out() / "images" / "strip_maze_nearest_diff_common.png").string());
  EXPECT_EQ(strip.width, 4 * 96 + 3 * 4);
  EXPECT_EQ(strip.height, 54);
  const Image ref = ReadImage((Out() / "images" / "maze_nearest_reference.png").string());
  EXPECT_EQ(ref.width, 96);
  double sum = 0;
  for (const Rgb& p : ref.pixels) sum += p.r + p.g + p.b;
  EXPECT_GT(sum, 0) << "the reference indirect light is not black";
  for (const char* name : {"strip_densities_full.png", "strip_vpldensity_full.png",
                           "strip_maze_interpolated_renders.png"})
    EXPECT_TRUE(fs::exists(Out() / "images" / name)) << name;
  if (!OnPath("gnuplot")) GTEST_SKIP() << "gnuplot is not installed";
  for (const char* name :
       {"sweep", "sweep_stages", "vplcount_maze", "speedup", "bounds_maze", "bounds_maze_cuts"}) {
    const fs::path png = Out() / "plots" / (std::string(name) + ".png");
    ASSERT_TRUE(fs::exists(png)) << png;
    const Image plot = ReadImage(png.string());
    EXPECT_GT(plot.width, 100) << name;
    EXPECT_TRUE(fs::exists(Out() / "plots" / (std::string(name) + ".gp"))) << name;
  }
}

TEST_F(ExperimentsQuick, ReportCoversEverySectionAndLinksExistingFiles) {
  ASSERT_TRUE(result_->exited && result_->code == 0) << result_->err;
  const std::string report = ReadBytes(Out() / "results.md");
  for (const char* heading : {"## §5.1", "## §5.2.1", "## §5.2.2", "## §5.2.3", "## §5.3",
                              "## §5.4", "## §5.5", "## Memory", "## Files"})
    EXPECT_NE(report.find(heading), std::string::npos) << heading;
  for (const char* text : {"- Command: `lcgi experiments --out", "--quick", "took ", "thesis"})
    EXPECT_NE(report.find(text), std::string::npos) << text;
  EXPECT_EQ(report.find("Warning"), std::string::npos);
  EXPECT_EQ(report.find("in progress"), std::string::npos);
  const std::regex link(R"(\]\(([^)]+)\))");
  int links = 0;
  for (auto it = std::sregex_iterator(report.begin(), report.end(), link);
       it != std::sregex_iterator(); ++it, ++links)
    EXPECT_TRUE(fs::exists(Out() / (*it)[1].str())) << (*it)[1].str();
  EXPECT_GE(links, 10);
}

TEST_F(ExperimentsQuick, SecondRunReadsTheCacheAndWorksWithoutPlots) {
  ASSERT_TRUE(result_->exited && result_->code == 0) << result_->err;
  // A fresh folder with the first run's cache only.
  const fs::path again = *dir_ / "again";
  fs::remove_all(again);
  fs::create_directories(again);
  fs::copy(Out() / "cache", again / "cache", fs::copy_options::recursive);
  const CliResult r = RunCli(*dir_, {"experiments", "--quick", "--sections", "5.2.2", "--out",
                                     again.string(), "--scripts", (*dir_ / "none").string()});
  ASSERT_TRUE(r.exited && r.code == 0) << Describe(r) << "\n" << r.err;
  EXPECT_EQ(r.err.find("pre-process maze"), std::string::npos) << r.err;
  const std::string report = ReadBytes(again / "results.md");
  EXPECT_NE(report.find("0 built"), std::string::npos);
  EXPECT_NE(report.find("plot scripts not found"), std::string::npos);
  EXPECT_NE(report.find("## §5.2.2"), std::string::npos);
  EXPECT_EQ(report.find("## §5.3"), std::string::npos);
  EXPECT_EQ(ReadCsv(again / "csv" / "vplcount.csv").rows.size(), 8u);
  EXPECT_FALSE(fs::exists(again / "plots" / "vplcount_maze.png"));
}

TEST(Experiments, UnknownSectionIsOneLine) {
  const fs::path dir = ScratchFolder();
  const CliResult r =
      RunCli(dir, {"experiments", "--out", (dir / "r").string(), "--sections", "5.9"});
  ASSERT_TRUE(r.exited);
  EXPECT_NE(r.code, 0);
  EXPECT_EQ(Lines(r.err).size(), 1u) << r.err;
  EXPECT_NE(r.err.find("--sections: '5.9'"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "r"));
}

}  // namespace
}  // namespace lcgi::test
