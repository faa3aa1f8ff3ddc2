// `lcgi bench precompute <scene> [--points N --vpls M]`: times the pre-process stages.
//
// Measurements (one JSON line each):
// - "precompute": the whole pre-process and its stages (darts, trees, visibility), wall clock;
// - "visibility": the visibility calculator against raw Embree rtcOccluded1M on the same rays
//   in the same run: the rays of a sample of points (every k-th, up to --sample-rays rays) are
//   built once (untimed) and traced by RayTracer::raw().Occluded1M, one stream per point, in a
//   tbb::parallel_for over the points; the calculator computes the rows of the same points
//   (ray setup, facing tests and bit packing included). Runs alternate, --repeat times each,
//   the best run of each counts. visibility_ratio = calculator rays per CPU-second over raw
//   rays per CPU-second (process CPU time: robust when other programs share the cores);
//   visibility_ratio_wall is the same by wall clock;
// - "trees": BuildLightTree time for both metrics;
// - "compression": ratio, compression and decode time of the thesis scheme, Roaring per row and
//   Roaring deltas, and the speed of AnyInRange on random (point, tree node) ranges, 32 nodes
//   per point in a row as Lightcuts asks them, against raw bits: thread CPU time, schemes
//   alternating, best of --repeat. query_ns takes each scheme's row view once per run of
//   queries on the same point (raw bits: BitMatrix::Row, the thesis: CompressedVisibility::Row;
//   Roaring offers none, so its rows are looked up per query) and query_ratio = scheme ns / raw
//   ns; query_ns_row_per_query takes the row view for every query (the thesis:
//   AnyInRange(row, begin, end)), query_ratio_row_per_query is that over raw bits timed the
//   same way.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <time.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <string>

#include "lcgi/app/bench.h"
#include "lcgi/app/gioptions.h"
#include "lcgi/app/sceneargs.h"
#include "lcgi/precompute/precompute.h"
#include "lcgi/precompute/visibilitycompression.h"
#include "lcgi/rt/raytracer.h"
#include "lcgi/util/rng.h"
#include "lcgi/util/threads.h"

namespace lcgi::app {
namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

/// CPU time of this process (all threads) or of the calling thread, s.
double CpuSeconds(clockid_t clock) {
  timespec t{};
  clock_gettime(clock, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

/// Wall and process CPU time of f(), s.
template <class F>
std::pair<double, double> Timed(F&& f) {
  const auto wall = Clock::now();
  const double cpu = CpuSeconds(CLOCK_PROCESS_CPUTIME_ID);
  f();
  return {Since(wall), CpuSeconds(CLOCK_PROCESS_CPUTIME_ID) - cpu};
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

/// One raw pass over the sample; returns {wall, cpu} seconds. The rays are copied back first
/// (tracing changes tfar), untimed.
std::pair<double, double> RawPass(const RayTracer& tracer, const RaySample& s,
                                  std::vector<Ray>& work) {
  work = s.rays;
  const RayTracer::Raw raw = tracer.raw();
  return Timed([&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, s.points.size(), 4), [&](const auto& range) {
      for (size_t i = range.begin(); i < range.end(); ++i)
        raw.Occluded1M(work.data() + s.begin[i],
                       static_cast<unsigned>(s.begin[i + 1] - s.begin[i]));
    });
  });
}

struct Query {
  uint32_t row, begin, end;
};

/// Thread CPU ns per query of f over the queries; trues = the number of true answers.
template <class F>
double TimeQueries(const std::vector<Query>& queries, F&& f, uint64_t& trues) {
  uint64_t n = 0;
  const double t = CpuSeconds(CLOCK_THREAD_CPUTIME_ID);
  for (const Query& q : queries) n += f(q.row, q.begin, q.end);
  const double ns = (CpuSeconds(CLOCK_THREAD_CPUTIME_ID) - t) * 1e9 /
                    static_cast<double>(std::max<size_t>(1, queries.size()));
  trues = n;
  return ns;
}

/// The same with one row view per run of queries on the same row: row(r) gives the view, whose
/// AnyInRange(begin, end) answers (the view's cost is shared by the run's queries).
template <class R>
double TimeRowQueries(const std::vector<Query>& queries, R&& row, uint64_t& trues) {
  uint64_t n = 0;
  const double t = CpuSeconds(CLOCK_THREAD_CPUTIME_ID);
  for (size_t i = 0; i < queries.size();) {
    const uint32_t r = queries[i].row;
    const auto view = row(r);
    for (; i < queries.size() && queries[i].row == r; ++i)
      n += view.AnyInRange(queries[i].begin, queries[i].end);
  }
  const double ns = (CpuSeconds(CLOCK_THREAD_CPUTIME_ID) - t) * 1e9 /
                    static_cast<double>(std::max<size_t>(1, queries.size()));
  trues = n;
  return ns;
}

int Run(const Args& args) {
  const Scene scene = LoadSceneFromArgs(args.scene);
  const RayTracer tracer(scene);
  const int threads = WorkerThreads();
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
  double oursWall = 1e30, oursCpu = 1e30, rawWall = 1e30, rawCpu = 1e30;
  VisibilityStats vs;
  for (int r = 0; r < std::max(1, args.repeat); ++r) {
    const auto [wall, cpu] = Timed([&] {
      const BitMatrix m =
          ComputeVisibility(tracer, sample.points, pre.vpls, args.options.visibility, {}, &vs);
    });
    oursWall = std::min(oursWall, wall), oursCpu = std::min(oursCpu, cpu);
    const auto [rw, rc] = RawPass(tracer, sample, work);
    rawWall = std::min(rawWall, rw), rawCpu = std::min(rawCpu, rc);
  }
  const double rays = static_cast<double>(sample.rays.size());
  j = base;
  j["measure"] = "visibility";
  j["method"] =
      args.options.visibility.method == VisibilityMethod::kAdaptive ? "adaptive" : "stream";
  j["sample_points"] = sample.points.size();
  j["rays"] = sample.rays.size();
  j["rays_agree"] = vs.rays == sample.rays.size();
  j["packet_ray_fraction"] =
      static_cast<double>(vs.packetRays) / static_cast<double>(std::max<uint64_t>(1, vs.rays));
  j["rays_per_cpu_second"] = rays / oursCpu;
  j["raw_occluded1m_rays_per_cpu_second"] = rays / rawCpu;
  j["rays_per_second"] = rays / oursWall;
  j["raw_occluded1m_rays_per_second"] = rays / rawWall;
  j["visibility_ratio"] = rawCpu / oursCpu;
  j["visibility_ratio_wall"] = rawWall / oursWall;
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
  const uint64_t rawBytes = uint64_t{vis.rows()} * vis.stride() * 8;
  struct Scheme {
    std::string name;
    uint64_t bytes = 0;
    double compressSeconds = 0, decodeSeconds = 0;
    bool exact = true;
    nlohmann::json extra = nlohmann::json::object();
  };
  std::vector<Scheme> schemes;
  schemes.push_back({"raw", rawBytes});
  t = Clock::now();
  const CompressedVisibility thesis = CompressedVisibility::Compress(vis);
  Scheme s{"thesis", thesis.SizeInBytes(), Since(t)};
  t = Clock::now();
  s.exact = thesis.Decode() == vis;
  s.decodeSeconds = Since(t);
  // base_bytes: the bases as stored (word kinds, dictionary indices and dictionaries);
  // raw_base_bytes: what they take raw, as in the thesis (bytes - base_bytes + raw_base_bytes is
  // the thesis' layout's size, apart from the packed indices and 32-bit offsets);
  // dictionary_base_words: the base words that are neither all zeros nor all ones.
  s.extra = {{"bases", thesis.baseCount()},
             {"h", thesis.maxDistance()},
             {"block_bits", thesis.blockBits()},
             {"base_words", uint64_t{thesis.baseCount()} * vis.stride()},
             {"dictionary_base_words", thesis.dictionaryBaseWords()},
             {"dictionary_words", thesis.dictionaryWords()},
             {"word_index_bits", thesis.wordIndexBits()},
             {"base_bytes", thesis.BaseBytes()},
             {"raw_base_bytes", uint64_t{thesis.baseCount()} * vis.stride() * 8}};
  schemes.push_back(s);
  std::vector<RoaringVisibility> roaring;
  for (const auto& [name, mode] : {std::pair{"roaring_rows", RoaringVisibility::Mode::kRows},
                                   std::pair{"roaring_deltas", RoaringVisibility::Mode::kDeltas}}) {
    t = Clock::now();
    roaring.push_back(RoaringVisibility::Compress(vis, mode));
    Scheme r{name, roaring.back().SizeInBytes(), Since(t)};
    t = Clock::now();
    r.exact = roaring.back().Decode() == vis;
    r.decodeSeconds = Since(t);
    schemes.push_back(r);
  }
  // Schemes alternate within each repetition; the best time of each counts. ns: a row view per
  // run of queries on one row; perQuery: a row view per query (raw bits and the thesis).
  std::vector<double> ns(schemes.size(), 1e30), perQuery(2, 1e30);
  std::vector<uint64_t> trues(schemes.size(), 0), truesPerQuery(2, 0);
  for (int r = 0; r < repeat; ++r) {
    auto best = [&](size_t i, double v) { ns[i] = std::min(ns[i], v); };
    best(0, TimeRowQueries(
                queries, [&](uint32_t row) { return vis.Row(row); }, trues[0]));
    best(1, TimeRowQueries(
                queries, [&](uint32_t row) { return thesis.Row(row); }, trues[1]));
    perQuery[0] = std::min(perQuery[0], TimeQueries(
                                            queries,
                                            [&](uint32_t row, uint32_t b, uint32_t e) {
                                              return vis.Row(row).AnyInRange(b, e);
                                            },
                                            truesPerQuery[0]));
    perQuery[1] = std::min(perQuery[1], TimeQueries(
                                            queries,
                                            [&](uint32_t row, uint32_t b, uint32_t e) {
                                              return thesis.AnyInRange(row, b, e);
                                            },
                                            truesPerQuery[1]));
    for (size_t k = 0; k < roaring.size(); ++k)
      best(2 + k, TimeQueries(
                      queries,
                      [&](uint32_t row, uint32_t b, uint32_t e) {
                        return roaring[k].AnyInRange(row, b, e);
                      },
                      trues[2 + k]));
  }
  for (size_t i = 0; i < schemes.size(); ++i) {
    j = base;
    j["measure"] = "compression";
    j["scheme"] = schemes[i].name;
    j["bytes"] = schemes[i].bytes;
    j["ratio"] = static_cast<double>(rawBytes) /
                 static_cast<double>(std::max<uint64_t>(1, schemes[i].bytes));
    j["query_ns"] = ns[i];
    if (i < 2) j["query_ns_row_per_query"] = perQuery[i];
    if (i == 1) {
      j["query_ratio_row_per_query"] = perQuery[1] / perQuery[0];
      j["queries_agree_row_per_query"] =
          truesPerQuery[1] == trues[0] && truesPerQuery[0] == trues[0];
    }
    if (i > 0) {
      j["compress_seconds"] = schemes[i].compressSeconds;
      j["decode_seconds"] = schemes[i].decodeSeconds;
      j["exact"] = schemes[i].exact;
      j["query_ratio"] = ns[i] / ns[0];
      j["queries_agree"] = trues[i] == trues[0];
    }
    j.update(schemes[i].extra);
    PrintJsonLine(j);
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
       AddPrecomputeOptions(app, o, "--seed");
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
           "visibility with one ray stream per point instead of the adaptive packets and stream");
       return [args] { return Run(*args); };
     }}};

}  // namespace
}  // namespace lcgi::app
