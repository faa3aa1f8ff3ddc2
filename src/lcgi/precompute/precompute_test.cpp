#include "lcgi/precompute/precompute.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cstring>

#include "lcgi/precompute/testscenes.h"
#include "lcgi/util/error.h"

namespace lcgi {
namespace {

PrecomputeOptions SmallOptions() {
  PrecomputeOptions o;
  o.points = 600;
  o.vpls = 120;
  o.seed = 3;
  return o;
}

template <class T>
bool SameBytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

TEST(Precompute, ProducesConsistentSetsTreesAndVisibility) {
  const Scene scene = testscenes::RoomWithBox();
  const RayTracer tracer(scene);
  const PrecomputeOptions o = SmallOptions();
  const Precomputed pre = Precompute(scene, tracer, o);
  EXPECT_EQ(pre.sceneHash, scene.GeometryHash());
  EXPECT_NEAR(static_cast<double>(pre.points.size()), o.points, 0.1 * o.points);
  EXPECT_NEAR(static_cast<double>(pre.vpls.size()), o.vpls, 0.1 * o.vpls);
  EXPECT_GT(pre.parameters.pointSpacing, 0);
  EXPECT_GT(pre.parameters.vplSpacing, pre.parameters.pointSpacing);

  // The VPLs are in the sphere tree's leaf order: every node's leaf range holds VPLs inside its
  // bounding sphere and box, and its order is the identity.
  const uint32_t n = static_cast<uint32_t>(pre.vpls.size());
  ASSERT_EQ(pre.sphereTree.LeafCount(), n);
  for (uint32_t i = 0; i < n; ++i) EXPECT_EQ(pre.sphereTree.order[i], i);
  for (const TreeNode& node : pre.sphereTree.nodes)
    for (uint32_t i = node.first; i < node.first + node.count; ++i) {
      EXPECT_LE(Length(pre.vpls[i].position - node.centre), node.radius * 1.0001f + 1e-5f);
      EXPECT_TRUE(node.box.Contains(pre.vpls[i].position, 1e-5f));
    }
  for (uint32_t i = 0; i < n; ++i) {
    const TreeNode& leaf = pre.sphereTree.nodes[pre.sphereTree.leafNode[i]];
    EXPECT_EQ(leaf.first, i);
    EXPECT_LE(Length(leaf.centre - pre.vpls[i].position), 1e-5f);
  }
  // The box tree indexes the sphere-ordered VPLs through its order.
  ASSERT_EQ(pre.boxTree.LeafCount(), n);
  std::vector<int> seen(n, 0);
  for (uint32_t i = 0; i < n; ++i) ++seen[pre.boxTree.order[i]];
  for (int s : seen) EXPECT_EQ(s, 1);
  for (const TreeNode& node : pre.boxTree.nodes)
    for (uint32_t i = node.first; i < node.first + node.count; ++i)
      EXPECT_TRUE(node.box.Contains(pre.vpls[pre.boxTree.order[i]].position, 1e-5f));

  // Visibility columns are the sphere-ordered VPLs; recomputed independently it is the same.
  EXPECT_TRUE(pre.visibility == ComputeVisibility(tracer, pre.points, pre.vpls));

  // The box view: VPLs and columns in the box tree's leaf order.
  const BoxView box = MakeBoxView(pre);
  ASSERT_EQ(box.vpls.size(), n);
  for (uint32_t i = 0; i < n; ++i)
    EXPECT_EQ(box.vpls[i].position, pre.vpls[pre.boxTree.order[i]].position);
  EXPECT_TRUE(box.visibility == ComputeVisibility(tracer, pre.points, box.vpls));
}

TEST(Precompute, SameSeedSameResultWithOneOrTwoThreads) {
  const Scene scene = testscenes::RoomWithBox();
  const RayTracer tracer(scene);
  Precomputed one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = Precompute(scene, tracer, SmallOptions());
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    two = Precompute(scene, tracer, SmallOptions());
  }
  EXPECT_TRUE(SameBytes(one.points, two.points));
  EXPECT_TRUE(SameBytes(one.vpls, two.vpls));
  EXPECT_TRUE(SameBytes(one.sphereTree.nodes, two.sphereTree.nodes));
  EXPECT_TRUE(SameBytes(one.boxTree.nodes, two.boxTree.nodes));
  EXPECT_EQ(one.boxTree.order, two.boxTree.order);
  EXPECT_TRUE(one.visibility == two.visibility);
  EXPECT_EQ(one.parameters, two.parameters);
}

TEST(Precompute, SpacingsOverrideCounts) {
  const Scene scene = testscenes::RoomWithBox();
  const RayTracer tracer(scene);
  PrecomputeOptions o = SmallOptions();
  o.pointSpacing = 0.3f;
  o.vplSpacing = 0.6f;
  const Precomputed pre = Precompute(scene, tracer, o);
  EXPECT_EQ(pre.parameters.pointSpacing, 0.3f);
  EXPECT_EQ(pre.parameters.vplSpacing, 0.6f);
  for (const SurfacePoint& p : pre.points) EXPECT_LE(p.radius, 0.3f);
}

TEST(Precompute, RefusesImpossibleOptions) {
  const Scene scene = testscenes::RoomWithBox();
  const RayTracer tracer(scene);
  PrecomputeOptions o = SmallOptions();
  o.points = 0;
  EXPECT_THROW((void)Precompute(scene, tracer, o), Error);
  o = SmallOptions();
  o.vplSpacing = -1;
  EXPECT_THROW((void)Precompute(scene, tracer, o), Error);
  o = SmallOptions();
  o.pointSpacing = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW((void)Precompute(scene, tracer, o), Error);
}

TEST(Precompute, ParameterHashFollowsTheOptions) {
  const PrecomputeOptions a = SmallOptions();
  PrecomputeOptions b = a;
  EXPECT_EQ(PrecomputeParameters::From(a).Hash(), PrecomputeParameters::From(b).Hash());
  b.seed = 4;
  EXPECT_NE(PrecomputeParameters::From(a).Hash(), PrecomputeParameters::From(b).Hash());
  b = a;
  b.darts.aoRays = 4;
  EXPECT_NE(PrecomputeParameters::From(a).Hash(), PrecomputeParameters::From(b).Hash());
  b = a;
  b.visibility.method = VisibilityMethod::kStream;  // same result, same hash
  EXPECT_EQ(PrecomputeParameters::From(a).Hash(), PrecomputeParameters::From(b).Hash());
}

}  // namespace
}  // namespace lcgi
