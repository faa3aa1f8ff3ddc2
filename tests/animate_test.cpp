// `lcgi animate` end to end: it writes the requested number of PNG frames (or a video) and one CSV
// row per frame; frame f is the picture `lcgi render --gi --light-time start + f / fps` makes;
// the light moves between frames; a bad output is refused in one line without leaving anything.
#include <gtest/gtest.h>

#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "cli_harness.h"
#include "lcgi/render/image.h"

namespace lcgi {
namespace {

namespace fs = std::filesystem;
using test::CliResult;
using test::Describe;
using test::Lines;
using test::ReadBytes;
using test::RunCli;

// Small images over a shared pre-process of 2000 points and 300 VPLs. The pre-process depends on
// the light's pose (its darts start at the lights), so a test that poses the light otherwise
// names its own file: sharing one, the test that wrote last would set the others' VPLs.
std::vector<std::string> Small(const std::string& cacheName = "animate_test_cornell_2000_300") {
  const fs::path cache = test::SharedCacheFile(cacheName);
  return {"--points",     "2000",    "--vpls", "300",      "--cache",
          cache.string(), "--width", "64",     "--height", "48"};
}

std::vector<std::string> Cat(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
  return cells;
}

bool OnPath(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::stringstream ss(path ? path : "/usr/bin:/bin");
  for (std::string d; std::getline(ss, d, ':');)
    if (!d.empty() && ::access((d + "/" + name).c_str(), X_OK) == 0) return true;
  return false;
}

TEST(Animate, WritesTheFramesAndTheCsv) {
  const fs::path dir = test::ScratchFolder();
  const CliResult r = RunCli(dir, Cat({"animate", "cornell", "--frames", "4", "--fps", "4",
                                       "--start", "1", "-o", "frames/"},
                                      Small()));
  ASSERT_TRUE(r.exited && r.code == 0) << Describe(r) << r.err;
  // Exactly frames 0..3.
  for (int f = 0; f < 4; ++f) {
    const fs::path png = dir / "frames" / ("frame_0000" + std::to_string(f) + ".png");
    EXPECT_TRUE(fs::exists(png)) << png;
  }
  EXPECT_FALSE(fs::exists(dir / "frames" / "frame_00004.png"));
  size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir / "frames")) files += e.is_regular_file();
  EXPECT_EQ(files, 5u) << "4 frames and frames.csv, no temporary files";

  const auto lines = Lines(ReadBytes(dir / "frames" / "frames.csv"));
  ASSERT_EQ(lines.size(), 5u);
  EXPECT_EQ(lines[0], "frame,time_s,vpl_update_ms,tree_ms,cuts_ms,render_ms,mean_cut");
  for (int f = 0; f < 4; ++f) {
    const auto cells = Split(lines[f + 1]);
    ASSERT_EQ(cells.size(), 7u) << lines[f + 1];
    EXPECT_EQ(std::stoi(cells[0]), f);
    EXPECT_DOUBLE_EQ(std::stod(cells[1]), 1 + f / 4.0);
    for (int c = 2; c < 6; ++c) EXPECT_GE(std::stod(cells[c]), 0) << lines[f + 1];
    EXPECT_GT(std::stod(cells[5]), 0) << "render time";
    EXPECT_GE(std::stod(cells[6]), 1) << "a cut holds at least one node";
  }

  // Frame 2 is the render of the light at t = 1.5 s; the light moves between frames.
  const CliResult render = RunCli(
      dir, Cat({"render", "cornell", "--gi", "--light-time", "1.5", "-o", "t15.png"}, Small()));
  ASSERT_TRUE(render.exited && render.code == 0) << Describe(render) << render.err;
  const Image f0 = ReadImage((dir / "frames" / "frame_00000.png").string());
  const Image f2 = ReadImage((dir / "frames" / "frame_00002.png").string());
  const Image ref = ReadImage((dir / "t15.png").string());
  ASSERT_EQ(f2.pixels.size(), ref.pixels.size());
  EXPECT_TRUE(f2.pixels == ref.pixels) << "frame 2 differs from render --light-time 1.5";
  EXPECT_FALSE(f0.pixels == f2.pixels) << "the light did not move";
}

// --light-time is where the animation starts when --start is not given; both at once are refused
// in one line naming them, before anything is written.
TEST(Animate, StartsAtTheLightTime) {
  const fs::path dir = test::ScratchFolder();
  const std::vector<std::string> small = Small("animate_test_cornell_2000_300_t2.5");
  const CliResult r = RunCli(dir, Cat({"animate", "cornell", "--frames", "2", "--fps", "4",
                                       "--light-time", "2.5", "-o", "frames/"},
                                      small));
  ASSERT_TRUE(r.exited && r.code == 0) << Describe(r) << r.err;
  const auto lines = Lines(ReadBytes(dir / "frames" / "frames.csv"));
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_DOUBLE_EQ(std::stod(Split(lines[1])[1]), 2.5);
  EXPECT_DOUBLE_EQ(std::stod(Split(lines[2])[1]), 2.75);

  const CliResult both = RunCli(dir, Cat({"animate", "cornell", "--frames", "2", "--start", "1",
                                          "--light-time", "2.5", "-o", "both/"},
                                         small));
  EXPECT_TRUE(both.exited && both.code != 0) << Describe(both);
  EXPECT_EQ(Lines(both.err).size(), 1u) << both.err;
  EXPECT_NE(both.err.find("--start"), std::string::npos) << both.err;
  EXPECT_NE(both.err.find("--light-time"), std::string::npos) << both.err;
  EXPECT_FALSE(fs::exists(dir / "both"));
}

TEST(Animate, WritesAVideoThroughFfmpeg) {
  if (!OnPath("ffmpeg")) GTEST_SKIP() << "ffmpeg is not installed";
  const fs::path dir = test::ScratchFolder();
  const CliResult r =
      RunCli(dir, Cat({"animate", "cornell", "--frames", "3", "-o", "out.mp4"}, Small()));
  ASSERT_TRUE(r.exited && r.code == 0) << Describe(r) << r.err;
  const std::string bytes = ReadBytes(dir / "out.mp4");
  ASSERT_GT(bytes.size(), 12u);
  EXPECT_EQ(bytes.substr(4, 4), "ftyp");
  EXPECT_EQ(Lines(ReadBytes(dir / "out.csv")).size(), 4u);
  if (OnPath("ffprobe")) {
    const CliResult p = [&] {
      // ffprobe counts the decoded frames.
      const std::string cmd = "cd '" + dir.string() +
                              "' && ffprobe -v error -count_frames -select_streams v:0 "
                              "-show_entries stream=nb_read_frames -of csv=p=0 out.mp4 > n.txt";
      CliResult c;
      c.exited = true;
      c.code = std::system(cmd.c_str());
      c.out = ReadBytes(dir / "n.txt");
      return c;
    }();
    ASSERT_EQ(p.code, 0);
    EXPECT_EQ(std::stoi(p.out), 3);
  }
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << e.path();
}

TEST(Animate, RefusesAnUnknownVideoFormatInOneLine) {
  const fs::path dir = test::ScratchFolder();
  const CliResult r =
      RunCli(dir, Cat({"animate", "cornell", "--frames", "2", "-o", "out.xyz"}, Small()));
  ASSERT_TRUE(r.exited);
  EXPECT_EQ(r.code, 1);
  const auto lines = Lines(r.err);
  ASSERT_EQ(lines.size(), 1u) << r.err;
  EXPECT_NE(lines[0].find("out.xyz: unknown video format"), std::string::npos) << lines[0];
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().rfind("out", 0), std::string::npos) << e.path();
}

}  // namespace
}  // namespace lcgi
