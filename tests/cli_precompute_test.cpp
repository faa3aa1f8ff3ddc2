// End-to-end tests of `lcgi precompute`, `lcgi inspect` and `lcgi bench precompute`.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "scratch.h"

namespace {

namespace fs = std::filesystem;
namespace test = lcgi::test;

struct Result {
  int code = -1;
  std::string out, err;
};

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Runs `lcgi <args>` with stdout and stderr captured.
Result Lcgi(const std::string& args, const fs::path& dir) {
  const fs::path out = dir / "stdout.txt", err = dir / "stderr.txt";
  const std::string command = std::string("'") + LCGI_BINARY + "' " + args + " >'" + out.string() +
                              "' 2>'" + err.string() + "'";
  const int status = std::system(command.c_str());
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = Slurp(out);
  r.err = Slurp(err);
  return r;
}

TEST(CliPrecompute, WritesACacheThatInspectReads) {
  const fs::path dir = test::ScratchFolder();
  const std::string cache = (dir / "cornell.lcgi").string();
  const Result r =
      Lcgi("precompute cornell -o '" + cache + "' --points 500 --vpls 100 --seed 2", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(cache));
  EXPECT_NE(r.out.find("points"), std::string::npos);
  // stderr is not a terminal here: no progress bar.
  EXPECT_EQ(r.err, "");
  const Result i = Lcgi("inspect '" + cache + "'", dir);
  ASSERT_EQ(i.code, 0) << i.err;
  for (const char* word :
       {"points", "vpls", "sphere tree", "box tree", "visibility", "ratio", "seed 2", "version 5"})
    EXPECT_NE(i.out.find(word), std::string::npos) << word << " in\n" << i.out;
}

TEST(CliPrecompute, SameSeedSameFile) {
  const fs::path dir = test::ScratchFolder();
  const std::string a = (dir / "a.lcgi").string(), b = (dir / "b.lcgi").string();
  ASSERT_EQ(
      Lcgi("precompute cornell -q -o '" + a + "' --points 300 --vpls 60 --threads 1", dir).code, 0);
  ASSERT_EQ(Lcgi("precompute cornell -q -o '" + b + "' --points 300 --vpls 60", dir).code, 0);
  EXPECT_EQ(Slurp(a), Slurp(b));
}

TEST(CliPrecompute, InspectRefusesACorruptFileInOneLine) {
  const fs::path dir = test::ScratchFolder();
  const std::string cache = (dir / "c.lcgi").string();
  ASSERT_EQ(Lcgi("precompute cornell -q -o '" + cache + "' --points 300 --vpls 60", dir).code, 0);
  std::string bytes = Slurp(cache);
  bytes[bytes.size() / 2] ^= 0x04;
  std::ofstream(cache, std::ios::binary) << bytes;
  const Result r = Lcgi("inspect '" + cache + "'", dir);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find(cache), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("corrupt"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

TEST(CliPrecompute, BadArgumentsFail) {
  const fs::path dir = test::ScratchFolder();
  EXPECT_NE(Lcgi("precompute cornell", dir).code, 0);  // no -o
  EXPECT_NE(Lcgi("precompute cornell -o x.lcgi --points 0", dir).code, 0);
  EXPECT_NE(Lcgi("precompute cornell -o x.lcgi --point-spacing -1", dir).code, 0);
  const Result r = Lcgi("precompute no-such-scene -o x.lcgi", dir);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("no-such-scene"), std::string::npos);
  const Result w =
      Lcgi("precompute cornell -q --points 100 --vpls 20 -o /nonexistent-dir/x.lcgi", dir);
  EXPECT_NE(w.code, 0);
  EXPECT_NE(w.err.find("/nonexistent-dir/x.lcgi"), std::string::npos) << w.err;
  EXPECT_NE(Lcgi("inspect '" + (dir / "missing.lcgi").string() + "'", dir).code, 0);
}

TEST(CliPrecompute, BenchPrintsJsonLines) {
  const fs::path dir = test::ScratchFolder();
  const Result r = Lcgi(
      "bench precompute cornell --points 400 --vpls 80 --sample-rays 1000 --queries 1000 --repeat "
      "1",
      dir);
  ASSERT_EQ(r.code, 0) << r.err;
  std::istringstream lines(r.out);
  std::string line;
  std::set<std::string> measures;
  while (std::getline(lines, line)) {
    const nlohmann::json j = nlohmann::json::parse(line);
    measures.insert(j.at("measure").get<std::string>());
    if (j["measure"] == "visibility") {
      EXPECT_GT(j.at("visibility_ratio").get<double>(), 0);
      EXPECT_TRUE(j.at("rays_agree").get<bool>());
    }
    if (j["measure"] == "compression" && j["scheme"] != "raw") {
      EXPECT_TRUE(j.at("exact").get<bool>());
      EXPECT_TRUE(j.at("queries_agree").get<bool>());
    }
  }
  EXPECT_EQ(measures, (std::set<std::string>{"precompute", "visibility", "trees", "compression"}));
}

}  // namespace
