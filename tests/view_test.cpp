// `lcgi view` end to end: the viewer runs under a virtual X server (xvfb-run) from a scripted
// event list and its screenshots are checked against each other: the picture is not black, the
// direct and indirect terms add up to the full picture, the overlays and the lookup toggle change
// it, moving the light and the camera change it, and the heads-up text stays out of it. Without a
// display the command fails with one line. Skips when xvfb-run is not installed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "cli_harness.h"
#include "lcgi/render/image.h"

namespace lcgi {
namespace {

namespace fs = std::filesystem;
using test::CliResult;
using test::Lines;
using test::ReadBytes;

/// True when an executable of this name is on PATH.
bool OnPath(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "/usr/bin:/bin";
  size_t start = 0;
  while (start <= dirs.size()) {
    const size_t end = std::min(dirs.find(':', start), dirs.size());
    if (end > start && ::access((dirs.substr(start, end - start) + "/" + name).c_str(), X_OK) == 0)
      return true;
    start = end + 1;
  }
  return false;
}

/// Runs argv (argv[0] found on PATH) in dir with extra environment settings ("NAME=value", or
/// "NAME=" to remove NAME), stdin from /dev/null, output captured.
CliResult RunProgram(const fs::path& dir, const std::vector<std::string>& args,
                     const std::vector<std::string>& env, int timeoutSeconds = 180) {
  const fs::path out = dir / "run.out", err = dir / "run.err";
  std::vector<std::string> argv = args;
  std::vector<char*> cargv;
  for (std::string& a : argv) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    for (const std::string& e : env) {
      const size_t eq = e.find('=');
      const std::string name = e.substr(0, eq), value = e.substr(eq + 1);
      if (value.empty())
        ::unsetenv(name.c_str());
      else
        ::setenv(name.c_str(), value.c_str(), 1);
    }
    const int in = ::open("/dev/null", O_RDONLY);
    const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (::chdir(dir.c_str()) != 0 || in < 0 || o < 0 || e < 0) ::_exit(127);
    ::dup2(in, 0), ::dup2(o, 1), ::dup2(e, 2);
    ::execvp(cargv[0], cargv.data());
    ::_exit(127);
  }
  CliResult r;
  int status = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(timeoutSeconds);
  while (::waitpid(pid, &status, WNOHANG) != pid) {
    if (std::chrono::steady_clock::now() > deadline) {
      ADD_FAILURE() << args[0] << " did not end within " << timeoutSeconds << " s; killed";
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  r.exited = WIFEXITED(status);
  r.code = r.exited ? WEXITSTATUS(status) : -1;
  r.signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
  r.out = ReadBytes(out);
  r.err = ReadBytes(err);
  return r;
}

/// The small GI setup of these tests, sharing one cache file between the runs.
std::vector<std::string> SmallGi() {
  const fs::path cache = test::SharedCacheFile("view_test_cornell_2000_300");
  return {"--points", "2000", "--vpls", "300", "--cache", cache.string()};
}

/// lcgi view under xvfb-run with SDL on X11.
CliResult RunViewer(const fs::path& dir, std::vector<std::string> viewArgs) {
  std::vector<std::string> args = {"xvfb-run",  "-a",  "-s", "-screen 0 640x480x24",
                                   LCGI_BINARY, "view"};
  args.insert(args.end(), viewArgs.begin(), viewArgs.end());
  return RunProgram(dir, args, {"SDL_VIDEODRIVER=x11", "SDL_AUDIODRIVER=dummy"});
}

double MeanLuminance(const Image& image) {
  double sum = 0;
  for (const Rgb& p : image.pixels) sum += p.Luminance();
  return image.pixels.empty() ? 0 : sum / image.pixels.size();
}

/// Mean absolute difference per channel, linear.
double MeanAbsDiff(const Image& a, const Image& b) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  if (a.pixels.size() != b.pixels.size()) return INFINITY;
  double sum = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i)
    for (int c = 0; c < 3; ++c) sum += std::abs(a.pixels[i][c] - b.pixels[i][c]);
  return sum / (3.0 * a.pixels.size());
}

/// Number of pixels that differ at all.
size_t DifferentPixels(const Image& a, const Image& b) {
  size_t n = 0;
  for (size_t i = 0; i < std::min(a.pixels.size(), b.pixels.size()); ++i)
    if (!(a.pixels[i] == b.pixels[i])) ++n;
  return n;
}

TEST(View, FailsWithOneLineWithoutADisplay) {
  const fs::path dir = test::ScratchFolder();
  // No X display and no Wayland: SDL cannot open a window. This must fail fast (before the
  // pre-process) with one line on stderr.
  const CliResult r = RunProgram(
      dir, {LCGI_BINARY, "view", "cornell", "--frames", "1", "--points", "2000", "--vpls", "300"},
      {"DISPLAY=", "WAYLAND_DISPLAY=", "SDL_VIDEODRIVER=x11"}, 60);
  ASSERT_TRUE(r.exited) << "signal " << r.signal;
  EXPECT_EQ(r.code, 1);
  const auto lines = Lines(r.err);
  ASSERT_EQ(lines.size(), 1u) << r.err;
  EXPECT_NE(lines[0].find("lcgi: view: cannot open a window"), std::string::npos) << lines[0];
  EXPECT_NE(lines[0].find("display"), std::string::npos) << lines[0];
  EXPECT_EQ(r.out.find("points"), std::string::npos) << "the pre-process ran: " << r.out;
}

TEST(View, BadScriptIsOneLineNamingTheLine) {
  const fs::path dir = test::ScratchFolder();
  test::WriteBytes(dir / "bad.txt", "wait 1\nkey NoSuchKey\n");
  // The script is read before SDL opens a window: no display needed.
  const CliResult r =
      RunProgram(dir, {LCGI_BINARY, "view", "cornell", "--script", "bad.txt"}, {"DISPLAY="}, 60);
  ASSERT_TRUE(r.exited);
  EXPECT_EQ(r.code, 1);
  const auto lines = Lines(r.err);
  ASSERT_EQ(lines.size(), 1u) << r.err;
  EXPECT_NE(lines[0].find("bad.txt:2: unknown key 'NoSuchKey'"), std::string::npos) << lines[0];
}

TEST(View, ScriptedScreenshotsShowTheToggles) {
  if (!OnPath("xvfb-run")) GTEST_SKIP() << "xvfb-run is not installed";
  const fs::path dir = test::ScratchFolder();
  const bool video = OnPath("ffmpeg");
  test::WriteBytes(dir / "script.txt",
                   "# the full picture, then each toggle, then motion\n"
                   "wait 2\n"
                   "screenshot all.png\n"
                   "key h\n"
                   "wait 1\n"
                   "screenshot help.png\n"
                   "key h\n"
                   "key 1\n"
                   "wait 1\n"
                   "screenshot direct.png\n"
                   "key 2\n"
                   "wait 1\n"
                   "screenshot indirect.png\n"
                   "key 3\n"
                   "key v\n"
                   "wait 1\n"
                   "screenshot vpls.png\n"
                   "key v\n"
                   "key p\n"
                   "wait 1\n"
                   "screenshot points.png\n"
                   "key p\n"
                   "key n\n"
                   "wait 1\n"
                   "screenshot nearest.png\n"
                   "key n\n"
                   "key b\n"
                   "wait 1\n"
                   "screenshot box.png\n"
                   "key b\n"
                   "key b\n"
                   "hold Left 12\n"
                   "wait 13\n"
                   "screenshot light.png\n"
                   "hold w 6\n"
                   "drag 30 0\n"
                   "wait 7\n"
                   "screenshot camera.png\n"
                   "quit\n");
  std::vector<std::string> args = {"cornell", "--width",  "160",       "--height",
                                   "120",     "--script", "script.txt"};
  for (const std::string& a : SmallGi()) args.push_back(a);
  if (video) args.insert(args.end(), {"--record", "out.mp4"});
  const CliResult r = RunViewer(dir, args);
  ASSERT_TRUE(r.exited) << "signal " << r.signal << "\n" << r.err;
  ASSERT_EQ(r.code, 0) << r.out << r.err;

  auto read = [&](const char* name) {
    EXPECT_TRUE(fs::exists(dir / name)) << name;
    return fs::exists(dir / name) ? ReadImage((dir / name).string()) : Image();
  };
  const Image all = read("all.png"), help = read("help.png"), direct = read("direct.png"),
              indirect = read("indirect.png"), vpls = read("vpls.png"), points = read("points.png"),
              nearest = read("nearest.png"), box = read("box.png"), light = read("light.png"),
              camera = read("camera.png");
  ASSERT_EQ(all.width, 160);
  ASSERT_EQ(all.height, 120);

  // Not black; indirect light is there and is less than the whole.
  const double mean = MeanLuminance(all);
  EXPECT_GT(mean, 0.02);
  EXPECT_GT(MeanLuminance(indirect), 0.002);
  EXPECT_LT(MeanLuminance(indirect), MeanLuminance(all));
  EXPECT_LT(MeanLuminance(direct), MeanLuminance(all));

  // The help text is drawn on the window only, never into screenshots.
  EXPECT_EQ(DifferentPixels(help, all), 0u);

  // Direct + indirect = both, in linear light, where no channel is clipped (8-bit steps).
  {
    double err = 0;
    size_t n = 0;
    for (size_t i = 0; i < all.pixels.size(); ++i)
      for (int c = 0; c < 3; ++c) {
        const float both = all.pixels[i][c];
        if (both > 0.98f) continue;
        err += std::abs(direct.pixels[i][c] + indirect.pixels[i][c] - both);
        ++n;
      }
    ASSERT_GT(n, all.pixels.size());
    EXPECT_LT(err / n, 0.005) << "direct + indirect differs from both";
  }

  // The overlays add dots; the nearest lookup changes the picture a little, the box bound hardly.
  EXPECT_GT(DifferentPixels(vpls, all), 30u);
  EXPECT_GT(DifferentPixels(points, all), 100u);
  EXPECT_GT(DifferentPixels(nearest, all), 100u);
  EXPECT_LT(MeanAbsDiff(nearest, all), 0.05 * mean);
  EXPECT_LT(MeanAbsDiff(box, all), 0.05 * mean);

  // Moving the light (12 frames of Left) and the camera change the picture.
  EXPECT_GT(MeanAbsDiff(light, all), 0.01 * mean);
  EXPECT_GT(MeanAbsDiff(camera, light), 0.02 * mean);

  if (video) {
    ASSERT_TRUE(fs::exists(dir / "out.mp4")) << r.out << r.err;
    const std::string bytes = ReadBytes(dir / "out.mp4");
    ASSERT_GT(bytes.size(), 12u);
    EXPECT_EQ(bytes.substr(4, 4), "ftyp");
    EXPECT_NE(r.out.find("recorded"), std::string::npos) << r.out;
  }
}

// A bound chosen with B runs with the command line's other GI options (the clamp among them):
// the picture is the one of the viewer started with that bound. (Its own pipeline once took
// args.gi as it was, without the clamp --clamp resolves to.)
TEST(View, BoundChosenWithBIsTheCommandLinesBound) {
  if (!OnPath("xvfb-run")) GTEST_SKIP() << "xvfb-run is not installed";
  const fs::path dir = test::ScratchFolder();
  test::WriteBytes(dir / "box.txt", "wait 2\nscreenshot box.png\nquit\n");
  test::WriteBytes(dir / "toggled.txt", "key b\nwait 2\nscreenshot toggled.png\nquit\n");
  for (const auto& [bound, script] : {std::pair{"box", "box.txt"}, {"sphere", "toggled.txt"}}) {
    std::vector<std::string> args = {"cornell", "--width", "160",      "--height", "120",
                                     "--bound", bound,     "--script", script};
    for (const std::string& a : SmallGi()) args.push_back(a);
    const CliResult r = RunViewer(dir, args);
    ASSERT_TRUE(r.exited && r.code == 0) << r.out << r.err;
  }
  const Image box = ReadImage((dir / "box.png").string());
  const Image toggled = ReadImage((dir / "toggled.png").string());
  ASSERT_EQ(box.pixels.size(), toggled.pixels.size());
  EXPECT_EQ(DifferentPixels(box, toggled), 0u);
}

TEST(View, FramesLimitClosesTheWindowAndSpaceAnimates) {
  if (!OnPath("xvfb-run")) GTEST_SKIP() << "xvfb-run is not installed";
  const fs::path dir = test::ScratchFolder();
  // Space plays the light animation: 15 frames at 1/30 s move the cornell light along its path.
  test::WriteBytes(dir / "script.txt",
                   "wait 1\nscreenshot a.png\nkey Space\nwait 15\nscreenshot b.png\n");
  std::vector<std::string> args = {"cornell",  "--width", "96",       "--height",  "64",
                                   "--frames", "20",      "--script", "script.txt"};
  for (const std::string& a : SmallGi()) args.push_back(a);
  const CliResult r = RunViewer(dir, args);
  ASSERT_TRUE(r.exited) << "signal " << r.signal;
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  const Image a = ReadImage((dir / "a.png").string()), b = ReadImage((dir / "b.png").string());
  EXPECT_GT(MeanAbsDiff(a, b), 0.005 * MeanLuminance(a));
}

// Brightening a light stops at kMaxIntensity: 400 presses of + (1.25^400 = 1e38) made the next
// frame's GiPipeline refuse the light and the viewer stop with its Error.
TEST(View, BrighteningStopsAtTheLargestIntensity) {
  if (!OnPath("xvfb-run")) GTEST_SKIP() << "xvfb-run is not installed";
  const fs::path dir = test::ScratchFolder();
  std::string script;
  for (int i = 0; i < 400; ++i) script += "key +\n";
  test::WriteBytes(dir / "script.txt", script + "wait 2\nscreenshot bright.png\nquit\n");
  std::vector<std::string> args = {"cornell", "--width",  "32",        "--height",
                                   "32",      "--script", "script.txt"};
  for (const std::string& a : SmallGi()) args.push_back(a);
  const CliResult r = RunViewer(dir, args);
  ASSERT_TRUE(r.exited) << "signal " << r.signal;
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_TRUE(fs::exists(dir / "bright.png"));
}

}  // namespace
}  // namespace lcgi
