// Determinism: the same scene, options and seed give byte-identical cache files and images,
// whatever the number of worker threads (1 or 2, via the global `--threads N`, the precompute
// command's own `--threads N` and $LCGI_THREADS). Runs the built command (LCGI_BINARY).
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "cli_harness.h"

namespace lcgi {
namespace {

using test::CliResult;
using test::Describe;
using test::ReadBytes;
using test::RunCli;
namespace fs = std::filesystem;

/// Small but not trivial: several visibility tasks and dart batches, so 2 threads share work.
const std::vector<std::string> kPrecompute = {"cornell", "--points", "1500", "--vpls",
                                              "150",     "--seed",   "7",    "-q"};

std::vector<std::string> Cat(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

TEST(Determinism, CacheIsByteIdenticalWithOneAndTwoThreads) {
  const fs::path dir = test::ScratchFolder();
  const CliResult one =
      RunCli(dir, Cat({"--threads", "1", "precompute", "-o", "one.lcgi"}, kPrecompute));
  ASSERT_TRUE(one.exited && one.code == 0) << Describe(one) << ": " << one.err;
  const CliResult two =
      RunCli(dir, Cat({"--threads", "2", "precompute", "-o", "two.lcgi"}, kPrecompute));
  ASSERT_TRUE(two.exited && two.code == 0) << Describe(two) << ": " << two.err;
  // The sub-command's own option gives the same file as the global one.
  const CliResult sub =
      RunCli(dir, Cat({"precompute", "--threads", "2", "-o", "sub.lcgi"}, kPrecompute));
  ASSERT_TRUE(sub.exited && sub.code == 0) << Describe(sub) << ": " << sub.err;
  const std::string a = ReadBytes(dir / "one.lcgi"), b = ReadBytes(dir / "two.lcgi");
  ASSERT_GT(a.size(), 1000u);
  EXPECT_TRUE(a == b) << "1 thread: " << a.size() << " bytes, 2 threads: " << b.size() << " bytes";
  EXPECT_TRUE(ReadBytes(dir / "sub.lcgi") == b);
}

TEST(Determinism, ADifferentSeedGivesADifferentCache) {
  // The comparison above would pass vacuously if the seed did not reach the pre-process.
  const fs::path dir = test::ScratchFolder();
  std::vector<std::string> other = kPrecompute;
  other[6] = "8";
  const CliResult a = RunCli(dir, Cat({"precompute", "-o", "a.lcgi"}, kPrecompute));
  const CliResult b = RunCli(dir, Cat({"precompute", "-o", "b.lcgi"}, other));
  ASSERT_TRUE(a.exited && a.code == 0 && b.exited && b.code == 0) << a.err << b.err;
  EXPECT_FALSE(ReadBytes(dir / "a.lcgi") == ReadBytes(dir / "b.lcgi"));
}

TEST(Determinism, ImagesAreByteIdenticalWithOneAndTwoThreads) {
  const fs::path dir = test::ScratchFolder();
  const std::vector<std::string> render = {"render", "cornell", "--width", "96",     "--height",
                                           "64",     "--spp",   "2",       "--seed", "3"};
  for (const char* threads : {"1", "2"}) {
    for (const char* ext : {".exr", ".png"}) {
      const std::string out = std::string("t") + threads + ext;
      const CliResult r =
          RunCli(dir, Cat({"--threads", threads}, Cat(render, {"-o", out, "--float"})));
      ASSERT_TRUE(r.exited && r.code == 0) << Describe(r) << ": " << r.err;
    }
  }
  for (const char* ext : {".exr", ".png"}) {
    const std::string a = ReadBytes(dir / (std::string("t1") + ext));
    const std::string b = ReadBytes(dir / (std::string("t2") + ext));
    ASSERT_GT(a.size(), 100u) << ext;
    EXPECT_TRUE(a == b) << ext << ": 1 thread " << a.size() << " bytes, 2 threads " << b.size();
  }
}

TEST(Determinism, ThreadCountFromTheEnvironment) {
  // $LCGI_THREADS sets the same limit as --threads; a bad value is refused in one line.
  const fs::path dir = test::ScratchFolder();
  ::setenv("LCGI_THREADS", "1", 1);
  const CliResult env = RunCli(dir, Cat({"precompute", "-o", "env.lcgi"}, kPrecompute));
  ::setenv("LCGI_THREADS", "0", 1);
  const CliResult bad = RunCli(dir, Cat({"precompute", "-o", "bad.lcgi"}, kPrecompute));
  ::unsetenv("LCGI_THREADS");
  ASSERT_TRUE(env.exited && env.code == 0) << env.err;
  const CliResult two =
      RunCli(dir, Cat({"--threads", "2", "precompute", "-o", "two.lcgi"}, kPrecompute));
  ASSERT_TRUE(two.exited && two.code == 0) << two.err;
  EXPECT_TRUE(ReadBytes(dir / "env.lcgi") == ReadBytes(dir / "two.lcgi"));
  EXPECT_TRUE(bad.exited && bad.code != 0) << Describe(bad);
  EXPECT_EQ(test::Lines(bad.err).size(), 1u) << bad.err;
  EXPECT_NE(bad.err.find("threads"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir / "bad.lcgi"));
}

}  // namespace
}  // namespace lcgi
