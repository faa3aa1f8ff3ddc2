// Benchmarks of the light tree build, Lightcuts (sphere and box bounds) and the brute-force VPL
// sum on the synthetic box room. One JSON object per line.
//   lcgi_bench_cuts [tree|cuts|all] [receivers]
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>

#include "lcgi/precompute/lighttree.h"
#include "lcgi/runtime/syntheticroom.h"

namespace lcgi {
namespace {

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void BenchTree() {
  for (uint32_t n : {617u, 6506u, 65000u}) {
    const auto room = synthetic::MakeBoxRoom(n, 0, 1);
    for (TreeMetric m : {TreeMetric::kSphere, TreeMetric::kBox}) {
      auto t0 = std::chrono::steady_clock::now();
      const LightTree tree = BuildLightTree(room.vpls, m);
      const double agg = Seconds(t0);
      t0 = std::chrono::steady_clock::now();
      const LightTree top = BuildLightTreeTopDown(room.vpls, m);
      const double td = Seconds(t0);
      std::printf(
          "{\"bench\":\"tree_build\",\"vpls\":%u,\"metric\":\"%s\",\"agglomerative_ms\":%.2f,"
          "\"topdown_ms\":%.2f,\"agglomerative_cost\":%.6g,\"topdown_cost\":%.6g}\n",
          n, m == TreeMetric::kSphere ? "sphere" : "box", agg * 1e3, td * 1e3, TreeCost(tree),
          TreeCost(top));
      std::fflush(stdout);
    }
  }
}

}  // namespace
}  // namespace lcgi

int main(int argc, char** argv) {
  const std::string what = argc > 1 ? argv[1] : "all";
  if (what == "tree" || what == "all") lcgi::BenchTree();
  return 0;
}
