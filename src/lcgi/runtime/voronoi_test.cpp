// Voronoi areas against closed forms and an independent dense nearest-site assignment.
#include "lcgi/runtime/voronoi.h"
#include "lcgi/runtime/voronoicells.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "lcgi/util/rng.h"
#include "lcgi/util/sampling.h"

namespace lcgi {
namespace {

constexpr double kPiD = std::numbers::pi;

double Sum(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s;
}

void ExpectAllFinite(const VoronoiAreas& a) {
  for (double x : a.area) {
    EXPECT_TRUE(std::isfinite(x));
    EXPECT_GE(x, 0);
  }
}

// Independent reference: a fine regular (theta, phi) grid of cells on the sphere, each cell's
// exact area (2 pi / nphi)(cos t0 - cos t1) given to the site nearest to its centre.
std::vector<double> SphereReference(const std::vector<Vec3>& sites, int ntheta) {
  const int nphi = 2 * ntheta;
  std::vector<double> area(sites.size(), 0.0);
  std::vector<Vec3> unit(sites.size());
  for (size_t k = 0; k < sites.size(); ++k) unit[k] = Normalize(sites[k]);
  for (int a = 0; a < ntheta; ++a) {
    const double t0 = kPiD * a / ntheta, t1 = kPiD * (a + 1) / ntheta, tc = 0.5 * (t0 + t1);
    const double cellArea = 2 * kPiD / nphi * (std::cos(t0) - std::cos(t1));
    for (int b = 0; b < nphi; ++b) {
      const double pc = 2 * kPiD * (b + 0.5) / nphi;
      const double x = std::sin(tc) * std::cos(pc), y = std::sin(tc) * std::sin(pc),
                   z = std::cos(tc);
      double best = -2;
      size_t arg = 0;
      for (size_t k = 0; k < sites.size(); ++k) {
        const Vec3 s = unit[k];
        const double c = x * s.x + y * s.y + z * s.z;
        if (c > best) best = c, arg = k;
      }
      area[arg] += cellArea;
    }
  }
  return area;
}

// Independent reference in the disc: a fine square grid, cells inside the disc only.
// count points uniform in the disc of the given radius about the origin (rejection sampling).
std::vector<Point2> PointsInDisc(Rng& rng, size_t count, double radius) {
  std::vector<Point2> points;
  while (points.size() < count) {
    const double x = 2 * rng.NextFloat() - 1, y = 2 * rng.NextFloat() - 1;
    if (x * x + y * y <= radius * radius) points.push_back({x, y});
  }
  return points;
}

std::vector<double> DiscReference(const std::vector<Point2>& sites, double radius, int n) {
  std::vector<double> area(sites.size(), 0.0);
  const double h = 2 * radius / n;
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b) {
      const double x = -radius + (a + 0.5) * h, y = -radius + (b + 0.5) * h;
      if (x * x + y * y > radius * radius) continue;
      double best = 1e300;
      size_t arg = 0;
      for (size_t k = 0; k < sites.size(); ++k) {
        const double d = (x - sites[k].x) * (x - sites[k].x) + (y - sites[k].y) * (y - sites[k].y);
        if (d < best) best = d, arg = k;
      }
      area[arg] += h * h;
    }
  return area;
}

TEST(Voronoi, CirclePolygonAreaClosedForms) {
  // A square inside the disc, a square containing it, a half-plane cut, a square corner.
  const std::vector<Point2> inner = {{-0.5, -0.5}, {0.5, -0.5}, {0.5, 0.5}, {-0.5, 0.5}};
  EXPECT_NEAR(CirclePolygonArea(inner, 1), 1.0, 1e-12);
  const std::vector<Point2> outer = {{-3, -3}, {3, -3}, {3, 3}, {-3, 3}};
  EXPECT_NEAR(CirclePolygonArea(outer, 1), kPiD, 1e-12);
  const std::vector<Point2> upper = {{-3, 0}, {3, 0}, {3, 3}, {-3, 3}};
  EXPECT_NEAR(CirclePolygonArea(upper, 2), 2 * kPiD, 1e-12);
  const std::vector<Point2> quadrant = {{0, 0}, {5, 0}, {5, 5}, {0, 5}};
  EXPECT_NEAR(CirclePolygonArea(quadrant, 1), kPiD / 4, 1e-12);
  // Clockwise order gives the same (positive) area.
  const std::vector<Point2> cw = {{0, 5}, {5, 5}, {5, 0}, {0, 0}};
  EXPECT_NEAR(CirclePolygonArea(cw, 1), kPiD / 4, 1e-12);
  // A chord: the strip y > 0.5 of the unit disc has area acos(0.5) - 0.5 sqrt(0.75).
  const std::vector<Point2> cap = {{-2, 0.5}, {2, 0.5}, {2, 2}, {-2, 2}};
  EXPECT_NEAR(CirclePolygonArea(cap, 1), std::acos(0.5) - 0.5 * std::sqrt(0.75), 1e-12);
}

TEST(Voronoi, SphereAreasMatchNearestSiteAssignment) {
  Rng rng(7);
  std::vector<Vec3> sites(150);
  for (Vec3& s : sites) s = UniformSphere(rng);
  const VoronoiAreas a = SphereVoronoiAreas(sites);
  EXPECT_EQ(a.method, VoronoiMethod::kQhull);
  EXPECT_NEAR(Sum(a.area), 4 * kPiD, 1e-9);
  const std::vector<double> ref = SphereReference(sites, 600);
  for (size_t k = 0; k < sites.size(); ++k)
    EXPECT_NEAR(a.area[k], ref[k], 0.02 * ref[k] + 1e-4) << "site " << k;
}

TEST(Voronoi, SphereAreasOfClusteredSitesInOneHemisphere) {
  // All sites within 30 degrees of +z: the far cells are huge and reach round the sphere.
  Rng rng(3);
  std::vector<Vec3> sites(60);
  for (Vec3& s : sites) {
    const float z = 1 - 0.134f * rng.NextFloat(), r = std::sqrt(1 - z * z);
    const float phi = 2 * kPi * rng.NextFloat();
    s = {r * std::cos(phi), r * std::sin(phi), z};
  }
  const VoronoiAreas a = SphereVoronoiAreas(sites);
  EXPECT_NEAR(Sum(a.area), 4 * kPiD, 1e-9);
  const std::vector<double> ref = SphereReference(sites, 600);
  for (size_t k = 0; k < sites.size(); ++k)
    EXPECT_NEAR(a.area[k], ref[k], 0.02 * ref[k] + 2e-4) << "site " << k;
}

TEST(Voronoi, SpherePlatonicSolidsHaveEqualCells) {
  // Octahedron and cube vertices: highly degenerate (every facet co-circular).
  const std::vector<Vec3> octa = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                  {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
  const VoronoiAreas a = SphereVoronoiAreas(octa);
  for (double x : a.area) EXPECT_NEAR(x, 4 * kPiD / 6, 1e-9);
  std::vector<Vec3> cube;
  for (int i = 0; i < 8; ++i)
    cube.push_back({i & 1 ? 1.f : -1.f, i & 2 ? 1.f : -1.f, i & 4 ? 1.f : -1.f});
  const VoronoiAreas b = SphereVoronoiAreas(cube);
  for (double x : b.area) EXPECT_NEAR(x, 4 * kPiD / 8, 1e-9);
}

TEST(Voronoi, SphereDegenerateInputs) {
  EXPECT_TRUE(SphereVoronoiAreas({}).area.empty());
  const std::vector<Vec3> one = {{0, 0, 2}};
  EXPECT_NEAR(SphereVoronoiAreas(one).area[0], 4 * kPiD, 1e-12);
  // Two sites: each gets a hemisphere, whatever their angle.
  const std::vector<Vec3> two = {{0, 0, 1}, {0.1f, 0, 1}};
  for (double x : SphereVoronoiAreas(two).area) EXPECT_NEAR(x, 2 * kPiD, 1e-9);
  // Three sites on the equator at 0, 90 and 180 degrees: lunes bounded by the bisectors at 45,
  // 135 and 270 degrees, of dihedral angles 135, 90 and 135 degrees (area 2 x angle).
  const std::vector<Vec3> three = {{1, 0, 0}, {0, 1, 0}, {-1, 0, 0}};
  const VoronoiAreas t = SphereVoronoiAreas(three);
  EXPECT_NEAR(t.area[0], 1.5 * kPiD, 1e-9);
  EXPECT_NEAR(t.area[1], kPiD, 1e-9);
  EXPECT_NEAR(t.area[2], 1.5 * kPiD, 1e-9);
  // Five sites on a small circle (coplanar, not through the origin): equal lunes.
  std::vector<Vec3> ring;
  for (int k = 0; k < 5; ++k)
    ring.push_back({0.5f * std::cos(2 * kPi * k / 5), 0.5f * std::sin(2 * kPi * k / 5), 0.8f});
  for (double x : SphereVoronoiAreas(ring).area) EXPECT_NEAR(x, 4 * kPiD / 5, 1e-4);
  // Duplicates, zero and non-finite directions.
  std::vector<Vec3> dup = {{0, 0, 1}, {0, 0, 1},         {1, 0, 0},    {0, 1, 0},
                           {0, 0, 0}, {kInfinity, 0, 0}, {-1, -1, -1}, {-1, -1, -1.000001f}};
  const VoronoiAreas d = SphereVoronoiAreas(dup);
  ExpectAllFinite(d);
  EXPECT_NEAR(Sum(d.area), 4 * kPiD, 1e-9);
  EXPECT_EQ(d.area[4], 0);
  EXPECT_EQ(d.area[5], 0);
  // The duplicate pair together owns the cell of one site at +z (the other sites' cells are
  // unchanged): compare with the same set without the duplicates.
  const std::vector<Vec3> nodup = {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}, {-1, -1, -1}};
  const VoronoiAreas nd = SphereVoronoiAreas(nodup);
  EXPECT_NEAR(d.area[0] + d.area[1], nd.area[0], 1e-4);
  EXPECT_NEAR(d.area[6] + d.area[7], nd.area[3], 1e-4);
}

TEST(Voronoi, SphereSamplingFallbackAgrees) {
  Rng rng(11);
  std::vector<Vec3> sites(40);
  for (Vec3& s : sites) s = UniformSphere(rng);
  const VoronoiAreas exact = SphereVoronoiAreas(sites);
  VoronoiOptions o;
  o.forceSampling = true;
  const VoronoiAreas sampled = SphereVoronoiAreas(sites, o);
  EXPECT_EQ(sampled.method, VoronoiMethod::kSampling);
  EXPECT_NEAR(Sum(sampled.area), 4 * kPiD, 1e-9);
  for (size_t k = 0; k < sites.size(); ++k)
    EXPECT_NEAR(sampled.area[k], exact.area[k], 0.01 * exact.area[k] + 1e-3);
}

TEST(Voronoi, DiscAreasMatchNearestSiteAssignment) {
  Rng rng(5);
  std::vector<Point2> sites = PointsInDisc(rng, 120, 0.7);
  sites.push_back({0.69, 0.3});  // a few just outside the disc: clipped to what they own inside
  sites.push_back({-0.8, 0.1});
  const VoronoiAreas a = DiscVoronoiAreas(sites, 0.7);
  EXPECT_EQ(a.method, VoronoiMethod::kQhull);
  EXPECT_NEAR(Sum(a.area), kPiD * 0.49, 1e-9);
  const std::vector<double> ref = DiscReference(sites, 0.7, 1400);
  for (size_t k = 0; k < sites.size(); ++k)
    EXPECT_NEAR(a.area[k], ref[k], 0.02 * ref[k] + 2e-5) << "site " << k;
}

// With a cell history, the cells start from it only when at least keptMinNeeded of them are
// needed (it computes them all, a search only the needed ones); otherwise they are searched and
// the history is emptied. The areas are the search's either way.
TEST(Voronoi, HistoryOnlyWhereMostCellsAreNeeded) {
  Rng rng(9);
  std::vector<Point2> sites = PointsInDisc(rng, 400, 0.8);
  std::vector<uint32_t> keys(sites.size());
  for (size_t k = 0; k < keys.size(); ++k) keys[k] = static_cast<uint32_t>(k);
  for (const size_t needed : {size_t{100}, size_t{300}}) {
    VoronoiOptions plain;
    plain.algorithm = VoronoiAlgorithm::kClipping;
    plain.cellsNeeded = needed;
    CellHistory history;
    VoronoiOptions kept = plain;
    kept.history = &history;
    kept.keys = keys;
    for (int frame = 0; frame < 3; ++frame) {
      for (Point2& p : sites) p.x += 1e-4, p.y -= 5e-5;  // the light moved a little
      const VoronoiAreas a = DiscVoronoiAreas(sites, 0.8, kept);
      const VoronoiAreas b = DiscVoronoiAreas(sites, 0.8, plain);
      EXPECT_EQ(a.method, VoronoiMethod::kClipping);
      for (size_t k = 0; k < needed; ++k) EXPECT_NEAR(a.area[k], b.area[k], 1e-12) << k;
      EXPECT_EQ(history.Empty(), needed < 200) << needed << " " << frame;
      if (frame > 0 && needed >= 200) {
        EXPECT_GT(history.stats().clipped, sites.size() / 2);
      }
    }
  }
}

TEST(Voronoi, DiscDegenerateInputs) {
  EXPECT_TRUE(DiscVoronoiAreas({}, 1).area.empty());
  const std::vector<Point2> one = {{0.3, 0.2}};
  EXPECT_NEAR(DiscVoronoiAreas(one, 1).area[0], kPiD, 1e-12);
  // Two sites symmetric about the origin: half discs.
  const std::vector<Point2> two = {{-0.4, 0}, {0.4, 0}};
  for (double x : DiscVoronoiAreas(two, 1).area) EXPECT_NEAR(x, kPiD / 2, 1e-9);
  // Three sites on a line through the centre at -0.5, 0, 0.5: cut at x = -0.25 and 0.25.
  const std::vector<Point2> line = {{-0.5, 0}, {0, 0}, {0.5, 0}};
  const VoronoiAreas l = DiscVoronoiAreas(line, 1);
  const double side = std::acos(0.25) - 0.25 * std::sqrt(1 - 0.0625);
  EXPECT_NEAR(l.area[0], side, 1e-9);
  EXPECT_NEAR(l.area[1], kPiD - 2 * side, 1e-9);
  EXPECT_NEAR(l.area[2], side, 1e-9);
  // Co-circular: a regular octagon about the centre, and the centre; four quadrants of a grid.
  std::vector<Point2> octagon = {{0, 0}};
  for (int k = 0; k < 8; ++k)
    octagon.push_back({0.6 * std::cos(kPiD * k / 4), 0.6 * std::sin(kPiD * k / 4)});
  const VoronoiAreas o = DiscVoronoiAreas(octagon, 1);
  for (int k = 2; k < 9; ++k) EXPECT_NEAR(o.area[k], o.area[1], 1e-9);
  EXPECT_NEAR(Sum(o.area), kPiD, 1e-9);
  // The centre's cell: the regular octagon with apothem 0.3.
  EXPECT_NEAR(o.area[0], 8 * 0.3 * 0.3 * std::tan(kPiD / 8), 1e-9);
  std::vector<Point2> grid;
  for (int i = -3; i <= 3; ++i)
    for (int j = -3; j <= 3; ++j) grid.push_back({0.25 * i, 0.25 * j});
  const VoronoiAreas g = DiscVoronoiAreas(grid, 1);
  EXPECT_NEAR(Sum(g.area), kPiD, 1e-9);
  const std::vector<double> gref = DiscReference(grid, 1, 1000);
  for (size_t k = 0; k < grid.size(); ++k) EXPECT_NEAR(g.area[k], gref[k], 2e-3);
  // Duplicates, near-duplicates and non-finite points.
  const std::vector<Point2> dup = {{0.1, 0.1},  {0.1, 0.1},        {0.1, 0.1 + 1e-13},
                                   {-0.5, 0.2}, {std::nan(""), 0}, {0.3, -0.6}};
  const VoronoiAreas d = DiscVoronoiAreas(dup, 1);
  ExpectAllFinite(d);
  EXPECT_NEAR(Sum(d.area), kPiD, 1e-9);
  EXPECT_EQ(d.area[4], 0);
  const std::vector<Point2> nodup = {{0.1, 0.1}, {-0.5, 0.2}, {0.3, -0.6}};
  const VoronoiAreas nd = DiscVoronoiAreas(nodup, 1);
  EXPECT_NEAR(d.area[0] + d.area[1] + d.area[2], nd.area[0], 1e-6);
  EXPECT_NEAR(d.area[3], nd.area[1], 1e-6);
}

TEST(Voronoi, DiscSamplingFallbackAgrees) {
  Rng rng(13);
  const std::vector<Point2> sites = PointsInDisc(rng, 30, 1);
  const VoronoiAreas exact = DiscVoronoiAreas(sites, 1);
  VoronoiOptions o;
  o.forceSampling = true;
  const VoronoiAreas sampled = DiscVoronoiAreas(sites, 1, o);
  EXPECT_EQ(sampled.method, VoronoiMethod::kSampling);
  for (size_t k = 0; k < sites.size(); ++k)
    EXPECT_NEAR(sampled.area[k], exact.area[k], 0.01 * exact.area[k] + 1e-3);
}

TEST(Voronoi, ParallelSlabsEqualOneRun) {
  // Non-uniform sites (dense cluster + sparse rest) so that some slabs' margins are tested.
  Rng rng(21);
  std::vector<Vec3> sphere(12000);
  for (size_t k = 0; k < sphere.size(); ++k) {
    sphere[k] = UniformSphere(rng);
    if (k % 3 == 0) sphere[k] = Normalize(sphere[k] * 0.2f + Vec3(0.3f, 0.2f, 0.9f));
  }
  std::vector<Point2> disc;
  while (disc.size() < 12000) {
    const double x = 2 * rng.NextFloat() - 1, y = 2 * rng.NextFloat() - 1;
    if (x * x + y * y <= 1)
      disc.push_back(disc.size() % 3 ? Point2{x, y} : Point2{0.3 * x + 0.5, 0.3 * y});
  }
  VoronoiOptions one, four;
  one.slabs = 1;
  four.slabs = 4;
  const VoronoiAreas s1 = SphereVoronoiAreas(sphere, one), s4 = SphereVoronoiAreas(sphere, four);
  const VoronoiAreas d1 = DiscVoronoiAreas(disc, 1, one), d4 = DiscVoronoiAreas(disc, 1, four);
  EXPECT_EQ(s4.method, VoronoiMethod::kQhull);
  EXPECT_EQ(d4.method, VoronoiMethod::kQhull);
  EXPECT_EQ(s4.slabs, 4);  // the slab runs passed their coverage checks
  EXPECT_EQ(d4.slabs, 4);
  EXPECT_EQ(s1.slabs, 1);
  for (size_t k = 0; k < sphere.size(); ++k)
    EXPECT_NEAR(s4.area[k], s1.area[k], 1e-9 * (1 + s1.area[k]));
  for (size_t k = 0; k < disc.size(); ++k)
    EXPECT_NEAR(d4.area[k], d1.area[k], 1e-9 * (1 + d1.area[k]));
}

}  // namespace
}  // namespace lcgi
