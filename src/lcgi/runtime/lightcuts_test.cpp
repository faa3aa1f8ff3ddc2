#include "lcgi/runtime/lightcuts.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "lcgi/runtime/bruteforce.h"
#include "lcgi/runtime/syntheticroom.h"
#include "lcgi/util/error.h"
#include "lcgi/util/rng.h"

namespace lcgi {
namespace {

// The box room with its tree, this frame's lighting and the brute-force reference.
struct Fixture {
  synthetic::BoxRoom room;
  LightTree tree;
  std::vector<Vpl> vpls;  // leaf order
  std::vector<Rgb> intensity;
  TreeLighting lighting;
  BitMatrix vis;
  std::vector<Rgb> reference;

  Fixture(uint32_t nv, uint32_t nr, TreeMetric metric, uint64_t seed = 21)
      : room(synthetic::MakeBoxRoom(nv, nr, seed)) {
    tree = BuildLightTree(room.vpls, metric);
    for (uint32_t i = 0; i < tree.LeafCount(); ++i) {
      vpls.push_back(room.vpls[tree.order[i]]);
      intensity.push_back(room.intensity[tree.order[i]]);
    }
    lighting = RefreshTree(tree, vpls, intensity);
    vis = synthetic::FacingVisibility(room.receivers, vpls);
    reference.resize(nr);
    BruteForceIrradiance(vpls, intensity, room.receivers, vis, reference, {.vectorised = false});
  }
};

struct ErrorStats {
  double mean = 0, p99 = 0, max = 0;
};

ErrorStats RelativeErrors(std::span<const Rgb> got, std::span<const Rgb> want) {
  std::vector<double> e;
  for (size_t j = 0; j < got.size(); ++j) {
    const double w = want[j].Luminance();
    if (w > 0) e.push_back(std::fabs(got[j].Luminance() - w) / w);
  }
  std::sort(e.begin(), e.end());
  ErrorStats s;
  for (double x : e) s.mean += x;
  s.mean /= static_cast<double>(e.size());
  s.p99 = e[static_cast<size_t>(0.99 * static_cast<double>(e.size() - 1))];
  s.max = e.back();
  return s;
}

const Fixture& Room(TreeMetric metric) {
  static const Fixture sphere(3000, 1500, TreeMetric::kSphere);
  static const Fixture box(3000, 1500, TreeMetric::kBox);
  return metric == TreeMetric::kSphere ? sphere : box;
}

struct CutRun {
  ErrorStats err;
  CutStats stats;
};

CutRun RunCuts(const Fixture& f, const CutOptions& o) {
  std::vector<Rgb> out(f.room.receivers.size());
  CutRun r;
  ComputeIrradiance(f.tree, f.lighting, f.room.receivers, f.vis, o, out, &r.stats);
  r.err = RelativeErrors(out, f.reference);
  std::printf(
      "{\"test\":\"lightcuts_vs_brute\",\"bound\":\"%s\",\"tau\":%g,\"reuse\":%d,\"visbound\":%d,"
      "\"mean_rel_err\":%.5f,\"p99_rel_err\":%.5f,\"max_rel_err\":%.5f,\"mean_cut\":%.1f}\n",
      o.bound == Bound::kSphere ? "sphere" : "box", o.tau, o.reuseCuts, o.visibilityBound,
      r.err.mean, r.err.p99, r.err.max, r.stats.MeanCutSize());
  return r;
}

TEST(Lightcuts, MatchesBruteForceWithinTau) {
  for (Bound b : {Bound::kSphere, Bound::kBox}) {
    const Fixture& f = Room(b == Bound::kSphere ? TreeMetric::kSphere : TreeMetric::kBox);
    for (bool reuse : {false, true}) {
      const CutRun r = RunCuts(f, {.tau = 0.02f, .bound = b, .reuseCuts = reuse});
      EXPECT_LE(r.err.mean, 0.015);
      EXPECT_LE(r.err.p99, 0.05);
      EXPECT_LT(r.stats.MeanCutSize(), 3000.0 / 4);
    }
  }
}

TEST(Lightcuts, ErrorFallsAsTauFalls) {
  for (Bound b : {Bound::kSphere, Bound::kBox}) {
    const Fixture& f = Room(b == Bound::kSphere ? TreeMetric::kSphere : TreeMetric::kBox);
    double previous = 1e9, previousCut = 0;
    for (float tau : {0.2f, 0.05f, 0.01f, 0.002f}) {
      // The plain algorithm (exactLeaves = 1): exact sums of small clusters would end cuts early.
      const CutRun r = RunCuts(f, {.tau = tau, .bound = b, .exactLeaves = 1});
      EXPECT_LT(r.err.mean, previous) << "tau " << tau;
      EXPECT_GT(r.stats.MeanCutSize(), previousCut) << "tau " << tau;
      previous = r.err.mean;
      previousCut = r.stats.MeanCutSize();
    }
  }
}

TEST(Lightcuts, TauZeroIsExact) {
  const Fixture& f = Room(TreeMetric::kSphere);
  for (bool reuse : {false, true}) {
    const CutRun r = RunCuts(f, {.tau = 0, .maxCut = 100000, .reuseCuts = reuse});
    EXPECT_LT(r.err.max, 1e-4);
  }
}

TEST(Lightcuts, WithoutVisibilityBoundStillWithinTau) {
  const Fixture& f = Room(TreeMetric::kSphere);
  const CutRun with = RunCuts(f, {.tau = 0.02f});
  const CutRun without = RunCuts(f, {.tau = 0.02f, .visibilityBound = false});
  EXPECT_LE(without.err.mean, 0.015);
  EXPECT_GE(without.stats.MeanCutSize(), with.stats.MeanCutSize());
}

TEST(Lightcuts, ClampedCutsMatchClampedBruteForce) {
  const Fixture& f = Room(TreeMetric::kSphere);
  const float clamp = 0.3f;
  std::vector<Rgb> reference(f.room.receivers.size()), out(f.room.receivers.size());
  BruteForceIrradiance(f.vpls, f.intensity, f.room.receivers, f.vis, reference,
                       {.vectorised = false, .clamp = clamp});
  for (bool reuse : {false, true}) {
    ComputeIrradiance(f.tree, f.lighting, f.room.receivers, f.vis,
                      {.clamp = clamp, .reuseCuts = reuse}, out);
    const ErrorStats e = RelativeErrors(out, reference);
    EXPECT_LE(e.mean, 0.015);
    EXPECT_LE(e.p99, 0.05);
  }
}

// Summing small clusters exactly keeps the error within tau for every threshold, and a
// threshold of all the lights is the brute force.
TEST(Lightcuts, ExactSmallClustersStayWithinTauAndAllIsTheBruteForce) {
  for (Bound b : {Bound::kSphere, Bound::kBox}) {
    const Fixture& f = Room(b == Bound::kSphere ? TreeMetric::kSphere : TreeMetric::kBox);
    for (uint32_t exact : {1u, 2u, 16u, 64u, 0u}) {
      const CutRun r = RunCuts(f, {.tau = 0.02f, .bound = b, .exactLeaves = exact});
      EXPECT_LE(r.err.mean, 0.015) << exact;
      EXPECT_LE(r.err.p99, 0.05) << exact;
    }
    // Exact sums belong to cut reuse: a build without it refines every cluster.
    if (!CutReuseBuilt()) continue;
    const CutRun all = RunCuts(f, {.tau = 0.02f, .bound = b, .exactLeaves = 3000});
    EXPECT_LT(all.err.max, 1e-4);
  }
}

TEST(Lightcuts, MaxCutIsRespected) {
  const Fixture& f = Room(TreeMetric::kSphere);
  const CutRun r = RunCuts(f, {.tau = 0.0001f, .maxCut = 20});
  EXPECT_LE(r.stats.cutNodes, 21 * r.stats.receivers);
}

TEST(Lightcuts, MismatchedSizesThrow) {
  const Fixture& f = Room(TreeMetric::kSphere);
  std::vector<Rgb> out(3);
  EXPECT_THROW(ComputeIrradiance(f.tree, f.lighting, f.room.receivers, f.vis, {}, out), Error);
}

// Receiver groups made beforehand give the same bits as the ones ComputeIrradiance makes; groups
// of another visibility are refused.
TEST(Lightcuts, PrebuiltReceiverGroupsGiveTheSameResult) {
  const Fixture& f = Room(TreeMetric::kSphere);
  const ReceiverGroups groups(f.room.receivers, f.vis);
  std::vector<Rgb> a(f.room.receivers.size()), b(a.size());
  ComputeIrradiance(f.tree, f.lighting, f.room.receivers, f.vis, {.tau = 0.02f}, a);
  ComputeIrradiance(f.tree, f.lighting, f.room.receivers, f.vis, groups, {.tau = 0.02f}, b);
  for (size_t j = 0; j < a.size(); ++j) {
    ASSERT_EQ(a[j].r, b[j].r) << j;
    ASSERT_EQ(a[j].g, b[j].g) << j;
    ASSERT_EQ(a[j].b, b[j].b) << j;
  }
  const std::vector<SurfacePoint> fewer(f.room.receivers.begin(), f.room.receivers.end() - 1);
  const ReceiverGroups other(fewer, BitMatrix(static_cast<uint32_t>(fewer.size()), f.vis.cols()));
  EXPECT_THROW(ComputeIrradiance(f.tree, f.lighting, f.room.receivers, f.vis, other, {}, b), Error);
}

// Without cut reuse the groups need only their order: groups made without rows give the result
// of the plain call; with cut reuse (AVX-512 or AVX2 builds) such groups are refused.
TEST(Lightcuts, OrderOnlyGroupsServeTheLoopWithoutCutReuse) {
  const Fixture& f = Room(TreeMetric::kSphere);
  const CutOptions plain{.tau = 0.02f, .reuseCuts = false};
  const ReceiverGroups order(f.room.receivers, f.vis, ReadsInterleavedRows(plain));
  EXPECT_FALSE(order.interleaved());
  EXPECT_LT(order.SizeInBytes(), uint64_t{f.vis.rows()} * f.vis.stride() * 8);
  std::vector<Rgb> a(f.room.receivers.size()), b(a.size());
  ComputeIrradiance(f.tree, f.lighting, f.room.receivers, f.vis, plain, a);
  ComputeIrradiance(f.tree, f.lighting, f.room.receivers, f.vis, order, plain, b);
  for (size_t j = 0; j < a.size(); ++j) {
    ASSERT_EQ(a[j].r, b[j].r) << j;
    ASSERT_EQ(a[j].g, b[j].g) << j;
    ASSERT_EQ(a[j].b, b[j].b) << j;
  }
  const CutOptions reuse{.tau = 0.02f};
  if (ReadsInterleavedRows(reuse)) {
    EXPECT_THROW(ComputeIrradiance(f.tree, f.lighting, f.room.receivers, f.vis, order, reuse, b),
                 Error);
  }
}

// The largest relative difference of the luminances, over receivers lit in want.
double MaxRelativeDifference(std::span<const Rgb> got, std::span<const Rgb> want) {
  double worst = 0;
  for (size_t j = 0; j < got.size(); ++j)
    if (want[j].Luminance() > 0)
      worst =
          std::max(worst, std::fabs(static_cast<double>(got[j].Luminance()) - want[j].Luminance()) /
                              want[j].Luminance());
  return worst;
}

// Terms of exactly summed clusters kept by one frame serve the next frame's new intensities:
// the cuts with a term cache give the cuts without one (to the half floats' rounding), under a
// budget too small for all of them as well, and a new clamp empties the cache.
TEST(Lightcuts, StoredTermsServeTheNextFramesIntensities) {
  if (!StoredTermsBuilt()) GTEST_SKIP() << "this build keeps no terms (no cut reuse or F16C)";
  const Fixture& f = Room(TreeMetric::kSphere);
  const ReceiverGroups groups(f.room.receivers, f.vis);
  // A second frame: every VPL's intensity scaled by its own factor in [0.1, 2].
  std::vector<Rgb> other = f.intensity;
  Rng rng(7);
  for (Rgb& i : other) i = i * (0.1f + 1.9f * rng.NextFloat());
  const TreeLighting second = RefreshTree(f.tree, f.vpls, other);
  const size_t n = f.room.receivers.size();
  auto cuts = [&](const TreeLighting& lighting, const CutOptions& o, ExactTermCache* cache,
                  CutStats* stats = nullptr) {
    std::vector<Rgb> out(n);
    ComputeIrradiance(f.tree, lighting, f.room.receivers, f.vis, groups, o, out, stats, cache);
    return out;
  };
  const CutOptions o{.tau = 0.02f};
  ExactTermCache cache(64 << 20);
  CutStats s1, s2;
  const std::vector<Rgb> first = cuts(f.lighting, o, &cache, &s1);
  const std::vector<Rgb> next = cuts(second, o, &cache, &s2);
  EXPECT_GT(s1.exactLights, 0u);
  EXPECT_EQ(s1.exactLightsStored, 0u);  // the first frame stores
  EXPECT_GT(cache.bytes(), 0u);
  EXPECT_GT(s2.exactLightsStored, s2.exactLights / 2);  // the second reads
  EXPECT_LT(MaxRelativeDifference(first, cuts(f.lighting, o, nullptr)), 1e-5);
  EXPECT_LT(MaxRelativeDifference(next, cuts(second, o, nullptr)), 2e-3);
  std::vector<Rgb> brute(n);
  BruteForceIrradiance(f.vpls, other, f.room.receivers, f.vis, brute, {.vectorised = false});
  EXPECT_LT(RelativeErrors(next, brute).mean, 0.015);

  ExactTermCache small(64 << 10);
  cuts(f.lighting, o, &small);
  CutStats s3;
  const std::vector<Rgb> part = cuts(second, o, &small, &s3);
  EXPECT_LE(small.bytes(), small.budget());
  EXPECT_GT(s3.exactLightsStored, 0u);
  EXPECT_LT(s3.exactLightsStored, s2.exactLightsStored);
  EXPECT_LT(MaxRelativeDifference(part, cuts(second, o, nullptr)), 2e-3);

  const CutOptions clamped{.tau = 0.02f, .clamp = 0.3f};  // the terms stored above are unclamped
  EXPECT_LT(MaxRelativeDifference(cuts(second, clamped, &cache), cuts(second, clamped, nullptr)),
            1e-5);
}

TEST(Lightcuts, ATermCacheHandedAnotherTreeOfTheSameSizeStartsAfresh) {
  if (!StoredTermsBuilt()) GTEST_SKIP() << "this build keeps no terms (no cut reuse or F16C)";
  // The sphere and the box tree of one VPL set: the same node count, the same receivers and
  // group count, other nodes (and leaf orders, so other visibility columns). Terms stored for
  // the one must not serve the other.
  const Fixture& sphere = Room(TreeMetric::kSphere);
  const Fixture& box = Room(TreeMetric::kBox);
  ASSERT_EQ(sphere.tree.nodes.size(), box.tree.nodes.size());
  const ReceiverGroups sphereGroups(sphere.room.receivers, sphere.vis);
  const ReceiverGroups boxGroups(box.room.receivers, box.vis);
  ASSERT_EQ(sphereGroups.groups(), boxGroups.groups());
  const CutOptions o{.tau = 0.02f};
  auto cuts = [&](const Fixture& f, const ReceiverGroups& groups, ExactTermCache* cache) {
    std::vector<Rgb> out(f.room.receivers.size());
    CutStats s;
    ComputeIrradiance(f.tree, f.lighting, f.room.receivers, f.vis, groups, o, out, &s, cache);
    return std::pair(out, s);
  };
  ExactTermCache cache(64 << 20);
  cuts(sphere, sphereGroups, &cache);
  ASSERT_GT(cache.bytes(), 0u);
  const auto [got, stats] = cuts(box, boxGroups, &cache);
  EXPECT_EQ(stats.exactLightsStored, 0u);  // nothing of the sphere tree's read
  EXPECT_LT(MaxRelativeDifference(got, cuts(box, boxGroups, nullptr).first), 1e-5);
  // And back: the box tree's terms do not serve the sphere tree either.
  const auto [again, againStats] = cuts(sphere, sphereGroups, &cache);
  EXPECT_EQ(againStats.exactLightsStored, 0u);
  EXPECT_LT(MaxRelativeDifference(again, cuts(sphere, sphereGroups, nullptr).first), 1e-5);
}

TEST(Lightcuts, AFullTermCacheStartsOverWhenTheCutsMoveOn) {
  if (!StoredTermsBuilt()) GTEST_SKIP() << "this build keeps no terms (no cut reuse or F16C)";
  const Fixture& f = Room(TreeMetric::kSphere);
  const ReceiverGroups groups(f.room.receivers, f.vis);
  // Two poses whose cuts differ: light on the VPLs of one half of the room, then on the other.
  float lo = f.vpls[0].position.x, hi = lo;
  for (const Vpl& v : f.vpls) lo = std::min(lo, v.position.x), hi = std::max(hi, v.position.x);
  const auto half = [&](bool second) {
    std::vector<Rgb> i = f.intensity;
    for (size_t k = 0; k < i.size(); ++k)
      if ((f.vpls[k].position.x > (lo + hi) / 2) != second) i[k] = Rgb();
    return RefreshTree(f.tree, f.vpls, i);
  };
  const TreeLighting a = half(false), b = half(true);
  const size_t n = f.room.receivers.size();
  const CutOptions o{.tau = 0.02f, .exactLeaves = 32};  // small exact clusters, on one side
  auto frame = [&](const TreeLighting& lighting, ExactTermCache& cache) {
    std::vector<Rgb> out(n);
    CutStats s;
    ComputeIrradiance(f.tree, lighting, f.room.receivers, f.vis, groups, o, out, &s, &cache);
    EXPECT_LT(MaxRelativeDifference(out,
                                    [&] {
                                      std::vector<Rgb> plain(n);
                                      ComputeIrradiance(f.tree, lighting, f.room.receivers, f.vis,
                                                        groups, o, plain);
                                      return plain;
                                    }()),
              2e-3);
    return s;
  };
  // The budget: what pose a's clusters take.
  ExactTermCache sizing(64 << 20);
  frame(a, sizing);
  ASSERT_GT(sizing.bytes(), 0u);
  ExactTermCache cache(sizing.bytes());
  frame(a, cache);                                   // fills it
  EXPECT_FALSE(frame(a, cache).termCacheRestarted);  // all stored: the best share
  const CutStats moved = frame(b, cache);            // few of b's clusters are kept, none fit
  const double share =
      static_cast<double>(moved.exactLightsStored) / static_cast<double>(moved.exactLights);
  ASSERT_LT(share, 0.4) << "the poses' cuts do not differ enough for this test";
  EXPECT_TRUE(moved.termCacheRestarted);
  frame(b, cache);  // stores b's
  const CutStats back = frame(b, cache);
  EXPECT_FALSE(back.termCacheRestarted);
  EXPECT_GT(back.exactLightsStored, back.exactLights * 9 / 10);
  EXPECT_LE(cache.bytes(), cache.budget());
}

}  // namespace
}  // namespace lcgi

namespace lcgi {
namespace {

// The room's intensities with its point light at `light` (the same VPLs: MakeBoxRoom draws them
// from the seed alone), in the tree's leaf order.
std::vector<Rgb> LeafIntensities(const Fixture& f, Vec3 light) {
  const synthetic::BoxRoom lit = synthetic::MakeBoxRoom(3000, 1, 21, light);
  std::vector<Rgb> out;
  for (uint32_t i = 0; i < f.tree.LeafCount(); ++i) out.push_back(lit.intensity[f.tree.order[i]]);
  return out;
}

// Each group's cut started from its last one (CutHistory): the first frame is the plain cut,
// later frames of a moving light stay within the error targets against the brute force with
// fewer node evaluations, and so do frames after the light jumped across the room and after
// half of the room went dark, where the stored cuts coarsen back to about the plain cuts' size.
TEST(Lightcuts, CutsStartedFromTheLastFrameStayWithinTauAndFollowTheLights) {
  if (!CutReuseBuilt()) GTEST_SKIP() << "this build has no cut reuse (no 16-wide lanes)";
  const Fixture& f = Room(TreeMetric::kSphere);
  const ReceiverGroups groups(f.room.receivers, f.vis);
  const size_t n = f.room.receivers.size();
  const CutOptions o{.tau = 0.02f, .exactLeaves = 16};
  CutHistory history;
  struct Frame {
    std::vector<Rgb> got;
    CutStats stats, plainStats;
    ErrorStats err;
    double fromPlain = 0;
  };
  const auto frame = [&](const std::vector<Rgb>& intensity) {
    const TreeLighting lighting = RefreshTree(f.tree, f.vpls, intensity);
    Frame r;
    r.got.resize(n);
    ComputeIrradiance(f.tree, lighting, f.room.receivers, f.vis, groups, o, r.got, &r.stats,
                      nullptr, &history);
    std::vector<Rgb> plain(n), brute(n);
    ComputeIrradiance(f.tree, lighting, f.room.receivers, f.vis, groups, o, plain, &r.plainStats);
    BruteForceIrradiance(f.vpls, intensity, f.room.receivers, f.vis, brute, {.vectorised = false});
    r.err = RelativeErrors(r.got, brute);
    r.fromPlain = MaxRelativeDifference(r.got, plain);
    EXPECT_LE(r.err.mean, 0.015);
    EXPECT_LE(r.err.p99, 0.05);
    return r;
  };
  // A light moving 5 cm per frame along x.
  for (int i = 0; i < 8; ++i) {
    const Frame r = frame(LeafIntensities(f, {1.1f + 0.05f * static_cast<float>(i), 2.2f, 1.7f}));
    if (i == 0) {
      EXPECT_EQ(r.stats.startNodes, 0u);
      EXPECT_EQ(r.fromPlain, 0.0);  // no history yet: the plain cuts
      continue;
    }
    EXPECT_GT(r.stats.startNodes, 0u);
    // Node evaluations (not the exact clusters' lights): about half of them are the ancestors.
    const auto nodes = [](const CutStats& s) {
      return static_cast<double>(s.groupEvaluations - s.exactLights);
    };
    EXPECT_LT(nodes(r.stats), 0.7 * nodes(r.plainStats)) << "frame " << i;
    // The start cut's clusters take their bounds from the history.
    EXPECT_LT(r.stats.boundEvaluations, r.plainStats.boundEvaluations / 3) << "frame " << i;
  }
  // The light jumps to the far corner; then it stays there while the cuts coarsen.
  const std::vector<Rgb> far = LeafIntensities(f, {3.6f, 0.4f, 4.5f});
  for (int i = 0; i < 3; ++i) frame(far);
  // Half of the room goes dark: its stored cuts are far finer than it needs.
  std::vector<Rgb> half = far;
  for (size_t k = 0; k < half.size(); ++k)
    if (f.vpls[k].position.x > 2.0f) half[k] = Rgb();
  double first = 0;
  for (int i = 0; i < 12; ++i) {
    const Frame r = frame(half);
    if (i == 0) first = r.stats.MeanCutSize() / r.plainStats.MeanCutSize();
    if (i == 11) {  // (coarsened from 1.46x to 1.03x the plain size in 8 frames)
      EXPECT_GT(first, 1.1) << "the dark half's cuts were not finer than needed: no test";
      EXPECT_LT(r.stats.MeanCutSize(), 1.1 * r.plainStats.MeanCutSize());
    }
  }
}

// A history handed another tree of the same size (the box tree of the same VPLs) starts afresh.
TEST(Lightcuts, ACutHistoryHandedAnotherTreeStartsAfresh) {
  if (!CutReuseBuilt()) GTEST_SKIP() << "this build has no cut reuse (no 16-wide lanes)";
  const Fixture& sphere = Room(TreeMetric::kSphere);
  const Fixture& box = Room(TreeMetric::kBox);
  const ReceiverGroups sphereGroups(sphere.room.receivers, sphere.vis);
  const ReceiverGroups boxGroups(box.room.receivers, box.vis);
  const CutOptions o{.tau = 0.02f};
  CutHistory history;
  auto cuts = [&](const Fixture& f, const ReceiverGroups& groups, CutHistory* h) {
    std::vector<Rgb> out(f.room.receivers.size());
    CutStats s;
    ComputeIrradiance(f.tree, f.lighting, f.room.receivers, f.vis, groups, o, out, &s, nullptr, h);
    return std::pair(out, s);
  };
  cuts(sphere, sphereGroups, &history);
  ASSERT_GT(history.nodes(), 0u);
  const auto [got, stats] = cuts(box, boxGroups, &history);
  EXPECT_EQ(stats.startNodes, 0u);
  EXPECT_EQ(MaxRelativeDifference(got, cuts(box, boxGroups, nullptr).first), 0.0);
}

}  // namespace
}  // namespace lcgi
