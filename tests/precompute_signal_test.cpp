// Stopping `lcgi precompute` (LCGI_BINARY) at any moment, and refusing a pre-process that cannot
// fit in memory before it starts:
//   - SIGINT / SIGTERM at several moments of a run: it ends with one line naming the signal and
//     exit code 128 + signal (or it had finished, exit 0); the previous cache file is either
//     untouched (byte for byte) or the complete new one, `lcgi inspect` reads it, and no
//     temporary file is left behind.
//   - SIGKILL at several moments: the same for the cache file (a temporary file may be left;
//     nothing can clean up after SIGKILL).
//   - Absurd --points / --vpls: one line saying the memory does not suffice, suggesting fewer,
//     before anything is allocated (and the old file unchanged); the library check with an
//     explicit limit, after the darts.
#include <gtest/gtest.h>

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "cli_harness.h"
#include "lcgi/precompute/precompute.h"
#include "lcgi/rt/raytracer.h"
#include "lcgi/scene/sceneloader.h"
#include "lcgi/util/bits.h"
#include "lcgi/util/error.h"

namespace lcgi {
namespace {

namespace fs = std::filesystem;
using test::CliProcess;
using test::CliResult;
using test::Describe;
using test::ReadBytes;

/// The run that gets stopped: long enough (about half a second) to be hit in every stage.
const std::vector<std::string> kNewRun = {"precompute", "cornell", "--points", "4000", "--vpls",
                                          "400",        "--seed",  "2",        "-q",   "-o"};

std::vector<std::string> NewRun(const std::string& output) {
  std::vector<std::string> a = kNewRun;
  a.push_back(output);
  return a;
}

/// Temporary files SaveCache left next to `name` (name.tmp.<pid>.<n>).
std::vector<std::string> Leftovers(const fs::path& dir, const std::string& name) {
  std::vector<std::string> found;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().starts_with(name + ".tmp")) found.push_back(e.path());
  return found;
}

struct Fixture {
  fs::path dir;
  std::string oldBytes, newBytes;  ///< the previous cache file, and what the full run writes
  /// How long the full run took here from the moment its signal handler was installed (start-up
  /// is slow under a sanitizer); shortened to the quickest run that ended by itself since.
  double seconds = 0;
};

bool WaitForHandler(pid_t pid);

/// Makes the old cache (a small run) and the reference of the new one (a full run, timed).
Fixture MakeFixture() {
  Fixture f;
  f.dir = test::ScratchFolder();
  const CliResult old = test::RunCli(
      f.dir, {"precompute", "cornell", "--points", "200", "--vpls", "50", "-q", "-o", "old.lcgi"});
  EXPECT_TRUE(old.exited && old.code == 0) << old.err;
  f.oldBytes = ReadBytes(f.dir / "old.lcgi");
  CliProcess p(f.dir, NewRun("new.lcgi"), "stopped");
  EXPECT_TRUE(WaitForHandler(p.pid()));
  const auto start = std::chrono::steady_clock::now();
  const CliResult full = p.Wait();
  f.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_TRUE(full.exited && full.code == 0) << full.err;
  f.newBytes = ReadBytes(f.dir / "new.lcgi");
  EXPECT_GT(f.oldBytes.size(), 64u);
  EXPECT_NE(f.oldBytes, f.newBytes);
  return f;
}

/// Waits (up to 60 s) until process pid catches SIGINT, i.e. `lcgi precompute` has installed
/// its handler: /proc/<pid>/status, SigCgt (a hex mask, bit sig - 1). False if it never does.
bool WaitForHandler(pid_t pid) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline) {
    std::ifstream status("/proc/" + std::to_string(pid) + "/status");
    std::string line;
    bool alive = false;
    while (std::getline(status, line)) {
      alive = true;
      if (line.starts_with("SigCgt:") &&
          (std::stoull(line.substr(7), nullptr, 16) >> (SIGINT - 1)) & 1)
        return true;
    }
    if (!alive) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return false;
}

/// Moments to stop at, as fractions of the full run's time: start-up, the darts, the trees,
/// the visibility, the save, and after the end.
const double kFractions[] = {0.0, 0.05, 0.15, 0.3, 0.45, 0.6, 0.75, 0.85, 0.95, 1.0, 1.2};

struct Outcome {
  int interrupted = 0;  ///< stopped with the message
  int finished = 0;     ///< had written the new file
  int untouched = 0;    ///< the old file is still there
};

/// Copies the old cache to "cache.lcgi", starts the new run on it, sends sig `fraction` of the
/// full run's time after the run has installed its signal handler (so the count of clean stops
/// does not depend on how long start-up takes under load or a sanitizer; fraction < 0: never,
/// the run ends by itself), and checks the file, `lcgi inspect` and the exit. A run that ended
/// by itself before its moment shortens f.seconds, so later moments land inside the run on a
/// machine that got faster (less loaded) since the fixture's run.
Outcome StopAt(Fixture& f, int sig, double fraction, Outcome o) {
  const fs::path cache = f.dir / "cache.lcgi";
  test::WriteBytes(cache, f.oldBytes);
  for (const std::string& t : Leftovers(f.dir, "cache.lcgi")) fs::remove(t);
  const std::string at = " (signal " + std::to_string(sig) + " at " + std::to_string(fraction) +
                         " of " + std::to_string(f.seconds) + " s)";
  CliProcess p(f.dir, NewRun("cache.lcgi"), "stopped");
  const bool handler = WaitForHandler(p.pid());  // false: it has already ended
  const auto start = std::chrono::steady_clock::now();
  if (fraction >= 0) {
    std::this_thread::sleep_for(std::chrono::duration<double>(fraction * f.seconds));
    p.Signal(sig);
  }
  const CliResult r = p.Wait();
  if (handler && r.exited && r.code == 0)
    f.seconds = std::min(
        f.seconds, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());

  const std::string bytes = ReadBytes(cache);
  const bool isOld = bytes == f.oldBytes, isNew = bytes == f.newBytes;
  EXPECT_TRUE(isOld || isNew) << "cache file is neither the old nor the new one" << at;
  o.untouched += isOld;
  const CliResult inspect = test::RunCli(f.dir, {"inspect", "cache.lcgi"});
  EXPECT_TRUE(inspect.exited && inspect.code == 0) << inspect.err << at;

  if (sig == SIGKILL) {
    EXPECT_TRUE((!r.exited && r.signal == SIGKILL) || (r.exited && r.code == 0))
        << Describe(r) << at;
    o.finished += r.exited && r.code == 0;
    return o;
  }
  EXPECT_TRUE(Leftovers(f.dir, "cache.lcgi").empty()) << "temporary file left" << at;
  if (r.exited && r.code == 0) {
    EXPECT_TRUE(isNew) << at;
    ++o.finished;
  } else if (r.exited) {
    // Stopped cleanly: one line naming the signal and the untouched file.
    EXPECT_EQ(r.code, 128 + sig) << r.err << at;
    const std::vector<std::string> lines = test::Lines(r.err);
    EXPECT_EQ(lines.size(), 1u) << r.err << at;
    EXPECT_NE(r.err.find(sig == SIGINT ? "interrupted (SIGINT)" : "stopped (SIGTERM)"),
              std::string::npos)
        << r.err << at;
    EXPECT_NE(r.err.find("cache.lcgi"), std::string::npos) << r.err << at;
    EXPECT_TRUE(isOld) << at;
    ++o.interrupted;
  } else {
    // Only before the handler is installed (the first milliseconds) may the signal kill it.
    EXPECT_EQ(r.signal, sig) << at;
    EXPECT_EQ(r.err, "") << at;
    EXPECT_TRUE(isOld) << at;
  }
  return o;
}

TEST(PrecomputeSignal, SigintAtAnyMomentLeavesTheOldCacheIntact) {
  Fixture f = MakeFixture();
  Outcome o;
  for (double fraction : kFractions) o = StopAt(f, SIGINT, fraction, o);
  o = StopAt(f, SIGTERM, 0.5, o);
  // The handler was exercised. The moments are fractions of the handler-to-end time of one
  // timed run (shortened by any quicker run since), so nearly all before 1.0 land inside a run
  // even when the machine's load changes; a run left alone must finish with the new file.
  EXPECT_GE(o.interrupted, 3) << o.finished << " runs ended before their moment (" << f.seconds
                              << " s)";
  o = StopAt(f, SIGINT, -1, o);
  EXPECT_GE(o.finished, 1);
}

TEST(PrecomputeSignal, SigkillAtAnyMomentLeavesALoadableCache) {
  Fixture f = MakeFixture();
  Outcome o;
  for (double fraction : kFractions) o = StopAt(f, SIGKILL, fraction, o);
  EXPECT_GE(o.untouched, 3);
  o = StopAt(f, SIGKILL, -1, o);
  EXPECT_GE(o.finished, 1);
}

TEST(PrecomputeMemory, AbsurdCountsAreRefusedBeforeAnythingIsAllocated) {
  const fs::path dir = test::ScratchFolder();
  test::WriteBytes(dir / "old.lcgi", "previous bytes");
  // 5e7 x 1e7 bits would be 58 TiB: refused in one line at once (an attempt to allocate would
  // end in std::bad_alloc, a different message).
  const CliResult r = test::RunCli(dir, {"precompute", "cornell", "--points", "50000000", "--vpls",
                                         "10000000", "-o", "old.lcgi"});
  EXPECT_TRUE(r.exited && r.code == 1) << Describe(r) << ": " << r.err;
  const std::vector<std::string> lines = test::Lines(r.err);
  ASSERT_EQ(lines.size(), 1u) << r.err;
  for (const char* needle : {"memory", "available", "fewer", "--points", "--vpls", "50000000"})
    EXPECT_NE(lines[0].find(needle), std::string::npos) << needle << " not in " << lines[0];
  EXPECT_EQ(ReadBytes(dir / "old.lcgi"), "previous bytes");
  // A large but feasible-looking request that exceeds this machine: 2e6 x 2e5 bits = 47 GiB.
  const CliResult big = test::RunCli(
      dir, {"precompute", "cornell", "--points", "2000000", "--vpls", "200000", "-o", "old.lcgi"});
  if (AvailableMemoryBytes() < (uint64_t{50} << 30)) {
    EXPECT_TRUE(big.exited && big.code == 1) << Describe(big) << ": " << big.err;
    EXPECT_NE(big.err.find("memory"), std::string::npos) << big.err;
  }
  EXPECT_EQ(ReadBytes(dir / "old.lcgi"), "previous bytes");
}

TEST(PrecomputeMemory, EstimateCoversTheVisibilityMatrix) {
  // The matrix alone is points x ceil(vpls / 64) 64-bit words; the estimate is at least that,
  // grows with either count and saturates instead of wrapping around.
  for (const auto& [points, vpls] : {std::pair<uint64_t, uint64_t>{1, 1},
                                     {1000, 64},
                                     {1000, 65},
                                     {20000, 2000},
                                     {50000000, 10000000}}) {
    const uint64_t matrix = points * ((vpls + 63) / 64) * 8;
    EXPECT_GE(EstimatePrecomputeBytes(points, vpls), matrix) << points << " x " << vpls;
    EXPECT_GT(EstimatePrecomputeBytes(points + 1000, vpls), EstimatePrecomputeBytes(points, vpls));
    EXPECT_GT(EstimatePrecomputeBytes(points, vpls + 64), EstimatePrecomputeBytes(points, vpls));
  }
  EXPECT_EQ(EstimatePrecomputeBytes(UINT64_MAX / 2, UINT64_MAX / 2), UINT64_MAX);
  const uint64_t available = AvailableMemoryBytes();
  const uint64_t physical = static_cast<uint64_t>(::sysconf(_SC_PHYS_PAGES)) *
                            static_cast<uint64_t>(::sysconf(_SC_PAGESIZE));
  EXPECT_GT(available, 0u);
  EXPECT_LE(available, physical);
  EXPECT_NO_THROW(CheckPrecomputeMemory(1000, 100, UINT64_MAX - 1));
  EXPECT_THROW(CheckPrecomputeMemory(1000, 100, 1000), Error);
}

TEST(PrecomputeMemory, EstimateIsTheDocumentedFormula) {
  // 3 x the matrix (P x ceil(V / 64) words of 8 bytes) + 3 x (the P + V 40-byte surface points
  // + two trees of 2V 80-byte nodes and 8 bytes per VPL of order and leaf index), worked out by
  // hand:
  //   P = 20000, V = 2000: 3 x 20000 x 32 x 8 + 3 x (22000 x 40 + 2 x (4000 x 80 + 16000))
  //                      = 15360000 + 3 x (880000 + 672000) = 20016000
  //   P = 1000, V = 65:    3 x 1000 x 2 x 8 + 3 x (1065 x 40 + 2 x (130 x 80 + 520)) = 241320
  EXPECT_EQ(EstimatePrecomputeBytes(20000, 2000), 20016000u);
  EXPECT_EQ(EstimatePrecomputeBytes(1000, 65), 241320u);
  EXPECT_EQ(EstimatePrecomputeBytes(1000, 64),
            3u * 1000 * 8 + 3 * (1064 * 40 + 2 * (128 * 80 + 512)));
  // The matrix term is at least three times what a BitMatrix of that size allocates.
  for (const auto& [points, vpls] : {std::pair<uint32_t, uint32_t>{777, 1}, {3000, 129}}) {
    const BitMatrix m(points, vpls);
    EXPECT_GE(EstimatePrecomputeBytes(points, vpls), 3 * m.words().size_bytes());
  }
}

TEST(PrecomputeMemory, PrecomputeChecksTheCountsItFoundBeforeTheVisibility) {
  // With spacings the counts are only known after the darts: the check runs then.
  const Scene scene = LoadScene("cornell");
  const RayTracer tracer(scene);
  PrecomputeOptions options;
  options.pointSpacing = 0.3f;
  options.vplSpacing = 1.0f;
  options.memoryLimit = 1000;  // bytes: far too little
  std::vector<std::string> stages;
  const ProgressFn progress = [&stages](std::string_view stage, double) {
    if (stages.empty() || stages.back() != stage) stages.emplace_back(stage);
  };
  try {
    (void)Precompute(scene, tracer, options, progress);
    ADD_FAILURE() << "no Error";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("memory"), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
  EXPECT_NE(std::find(stages.begin(), stages.end(), "points"), stages.end());
  EXPECT_EQ(std::find(stages.begin(), stages.end(), "visibility"), stages.end());
  options.memoryLimit = 0;  // the machine's: a small pre-process fits
  EXPECT_NO_THROW((void)Precompute(scene, tracer, options));
}

}  // namespace
}  // namespace lcgi
