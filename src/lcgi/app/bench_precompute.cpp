// `lcgi bench precompute <scene> [--points N --vpls M]`: times the pre-process stages.
//
// Measurements (one JSON line each):
// - "precompute": the whole pre-process and its stages (darts, trees, visibility);
// - "visibility": the visibility calculator against raw Embree rtcOccluded1M on the same rays
//   in the same run: the rays of a sample of points (every k-th, up to --sample-rays rays) are
//   built once (untimed) and traced by RayTracer::raw().Occluded1M, one stream per point, in a
//   tbb::parallel_for over the points; the calculator computes the rows of the same points
//   (ray setup, facing tests and bit packing included). Both are timed by wall clock, the best
//   of --repeat runs each, interleaved. visibility_ratio = calculator rays/s / raw rays/s;
// - "trees": BuildLightTree time for both metrics;
// - "compression": ratio, compression and decode time of the thesis scheme, Roaring per row and
//   Roaring deltas, and the speed of AnyInRange on random (point, tree node) ranges, against
//   raw bits (query_ratio = scheme ns / raw ns).
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <string>

#include "lcgi/app/bench.h"
#include "lcgi/app/sceneargs.h"
#include "lcgi/precompute/precompute.h"
#include "lcgi/precompute/visibilitycompression.h"
#include "lcgi/rt/raytracer.h"
#include "lcgi/util/rng.h"

namespace lcgi::app {
namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

struct Args {
  SceneArgs scene;
  PrecomputeOptions options;
  uint64_t sampleRays = 4000000;  ///< rays of the visibility comparison
  int repeat = 3;                 ///< runs of each timed part; the best is reported
  uint32_t queries = 2000000;     ///< range queries per scheme
};

/// Rays of the sample points, one contiguous stream per point.
struct RaySample {
  std::vector<SurfacePoint> points;
  std::vector<Ray> rays;
  std::vector<size_t> begin;  ///< rays of point i: [begin[i], begin[i + 1])
};

RaySample SampleRays(const Precomputed& pre, float eps, uint64_t maxRays) {
  const uint64_t total = pre.stats.visibility.rays;
  const size_t step = std::max<uint64_t>(1, (total + maxRays - 1) / std::max<uint64_t>(1, maxRays));
  RaySample s;
  for (size_t i = 0; i < pre.points.size(); i += step) {
    const SurfacePoint& p = pre.points[i];
    s.points.push_back(p);
    s.begin.push_back(s.rays.size());
    for (const Vpl& v : pre.vpls)
      if (Facing(p.position, p.normal, v.position, v.normal))
        s.rays.push_back(ShadowRay(p.position, p.normal, v.position, v.normal, eps));
  }
  s.begin.push_back(s.rays.size());
  return s;
}

/// Wall time of one raw pass over the sample (the rays are copied back first: tracing changes
/// tfar).
double RawPass(const RayTracer& tracer, const RaySample& s, std::vector<Ray>& work) {
  work = s.rays;
  const RayTracer::Raw raw = tracer.raw();
  const auto t = Clock::now();
  tbb::parallel_for(tbb::blocked_range<size_t>(0, s.points.size(), 4), [&](const auto& range) {
    for (size_t i = range.begin(); i < range.end(); ++i)
      raw.Occluded1M(work.data() + s.begin[i], static_cast<unsigned>(s.begin[i + 1] - s.begin[i]));
  });
  return Since(t);
}

struct Query {
  uint32_t row, begin, end;
};

/// ns per query of f over the queries (best of repeat), and the number of true answers.
template <class F>
std::pair<double, uint64_t> TimeQueries(const std::vector<Query>& queries, int repeat, F&& f) {
  double best = 1e30;
  uint64_t trues = 0;
  for (int r = 0; r < repeat; ++r) {
    uint64_t n = 0;
    const auto t = Clock::now();
    for (const Query& q : queries) n += f(q.row, q.begin, q.end);
    best = std::min(best, Since(t));
    trues = n;
  }
  return {best * 1e9 / static_cast<double>(std::max<size_t>(1, queries.size())), trues};
}

int Run(const Args& args) {
  const Scene scene = LoadSceneFromArgs(args.scene);
  const RayTracer tracer(scene);
  const int threads = tbb::this_task_arena::max_concurrency();
  const nlohmann::json base = {
      {"bench", "precompute"}, {"scene", scene.name}, {"threads", threads}};

  // The whole pre-process.
  auto t = Clock::now();
  const Precomputed pre = Precompute(scene, tracer, args.options);
  const double total = Since(t);
  const PrecomputeStats& st = pre.stats;
  nlohmann::json j = base;
  j["measure"] = "precompute";
  j["points"] = pre.points.size();
  j["vpls"] = pre.vpls.size();
  j["seconds"] = total;
  j["sources_seconds"] = st.sourceSeconds;
  j["points_seconds"] = st.pointSeconds;
  j["vpls_seconds"] = st.vplSeconds;
  j["point_darts"] = st.pointDarts.darts;
  j["point_runs"] = st.pointDarts.iterations;
  j["vpl_runs"] = st.vplDarts.iterations;
  j["trees_seconds"] = st.treeSeconds;
  j["visibility_seconds"] = st.visibility.seconds;
  j["visibility_rays"] = st.visibility.rays;
  j["visible_fraction"] = static_cast<double>(st.visibility.visible) /
                          static_cast<double>(std::max<uint64_t>(1, st.visibility.pairs));
  PrintJsonLine(j);

  // Visibility calculator vs raw rtcOccluded1M on the same rays.
  const RaySample sample = SampleRays(pre, RayEpsilon(scene), args.sampleRays);
  std::vector<Ray> work;
  double oursBest = 1e30, rawBest = 1e30;
  VisibilityStats vs;
  for (int r = 0; r < std::max(1, args.repeat); ++r) {
    t = Clock::now();
    const BitMatrix m =
        ComputeVisibility(tracer, sample.points, pre.vpls, args.options.visibility, {}, &vs);
    oursBest = std::min(oursBest, Since(t));
    rawBest = std::min(rawBest, RawPass(tracer, sample, work));
  }
  const double rays = static_cast<double>(sample.rays.size());
  j = base;
  j["measure"] = "visibility";
  j["method"] =
      args.options.visibility.method == VisibilityMethod::kPackets ? "packets16" : "stream";
  j["sample_points"] = sample.points.size();
  j["rays"] = sample.rays.size();
  j["rays_agree"] = vs.rays == sample.rays.size();
  j["rays_per_second"] = rays / oursBest;
  j["raw_occluded1m_rays_per_second"] = rays / rawBest;
  j["visibility_ratio"] = rawBest / oursBest;
  PrintJsonLine(j);

  // Tree builds.
  j = base;
  j["measure"] = "trees";
  j["vpls"] = pre.vpls.size();
  for (const auto& [name, metric] :
       {std::pair{"sphere", TreeMetric::kSphere}, std::pair{"box", TreeMetric::kBox}}) {
    double best = 1e30;
    for (int r = 0; r < std::max(1, args.repeat); ++r) {
      t = Clock::now();
      const LightTree tree = BuildLightTree(pre.vpls, metric);
      best = std::min(best, Since(t));
    }
    j[std::string(name) + "_seconds"] = best;
  }
  PrintJsonLine(j);

  // Compression and range queries.
  const BitMatrix& vis = pre.visibility;
  std::vector<Query> queries(args.queries);
  {
    Rng rng(12345);
    const auto& nodes = pre.sphereTree.nodes;
    // Grouped by point as Lightcuts asks them: 32 nodes of one random point in a row.
    for (size_t i = 0; i < queries.size(); ++i) {
      if (i % 32 == 0)
        queries[i].row = rng.NextBelow(vis.rows());
      else
        queries[i].row = queries[i - 1].row;
      const TreeNode& n = nodes[rng.NextBelow(static_cast<uint32_t>(nodes.size()))];
      queries[i].begin = n.first;
      queries[i].end = n.first + n.count;
    }
  }
  const int repeat = std::max(1, args.repeat);
  const auto [rawNs, rawTrues] =
      TimeQueries(queries, repeat,
                  [&](uint32_t r, uint32_t b, uint32_t e) { return vis.Row(r).AnyInRange(b, e); });
  j = base;
  j["measure"] = "compression";
  j["scheme"] = "raw";
  j["bytes"] = uint64_t{vis.rows()} * vis.stride() * 8;
  j["ratio"] = 1.0;
  j["query_ns"] = rawNs;
  PrintJsonLine(j);

  auto report = [&](const char* scheme, uint64_t bytes, double compressSeconds,
                    double decodeSeconds, bool exact, double ns, uint64_t trues,
                    nlohmann::json extra) {
    nlohmann::json o = base;
    o["measure"] = "compression";
    o["scheme"] = scheme;
    o["bytes"] = bytes;
    o["ratio"] = static_cast<double>(uint64_t{vis.rows()} * vis.stride() * 8) /
                 static_cast<double>(std::max<uint64_t>(1, bytes));
    o["compress_seconds"] = compressSeconds;
    o["decode_seconds"] = decodeSeconds;
    o["exact"] = exact;
    o["query_ns"] = ns;
    o["query_ratio"] = ns / rawNs;
    o["queries_agree"] = trues == rawTrues;
    o.update(extra);
    PrintJsonLine(o);
  };
  {
    t = Clock::now();
    const CompressedVisibility c = CompressedVisibility::Compress(vis);
    const double compressSeconds = Since(t);
    t = Clock::now();
    const BitMatrix d = c.Decode();
    const double decodeSeconds = Since(t);
    const auto [ns, trues] = TimeQueries(
        queries, repeat, [&](uint32_t r, uint32_t b, uint32_t e) { return c.AnyInRange(r, b, e); });
    report("thesis", c.SizeInBytes(), compressSeconds, decodeSeconds, d == vis, ns, trues,
           {{"bases", c.baseCount()}, {"h", c.maxDistance()}, {"block_bits", c.blockBits()}});
  }
  for (const auto& [name, mode] : {std::pair{"roaring_rows", RoaringVisibility::Mode::kRows},
                                   std::pair{"roaring_deltas", RoaringVisibility::Mode::kDeltas}}) {
    t = Clock::now();
    const RoaringVisibility c = RoaringVisibility::Compress(vis, mode);
    const double compressSeconds = Since(t);
    t = Clock::now();
    const BitMatrix d = c.Decode();
    const double decodeSeconds = Since(t);
    const auto [ns, trues] = TimeQueries(
        queries, repeat, [&](uint32_t r, uint32_t b, uint32_t e) { return c.AnyInRange(r, b, e); });
    report(name, c.SizeInBytes(), compressSeconds, decodeSeconds, d == vis, ns, trues,
           nlohmann::json::object());
  }
  return 0;
}

const BenchRegistrar kRegistrar{
    {"precompute", "times the pre-process: darts, trees, visibility vs raw Embree, compression",
     [](CLI::App& app) -> std::function<int()> {
       auto args = std::make_shared<Args>();
       AddSceneOptions(app, args->scene);
       PrecomputeOptions& o = args->options;
       o.points = 20000;
       o.vpls = 6500;
       app.add_option("--points", o.points, "target number of points")
           ->capture_default_str()
           ->check(CLI::Range(1u, 50000000u));
       app.add_option("--vpls", o.vpls, "target number of VPLs")
           ->capture_default_str()
           ->check(CLI::Range(1u, 10000000u));
       app.add_option("--seed", o.seed, "random seed")->capture_default_str();
       app.add_option("--sample-rays", args->sampleRays,
                      "shadow rays of the visibility vs raw Embree comparison")
           ->capture_default_str()
           ->check(CLI::Range(uint64_t{1000}, uint64_t{100000000}));
       app.add_option("--repeat", args->repeat, "runs of each timed part (best reported)")
           ->capture_default_str()
           ->check(CLI::Range(1, 100));
       app.add_option("--queries", args->queries, "range queries per compression scheme")
           ->capture_default_str()
           ->check(CLI::Range(1000u, 100000000u));
       app.add_flag_function(
           "--stream", [&o](int64_t) { o.visibility.method = VisibilityMethod::kStream; },
           "visibility with ray streams instead of 16-ray packets");
       return [args] { return Run(*args); };
     }}};

}  // namespace
}  // namespace lcgi::app
