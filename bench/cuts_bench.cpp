// Benchmarks of the light tree build, Lightcuts (sphere and box bounds) and the brute-force VPL
// sum on the synthetic box room. One JSON object per line.
//   lcgi_bench_cuts [tree|cuts|quick|voronoi|all] [receivers=20000] [threads=all] [counts...]
// quick: only the SIMD brute force and Lightcuts with cut reuse (no scalar runs).
// voronoi: the VPL energy update's Voronoi cell areas (disc and sphere, counts = sites), per-cell
// clipping against Qhull on the same sites.
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#include "lcgi/precompute/lighttree.h"
#include "lcgi/runtime/bruteforce.h"
#include "lcgi/runtime/lanes.h"
#include "lcgi/runtime/lightcuts.h"
#include "lcgi/runtime/syntheticroom.h"
#include "lcgi/runtime/treerefresh.h"
#include "lcgi/runtime/voronoi.h"
#include "lcgi/util/rng.h"

namespace lcgi {
namespace {

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Tree build times are process CPU time, like the rest (see BestMs).
double CpuMs(std::clock_t c0) {
  return 1e3 * static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
}

void BenchTree() {
  for (uint32_t n : {617u, 6506u, 65000u}) {
    const auto room = synthetic::MakeBoxRoom(n, 0, 1);
    for (TreeMetric m : {TreeMetric::kSphere, TreeMetric::kBox}) {
      std::clock_t c0 = std::clock();
      const LightTree tree = BuildLightTree(room.vpls, m);
      const double agg = CpuMs(c0);
      c0 = std::clock();
      const LightTree top = BuildLightTreeTopDown(room.vpls, m);
      const double td = CpuMs(c0);
      std::printf(
          "{\"bench\":\"tree_build\",\"vpls\":%u,\"metric\":\"%s\",\"agglomerative_cpu_ms\":%.2f,"
          "\"topdown_cpu_ms\":%.2f,\"agglomerative_cost\":%.6g,\"topdown_cost\":%.6g}\n",
          n, m == TreeMetric::kSphere ? "sphere" : "box", agg, td, TreeCost(tree), TreeCost(top));
      std::fflush(stdout);
    }
  }
}

struct Errors {
  double mean = 0, p99 = 0;
};

Errors RelativeErrors(const std::vector<Rgb>& got, const std::vector<Rgb>& want) {
  std::vector<double> e;
  for (size_t j = 0; j < got.size(); ++j) {
    const double w = want[j].Luminance();
    if (w > 0) e.push_back(std::fabs(got[j].Luminance() - w) / w);
  }
  if (e.empty()) return {};
  std::sort(e.begin(), e.end());
  Errors r;
  for (double x : e) r.mean += x;
  r.mean /= static_cast<double>(e.size());
  r.p99 = e[static_cast<size_t>(0.99 * static_cast<double>(e.size() - 1))];
  return r;
}

// The best of `reps` runs, ms of process CPU time (all threads): the machine is shared, and CPU
// time does not count the time other processes hold the cores. The wall time of the same run is
// kept in *wallMs.
template <class F>
double BestMs(int reps, F&& f, double* wallMs = nullptr) {
  double best = 1e30, bestWall = 1e30;
  for (int i = 0; i < reps; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    f();
    const double cpu = 1e3 * static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    if (cpu < best) {
      best = cpu;
      bestWall = Seconds(t0) * 1e3;
    }
  }
  if (wallMs) *wallMs = bestWall;
  return best;
}

BitMatrix ParallelFacing(const std::vector<SurfacePoint>& receivers, const std::vector<Vpl>& vpls) {
  BitMatrix m(static_cast<uint32_t>(receivers.size()), static_cast<uint32_t>(vpls.size()));
  tbb::parallel_for(size_t{0}, receivers.size(), [&](size_t r) {
    uint64_t* words = m.RowWords(static_cast<uint32_t>(r));
    for (uint32_t c = 0; c < vpls.size(); ++c)
      if (synthetic::Facing(receivers[r], vpls[c])) words[c >> 6] |= uint64_t{1} << (c & 63);
  });
  return m;
}

// quick: only the SIMD brute force and the default (cut reuse) Lightcuts.
void BenchCuts(uint32_t receiverCount, int threads, const std::vector<uint32_t>& counts,
               bool quick) {
  for (uint32_t n : counts) {
    const auto room = synthetic::MakeBoxRoom(n, receiverCount, 1);
    const double pairs = static_cast<double>(n) * receiverCount;
    // Reference: the vectorised brute force over the sphere tree's leaf order.
    struct Variant {
      const char* name;
      TreeMetric metric;
      Bound bound;
    };
    double bruteMs = 0;
    for (const Variant& v : {Variant{"sphere", TreeMetric::kSphere, Bound::kSphere},
                             Variant{"box", TreeMetric::kBox, Bound::kBox}}) {
      const LightTree tree = BuildLightTree(room.vpls, v.metric);
      std::vector<Vpl> vpls;
      std::vector<Rgb> intensity;
      for (uint32_t i = 0; i < tree.LeafCount(); ++i) {
        vpls.push_back(room.vpls[tree.order[i]]);
        intensity.push_back(room.intensity[tree.order[i]]);
      }
      const BitMatrix vis = ParallelFacing(room.receivers, vpls);
      std::vector<Rgb> brute(receiverCount), cuts(receiverCount);
      double wall = 0;
      const double bms = BestMs(
          3, [&] { BruteForceIrradiance(vpls, intensity, room.receivers, vis, brute); }, &wall);
      if (v.metric == TreeMetric::kSphere) bruteMs = bms;
      if (v.metric == TreeMetric::kSphere && !quick) {
        std::printf(
            "{\"bench\":\"gi\",\"method\":\"brute_simd\",\"vpls\":%u,\"receivers\":%u,"
            "\"threads\":%d,\"cpu_ms\":%.2f,\"wall_ms\":%.2f,\"brute_ns_per_pair\":%.4f}\n",
            n, receiverCount, threads, bms, wall, bms * 1e6 / pairs);
        std::vector<Rgb> scalar(receiverCount);
        const double sms = BestMs(
            1,
            [&] {
              BruteForceIrradiance(vpls, intensity, room.receivers, vis, scalar,
                                   {.vectorised = false});
            },
            &wall);
        std::printf(
            "{\"bench\":\"gi\",\"method\":\"brute_scalar\",\"vpls\":%u,\"receivers\":%u,"
            "\"threads\":%d,\"cpu_ms\":%.2f,\"wall_ms\":%.2f,\"speedup_vs_brute_simd\":%.3f,"
            "\"brute_ns_per_pair\":%.4f}\n",
            n, receiverCount, threads, sms, wall, bruteMs / sms, sms * 1e6 / pairs);
      }
      TreeLighting lit;
      const double refreshMs = BestMs(3, [&] { RefreshTree(tree, vpls, intensity, lit); });
      for (bool reuse : {false, true}) {
        if (quick && !reuse) continue;
        CutOptions o{.bound = v.bound, .reuseCuts = reuse};
        CutStats stats;
        const double cms = BestMs(
            3, [&] { ComputeIrradiance(tree, lit, room.receivers, vis, o, cuts, &stats); }, &wall);
        const Errors e = RelativeErrors(cuts, brute);
        const double evaluated = static_cast<double>(stats.nodesEvaluated);
        std::printf(
            "{\"bench\":\"gi\",\"method\":\"lightcuts_%s\",\"reuse\":%d,\"tau\":%g,"
            "\"vpls\":%u,\"receivers\":%u,\"threads\":%d,\"cpu_ms\":%.2f,\"wall_ms\":%.2f,"
            "\"refresh_cpu_ms\":%.2f,\"speedup_vs_brute_simd\":%.3f,\"mean_cut\":%.1f,"
            "\"nodes_evaluated_per_receiver\":%.1f,\"ns_per_cut_node\":%.2f,"
            "\"group_evaluations_per_receiver\":%.1f,\"receivers_refined_alone\":%.3f,"
            "\"mean_rel_err\":%.5f,\"p99_rel_err\":%.5f}\n",
            v.name, reuse, o.tau, n, receiverCount, threads, cms, wall, refreshMs, bruteMs / cms,
            stats.MeanCutSize(), evaluated / receiverCount, cms * 1e6 / evaluated,
            static_cast<double>(stats.groupEvaluations) / receiverCount,
            static_cast<double>(stats.receiversRefined) / receiverCount, e.mean, e.p99);
        std::fflush(stdout);
      }
    }
  }
}

// Sites as the energy update sees them: stratified (VPLs are Poisson-disc samples), jittered by a
// fifth of their spacing so that no two cells are congruent.
void BenchVoronoi(const std::vector<uint32_t>& counts) {
  for (uint32_t n : counts) {
    Rng rng(n);
    std::vector<Point2> disc(n);
    std::vector<Vec3> sphere(n);
    const double spacing = std::sqrt(kPi / n), angle = std::sqrt(4 * kPi / n);
    for (uint32_t i = 0; i < n; ++i) {
      const Point2 p = SunflowerDisc(static_cast<int>(i), static_cast<int>(n), 1.0);
      disc[i] = {p.x + 0.2 * spacing * (rng.NextFloat() - 0.5),
                 p.y + 0.2 * spacing * (rng.NextFloat() - 0.5)};
      const Vec3 d = FibonacciSphere(static_cast<int>(i), static_cast<int>(n));
      const auto j = [&] { return static_cast<float>(0.2 * angle * (rng.NextFloat() - 0.5)); };
      sphere[i] = Vec3(d.x + j(), d.y + j(), d.z + j());
    }
    for (VoronoiAlgorithm a : {VoronoiAlgorithm::kClipping, VoronoiAlgorithm::kQhull}) {
      const bool clip = a == VoronoiAlgorithm::kClipping;
      const VoronoiOptions o{.algorithm = a};
      for (bool onDisc : {true, false}) {
        double wall = 0, sum = 0;
        VoronoiMethod method = VoronoiMethod::kNone;
        const double ms = BestMs(
            clip ? 5 : 1,
            [&] {
              const VoronoiAreas v =
                  onDisc ? DiscVoronoiAreas(disc, 1.0, o) : SphereVoronoiAreas(sphere, o);
              sum = 0;
              for (double x : v.area) sum += x;
              method = v.method;
            },
            &wall);
        std::printf(
            "{\"bench\":\"voronoi\",\"domain\":\"%s\",\"sites\":%u,\"algorithm\":\"%s\","
            "\"method\":\"%s\",\"cpu_ms\":%.2f,\"wall_ms\":%.2f,\"cpu_us_per_site\":%.3f,"
            "\"area_sum\":%.9g,\"simd\":\"%s\"}\n",
            onDisc ? "disc" : "sphere", n, clip ? "clipping" : "qhull",
            method == VoronoiMethod::kClipping ? "clipping" : "qhull", ms, wall, ms * 1e3 / n, sum,
            lanes::kIsa);
        std::fflush(stdout);
      }
    }
  }
}

}  // namespace
}  // namespace lcgi

int main(int argc, char** argv) {
  const std::string what = argc > 1 ? argv[1] : "all";
  const uint32_t receivers = argc > 2 ? static_cast<uint32_t>(std::atoi(argv[2])) : 20000;
  int threads = argc > 3 ? std::atoi(argv[3]) : 0;
  if (threads <= 0)
    threads = static_cast<int>(
        tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            static_cast<size_t>(threads));
  std::vector<uint32_t> counts;
  for (int i = 4; i < argc; ++i) counts.push_back(static_cast<uint32_t>(std::atoi(argv[i])));
  if (counts.empty()) counts = {617, 6506, 65000};
  if (what == "tree" || what == "all") lcgi::BenchTree();
  if (what == "cuts" || what == "all") lcgi::BenchCuts(receivers, threads, counts, false);
  if (what == "quick") lcgi::BenchCuts(receivers, threads, counts, true);
  if (what == "voronoi" || what == "all") lcgi::BenchVoronoi(counts);
  return 0;
}
