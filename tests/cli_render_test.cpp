// End-to-end tests of `lcgi render` and `lcgi bench rays`: the built command (LCGI_BINARY) is
// run through the shell; its exit code, stdout, stderr and files are checked.
#include <gtest/gtest.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "lcgi/render/image.h"
#include "lcgi/render/renderer.h"
#include "lcgi/rt/raytracer.h"
#include "lcgi/runtime/lanes.h"
#include "lcgi/runtime/lightcuts.h"
#include "lcgi/scene/sceneloader.h"
#include "scratch.h"

namespace lcgi {
namespace {

namespace fs = std::filesystem;

struct Result {
  int code = -1;
  std::string out, err;
};

std::string ReadText(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Runs `lcgi <args>` in dir, capturing its output.
Result Lcgi(const fs::path& dir, const std::string& args) {
  const std::string cmd = "cd '" + dir.string() + "' && '" LCGI_BINARY "' " + args +
                          " > stdout.txt 2> stderr.txt < /dev/null";
  const int status = std::system(cmd.c_str());
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128;
  r.out = ReadText(dir / "stdout.txt");
  r.err = ReadText(dir / "stderr.txt");
  return r;
}

int Lines(const std::string& text) {
  int n = 0;
  for (char c : text) n += c == '\n';
  return n;
}

TEST(CliRender, RendersCornellToPng) {
  const fs::path dir = test::ScratchFolder();
  const Result r = Lcgi(dir, "render cornell -o x.png");
  ASSERT_EQ(r.code, 0) << r.err;
  const Image image = ReadImage((dir / "x.png").string());
  EXPECT_EQ(image.width, 1280);
  EXPECT_EQ(image.height, 720);
  int lit = 0;
  for (const Rgb& p : image.pixels) lit += p.Max() > 0;
  EXPECT_GT(lit, image.width * image.height / 4);
  EXPECT_NE(r.out.find("x.png"), std::string::npos) << r.out;
}

TEST(CliRender, ExrHoldsTheRenderersLinearRadiance) {
  // The command's --float EXR is the library's render of the same scene, bit for bit.
  const fs::path dir = test::ScratchFolder();
  const Result r = Lcgi(dir, "render cornell -o x.exr --float --width 40 --height 30 --spp 2");
  ASSERT_EQ(r.code, 0) << r.err;
  const Image got = ReadImage((dir / "x.exr").string());
  const Scene scene = LoadScene("cornell");
  const RayTracer tracer(scene);
  const Renderer renderer(tracer);
  RenderOptions o;
  o.width = 40;
  o.height = 30;
  o.spp = 2;
  const Image want = renderer.Render(scene.camera, scene.lights, o);
  EXPECT_EQ(got.pixels, want.pixels);
}

TEST(CliRender, BadOptionsFailWithOneLineAndKeepTheOutput) {
  const fs::path dir = test::ScratchFolder();
  const std::vector<std::string> cases = {
      "render no-such-scene -o x.png",
      "render cornell -o x.png --width 0",
      "render cornell -o x.png --height 16385",
      "render cornell -o x.png --spp 0",
      "render cornell -o x.png --light-pos 1,2",
      "render cornell -o x.png --fov 500",
      "render cornell -o x.png --width abc",
      "render cornell -o x.png --direct-only --indirect-only",
      "render cornell -o x.png --exposure 1000",
      "render cornell -o x.jpg",
      "render cornell -o missing/x.png",
      "render cornell",
      "render cornell -o x.png --compare none.exr",
      "render cornell -o x.png --gi --clamp -1",
      "render cornell -o x.png --gi --clamp 1e40",
      "render cornell -o x.png --gi --clamp sometimes",
  };
  for (const std::string& args : cases) {
    {
      std::ofstream(dir / "x.png") << "old";
      std::ofstream(dir / "x.jpg") << "old";
    }
    const Result r = Lcgi(dir, args);
    EXPECT_NE(r.code, 0) << args;
    EXPECT_EQ(Lines(r.err), 1) << args << ": " << r.err;
    EXPECT_EQ(r.err.rfind("lcgi: ", 0), 0u) << args << ": " << r.err;
    EXPECT_EQ(ReadText(dir / "x.png"), "old") << args;
    EXPECT_EQ(ReadText(dir / "x.jpg"), "old") << args;
  }
  // Nothing but the fixtures and the captured output is left in the folder.
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++entries;
  EXPECT_EQ(entries, 4);
}

TEST(CliRender, CompareAcceptsTheSameImageAndRejectsAnother) {
  const fs::path dir = test::ScratchFolder();
  ASSERT_EQ(Lcgi(dir, "render cornell -o ref.exr --width 32 --height 24").code, 0);
  const Result same = Lcgi(dir, "render cornell -o a.exr --width 32 --height 24 --compare ref.exr");
  EXPECT_EQ(same.code, 0) << same.err;
  const Result other = Lcgi(dir,
                            "render cornell -o b.exr --width 32 --height 24 --compare ref.exr "
                            "--light-intensity 8,8,8");
  EXPECT_EQ(other.code, 2) << other.out;
  EXPECT_EQ(Lines(other.err), 1) << other.err;
}

// A benchmark's output: one JSON object per line.
std::vector<nlohmann::json> JsonLines(const std::string& out) {
  std::istringstream lines(out);
  std::vector<nlohmann::json> objects;
  for (std::string line; std::getline(lines, line);) objects.push_back(nlohmann::json::parse(line));
  return objects;
}

TEST(CliRender, BenchRaysPrintsJsonLines) {
  const fs::path dir = test::ScratchFolder();
  const Result r = Lcgi(dir, "bench rays cornell --width 64 --height 48 --frames 1");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::vector<nlohmann::json> objects = JsonLines(r.out);
  ASSERT_EQ(objects.size(), 3u) << r.out;
  EXPECT_EQ(objects[0]["measure"], "primary");
  EXPECT_EQ(objects[0]["rays_per_frame"], 64 * 48);
  EXPECT_GT(objects[0]["primary_ratio"].get<double>(), 0);
  EXPECT_GT(objects[0]["raw_mrays_per_s"].get<double>(), 0);
  EXPECT_EQ(objects[1]["measure"], "shadow");
  EXPECT_GT(objects[1]["shadow_ratio"].get<double>(), 0);
  EXPECT_EQ(objects[2]["measure"], "frame");
  EXPECT_GT(objects[2]["fps"].get<double>(), 0);
  const Result bad = Lcgi(dir, "bench rays cornell --frames 0");
  EXPECT_NE(bad.code, 0);
  EXPECT_EQ(Lines(bad.err), 1) << bad.err;
  const Result none = Lcgi(dir, "bench");
  EXPECT_NE(none.code, 0);
}

// bench gi: one JSON object per VPL count x bound x tau, Lightcuts within tau of the brute force
// in the same run, with and without cut reuse and the visibility bound (--no-cut-reuse: no
// 16-wide group evaluations at all).
TEST(CliRender, BenchGiPrintsJsonLinesWithTheCutSwitches) {
  const fs::path dir = test::ScratchFolder();
  for (const std::string switches : {"", " --no-cut-reuse", " --no-visibility-bound"}) {
    const Result r = Lcgi(dir,
                          "bench gi cornell --points 600 --vpls 300 --frames 1 --no-scalar "
                          "--bound sphere,box" +
                              switches);
    ASSERT_EQ(r.code, 0) << r.err;
    const std::vector<nlohmann::json> objects = JsonLines(r.out);
    ASSERT_EQ(objects.size(), 2u) << r.out;
    for (const nlohmann::json& j : objects) {
      const bool reuse = switches != " --no-cut-reuse" && lcgi::CutReuseBuilt();
      EXPECT_EQ(j["cut_reuse"].get<bool>(), reuse) << j;
      EXPECT_EQ(j["simd"].get<std::string>(), lcgi::lanes::kIsa) << j;
      EXPECT_EQ(j["visibility_bound"].get<bool>(), switches != " --no-visibility-bound") << j;
      EXPECT_LE(j["err_mean"].get<double>(), 0.015) << j;
      EXPECT_GT(j["mean_cut"].get<double>(), 0) << j;
      EXPECT_EQ(j["group_nodes"].get<double>() > 0, reuse) << j;
    }
  }
  const Result bad = Lcgi(dir, "bench gi cornell --no-cut-reuse=maybe");
  EXPECT_NE(bad.code, 0);
  EXPECT_EQ(Lines(bad.err), 1) << bad.err;
  // Bad list entries are refused by name, before any pre-process ("-5" once wrapped around to
  // 4294967291 VPLs and ran for ever).
  for (const std::string list : {"--vpls -5", "--vpls 0", "--vpls 1.5", "--vpls 300,,617",
                                 "--vpls 20000000", "--tau -0.1", "--tau x"}) {
    const Result r = Lcgi(dir, "bench gi cornell " + list);
    EXPECT_EQ(r.code, 1) << list << ": " << r.err;
    EXPECT_EQ(Lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(list.substr(0, list.find(' '))), std::string::npos) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
}

// bench gi --step: consecutive frames of the viewer's motion, side by side with the brute force
// on each; --temporal-cuts starts every frame after the first from the cuts of the one before
// (group_start_nodes), within the same error targets. Without --step the poses are far apart,
// and --temporal-cuts is refused.
TEST(CliRender, BenchGiStepsThroughConsecutiveFramesWithTemporalCuts) {
  const fs::path dir = test::ScratchFolder();
  const std::string bench =
      "bench gi cornell --points 600 --vpls 3000 --frames 4 --no-scalar --bound sphere --step 0.1";
  double fromRoot = 0;  // group_nodes without temporal cuts
  for (const bool temporal : {false, true}) {
    const Result r = Lcgi(dir, bench + (temporal ? " --temporal-cuts" : ""));
    ASSERT_EQ(r.code, 0) << r.err;
    const std::vector<nlohmann::json> objects = JsonLines(r.out);
    ASSERT_EQ(objects.size(), 1u) << r.out;
    const nlohmann::json& j = objects[0];
    EXPECT_EQ(j["temporal_cuts"].get<bool>(), temporal) << j;
    EXPECT_EQ(j["step"].get<double>(), 0.1) << j;
    EXPECT_LE(j["err_mean"].get<double>(), 0.015) << j;
    EXPECT_LE(j["err_p99"].get<double>(), 0.05) << j;
    if (lcgi::CutReuseBuilt()) {
      // Three of the four frames start from a kept cut (3000 VPLs: more than the exactly summed
      // clusters, CutOptions::exactLeaves, hold).
      EXPECT_EQ(j["group_start_nodes"].get<double>() > 0, temporal) << j;
      if (!temporal) fromRoot = j["group_nodes"].get<double>();
      if (temporal) {  // fewer evaluations, most of their bounds kept
        EXPECT_LT(j["group_nodes"].get<double>(), fromRoot) << j;
        EXPECT_LT(j["group_bounds"].get<double>(), 0.5 * j["group_nodes"].get<double>()) << j;
      }
    }
  }
  for (const std::string bad : {"--temporal-cuts", "--step -1 --temporal-cuts", "--step nan"}) {
    const Result r = Lcgi(dir, "bench gi cornell --points 600 --vpls 300 --frames 1 " + bad);
    EXPECT_NE(r.code, 0) << bad << ": " << r.err;
    EXPECT_EQ(Lines(r.err), 1) << r.err;
    const bool step = bad.find("--step") != std::string::npos;
    EXPECT_NE(r.err.find(step ? "--step" : "--temporal-cuts"), std::string::npos) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
}

// Per-thread figures divide by the threads the run had: --threads 1 is one thread, not the
// machine's cores (tbb::info::default_concurrency ignores the limit).
TEST(CliRender, BenchesReportTheThreadLimit) {
  const fs::path dir = test::ScratchFolder();
  const Result gi = Lcgi(dir,
                         "--threads 1 bench gi cornell --points 600 --vpls 300 --frames 1 "
                         "--no-scalar --bound sphere");
  ASSERT_EQ(gi.code, 0) << gi.err;
  const std::vector<nlohmann::json> objects = JsonLines(gi.out);
  ASSERT_EQ(objects.size(), 1u) << gi.out;
  const nlohmann::json& j = objects[0];
  EXPECT_EQ(j["threads"].get<int>(), 1) << j;
  const double pairs = j["points"].get<double>() * j["vpls"].get<double>();
  EXPECT_NEAR(j["brute_ns_per_pair"].get<double>(), j["brute_ms"].get<double>() * 1e6 / pairs,
              1e-9 * j["brute_ns_per_pair"].get<double>())
      << j;
  const Result pre = Lcgi(dir,
                          "--threads 1 bench precompute cornell --points 600 --vpls 300 "
                          "--sample-rays 1000 --queries 1000 --repeat 1");
  ASSERT_EQ(pre.code, 0) << pre.err;
  for (const nlohmann::json& o : JsonLines(pre.out)) EXPECT_EQ(o["threads"].get<int>(), 1) << o;
}

TEST(CliRender, BenchGiCacheDirKeepsItsPreProcesses) {
  const fs::path dir = test::ScratchFolder();
  const std::string bench =
      "bench gi cornell --points 600 --vpls 300 --frames 1 --no-scalar "
      "--bound sphere --cache-dir cache";
  auto run = [&](const std::string& expect) {
    const Result r = Lcgi(dir, bench);
    EXPECT_EQ(r.code, 0) << r.err;
    const std::vector<nlohmann::json> objects = JsonLines(r.out);
    EXPECT_EQ(objects.size(), 1u) << r.out;
    if (objects.empty()) return std::make_pair(nlohmann::json(), r.err);
    EXPECT_EQ(objects[0]["pre_process"].get<std::string>(), expect) << r.out;
    return std::make_pair(objects[0], r.err);
  };
  const auto [built, builtErr] = run("built");
  const fs::path file = dir / "cache" / "cornell_p600_v300.lcgi";
  ASSERT_TRUE(fs::exists(file));
  const auto [read, readErr] = run("read");
  EXPECT_TRUE(readErr.empty()) << readErr;
  // The same pre-process gives the same cuts.
  EXPECT_EQ(read["mean_cut"], built["mean_cut"]);
  EXPECT_EQ(read["err_mean"], built["err_mean"]);
  // A damaged file is rebuilt with a one-line note naming it, and is whole again afterwards.
  fs::resize_file(file, fs::file_size(file) / 2);
  const auto [rebuilt, rebuiltErr] = run("built");
  EXPECT_EQ(Lines(rebuiltErr), 1) << rebuiltErr;
  EXPECT_NE(rebuiltErr.find(file.filename().string()), std::string::npos) << rebuiltErr;
  EXPECT_EQ(rebuilt["mean_cut"], built["mean_cut"]);
  run("read");
  // A folder that cannot be made: one line naming it, nothing measured.
  const Result bad = Lcgi(dir, "bench gi cornell --cache-dir cache/" + file.filename().string());
  EXPECT_EQ(bad.code, 1) << bad.err;
  EXPECT_EQ(Lines(bad.err), 1) << bad.err;
  EXPECT_NE(bad.err.find("--cache-dir"), std::string::npos) << bad.err;
  EXPECT_TRUE(bad.out.empty()) << bad.out;
}

}  // namespace
}  // namespace lcgi
