// The built-in shapes: triangle counts, closed surfaces, outward normals and exact volumes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

#include "lcgi/scene/shapes.h"
#include "lcgi/scene/transform.h"

namespace lcgi {
namespace {

/// Signed volume by the divergence theorem: sum over triangles of dot(p0, p1 x p2) / 6;
/// positive when the normals point out.
double SignedVolume(const TriMesh& m) {
  double v = 0;
  for (const auto& t : m.triangles)
    v += Dot(m.positions[t[0]], Cross(m.positions[t[1]], m.positions[t[2]])) / 6.0;
  return v;
}

/// True when every edge (by position) is used exactly twice, once in each direction.
bool IsClosed(const TriMesh& m) {
  using Key = std::tuple<float, float, float, float, float, float>;
  std::map<Key, int> directed;
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      const Vec3 a = m.positions[t[k]], b = m.positions[t[(k + 1) % 3]];
      ++directed[{a.x, a.y, a.z, b.x, b.y, b.z}];
    }
  for (const auto& [key, count] : directed) {
    const auto [ax, ay, az, bx, by, bz] = key;
    const auto it = directed.find({bx, by, bz, ax, ay, az});
    if (count != 1 || it == directed.end() || it->second != 1) return false;
  }
  return true;
}

/// Every vertex normal is unit length and agrees with its triangles' winding.
void ExpectNormalsMatchWinding(const TriMesh& m, float minCos) {
  ASSERT_EQ(m.normals.size(), m.positions.size());
  for (const auto& t : m.triangles) {
    const Vec3 ng = Normalize(
        Cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]));
    for (uint32_t v : t) {
      ASSERT_NEAR(Length(m.normals[v]), 1.0f, 1e-5f);
      ASSERT_GT(Dot(m.normals[v], ng), minCos);
    }
  }
}

TEST(Shapes, BoxVolumeAndFaces) {
  const TriMesh box = MakeBox({1, 2, 3}, {2, 4, 6});
  EXPECT_EQ(box.triangles.size(), 12u);
  EXPECT_TRUE(IsClosed(box));
  EXPECT_NEAR(SignedVolume(box), 1.0 * 2 * 3, 1e-5);
  ExpectNormalsMatchWinding(box, 0.99999f);
  const TriMesh room = MakeBox({1, 2, 3}, {2, 4, 6}, true);
  EXPECT_NEAR(SignedVolume(room), -6.0, 1e-5);
  const TriMesh open = MakeBox({0, 0, 0}, {1, 1, 1}, true, kFacePosY | kFaceNegZ);
  EXPECT_EQ(open.triangles.size(), 8u);
  for (uint32_t i = 0; i < open.positions.size(); ++i)
    EXPECT_FALSE(open.normals[i].y < -0.5f || open.normals[i].z > 0.5f);  // no top, no back
}

TEST(Shapes, QuadFacesCounterClockwise) {
  const TriMesh q = MakeQuad({Vec3{0, 0, 0}, Vec3{2, 0, 0}, Vec3{2, 3, 0}, Vec3{0, 3, 0}});
  ASSERT_EQ(q.triangles.size(), 2u);
  ExpectNormalsMatchWinding(q, 0.99999f);
  EXPECT_NEAR(q.normals[0].z, 1.0f, 1e-6f);
}

TEST(Shapes, SphereTrianglesAndVolume) {
  for (int level = 0; level <= 4; ++level) {
    const TriMesh s = MakeSphere({1, 2, 3}, 2, level);
    EXPECT_EQ(s.triangles.size(), 20u << (2 * level));
    EXPECT_TRUE(IsClosed(s));
    ExpectNormalsMatchWinding(s, 0.5f);
    for (const Vec3& p : s.positions) ASSERT_NEAR(Length(p - Vec3{1, 2, 3}), 2.0f, 1e-5f);
  }
  // An inscribed polyhedron: slightly under the sphere's volume, converging.
  const double exact = 4.0 / 3.0 * kPi * 8;
  const TriMesh s4 = MakeSphere({0, 0, 0}, 2, 4);
  EXPECT_LT(SignedVolume(s4), exact);
  EXPECT_GT(SignedVolume(s4), 0.99 * exact);
  const TriMesh in = MakeSphere({0, 0, 0}, 2, 4, true);
  EXPECT_NEAR(SignedVolume(in), -SignedVolume(s4), 1e-3);
  ExpectNormalsMatchWinding(in, 0.5f);
}

TEST(Shapes, DodecahedronVolume) {
  const float r = 1.5f;
  const TriMesh d = MakeDodecahedron({0, 1, 0}, r);
  EXPECT_EQ(d.triangles.size(), 36u);
  EXPECT_TRUE(IsClosed(d));
  ExpectNormalsMatchWinding(d, 0.99999f);
  // Edge a = 4 R / (sqrt(3) (1 + sqrt(5))); volume (15 + 7 sqrt(5)) / 4 a^3.
  const double a = 4 * r / (std::sqrt(3.0) * (1 + std::sqrt(5.0)));
  EXPECT_NEAR(SignedVolume(d), (15 + 7 * std::sqrt(5.0)) / 4 * a * a * a, 1e-4);
  for (const Vec3& p : d.positions) EXPECT_NEAR(Length(p - Vec3{0, 1, 0}), r, 1e-5f);
}

TEST(Shapes, SpiralIsAClosedRampOfKnownVolume) {
  SpiralOptions o;
  o.innerRadius = 0.2f;
  o.outerRadius = 0.6f;
  o.height = 1.5f;
  o.turns = 2;
  o.thickness = 0.1f;
  o.segmentsPerTurn = 200;
  const TriMesh s = MakeSpiral(o);
  EXPECT_EQ(s.triangles.size(), 8u * 400 + 4);
  EXPECT_TRUE(IsClosed(s));
  ExpectNormalsMatchWinding(s, 0.0f);
  // A sheared annulus: volume = turns * annulus area * thickness (regular 200-gon annulus).
  const double n = 200, polygon = n / 2 * std::sin(2 * kPi / n);
  const double exact = 2 * polygon * (0.36 - 0.04) * 0.1;
  EXPECT_NEAR(SignedVolume(s), exact, 1e-3 * exact);
}

TEST(Shapes, TransformOrderIsScaleRotateTranslate) {
  Transform t;
  t.scale = {2, 1, 1};
  t.rotation = Mat3::EulerXyzDeg({0, 90, 0});
  t.translation = {0, 0, 1};
  const Vec3 p = t.Point({1, 0, 0});  // (2,0,0) -> about +y by 90 -> (0,0,-2) -> (0,0,-1)
  EXPECT_NEAR(Length(p - Vec3{0, 0, -1}), 0, 1e-6f);
  // XYZ: about x first ((0,1,0) -> (0,0,1)), then about y ((0,0,1) -> (1,0,0)).
  const Vec3 q = Mat3::EulerXyzDeg({90, 90, 0}) * Vec3{0, 1, 0};
  EXPECT_NEAR(Length(q - Vec3{1, 0, 0}), 0, 1e-6f);
  // Normals under non-uniform scale stay perpendicular to the surface.
  Transform s;
  s.scale = {1, 4, 1};
  const Vec3 a = s.Vector({1, -1, 0}), n = s.Normal(Normalize(Vec3{1, 1, 0}));
  EXPECT_NEAR(Dot(a, n), 0, 1e-6f);
}

}  // namespace
}  // namespace lcgi
