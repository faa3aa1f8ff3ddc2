// Cell clipping against Qhull's Delaunay dual (an independent algorithm) cell by cell, and
// against closed forms, on random, clustered, lattice (co-circular) and duplicate sites.
#include "lcgi/runtime/voronoicells.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <vector>

#include "lcgi/util/rng.h"
#include "lcgi/util/sampling.h"

namespace lcgi {
namespace {

constexpr double kPiD = std::numbers::pi;

VoronoiOptions Clipping() {
  VoronoiOptions o;
  o.algorithm = VoronoiAlgorithm::kClipping;
  return o;
}

void ExpectSameCells(const VoronoiAreas& clipped, const VoronoiAreas& qhull, double total) {
  ASSERT_EQ(clipped.area.size(), qhull.area.size());
  EXPECT_EQ(clipped.method, VoronoiMethod::kClipping);
  EXPECT_EQ(qhull.method, VoronoiMethod::kQhull);
  double sum = 0;
  for (size_t k = 0; k < clipped.area.size(); ++k) {
    EXPECT_NEAR(clipped.area[k], qhull.area[k], 1e-9 * total) << "site " << k;
    sum += clipped.area[k];
  }
  EXPECT_NEAR(sum, total, 1e-9 * total);
}

TEST(VoronoiCells, SphereEqualsQhull) {
  Rng rng(31);
  // Uniform; a dense cluster in a sparse background; a fine lattice patch (co-circular quads)
  // next to random sites, like the silhouette samples of the VPL update.
  std::vector<Vec3> uniform(3000), mixed;
  for (Vec3& s : uniform) s = UniformSphere(rng);
  for (int k = 0; k < 3000; ++k) {
    const Vec3 d = UniformSphere(rng);
    mixed.push_back(k % 2 ? d : Normalize(d * 0.1f + Vec3(0, 0.6f, 0.8f)));
  }
  for (int i = 0; i < 30; ++i)
    for (int j = 0; j < 30; ++j)
      mixed.push_back(Normalize(Vec3(0.9f, -0.3f + 0.01f * i, -0.3f + 0.01f * j)));
  for (const auto* sites : {&uniform, &mixed}) {
    const VoronoiAreas q = SphereVoronoiAreas(*sites);
    const VoronoiAreas c = SphereVoronoiAreas(*sites, Clipping());
    ExpectSameCells(c, q, 4 * kPiD);
  }
}

TEST(VoronoiCells, SphereClosedFormsAndDuplicates) {
  // Octahedron and cube: equal cells (all Voronoi vertices degenerate).
  const std::vector<Vec3> octa = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                  {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
  const VoronoiAreas a = SphereVoronoiAreas(octa, Clipping());
  EXPECT_EQ(a.method, VoronoiMethod::kClipping);
  for (double x : a.area) EXPECT_NEAR(x, 4 * kPiD / 6, 1e-12);
  std::vector<Vec3> cube;
  for (int i = 0; i < 8; ++i)
    cube.push_back({i & 1 ? 1.f : -1.f, i & 2 ? 1.f : -1.f, i & 4 ? 1.f : -1.f});
  const VoronoiAreas b = SphereVoronoiAreas(cube, Clipping());
  EXPECT_EQ(b.method, VoronoiMethod::kClipping);
  for (double x : b.area) EXPECT_NEAR(x, 4 * kPiD / 8, 1e-12);
  // Duplicates: the first one owns the cell, as with Qhull.
  Rng rng(8);
  std::vector<Vec3> dup(400);
  for (Vec3& s : dup) s = UniformSphere(rng);
  dup.push_back(dup[10]);
  dup.push_back(dup[10]);
  const VoronoiAreas d = SphereVoronoiAreas(dup, Clipping());
  EXPECT_EQ(d.method, VoronoiMethod::kClipping);
  EXPECT_GT(d.area[10], 0);
  EXPECT_EQ(d.area[400], 0);
  EXPECT_EQ(d.area[401], 0);
  dup.resize(400);
  const VoronoiAreas nd = SphereVoronoiAreas(dup);
  for (size_t k = 0; k < 400; ++k) EXPECT_NEAR(d.area[k], nd.area[k], 1e-9);
}

TEST(VoronoiCells, SphereOneSidedSitesFallBackToQhull) {
  // All sites within 30 degrees of +z: the far cells wrap round the sphere, beyond what the
  // gnomonic projection holds; the result must still be Qhull's.
  Rng rng(3);
  std::vector<Vec3> sites(200);
  for (Vec3& s : sites) {
    const float z = 1 - 0.134f * rng.NextFloat(), r = std::sqrt(1 - z * z);
    const float phi = 2 * kPi * rng.NextFloat();
    s = {r * std::cos(phi), r * std::sin(phi), z};
  }
  std::vector<double> area;
  std::vector<double> unit;
  for (const Vec3& s : sites) {
    const Vec3 u = Normalize(s);
    unit.insert(unit.end(), {u.x, u.y, u.z});
  }
  EXPECT_FALSE(ClipSphereCells(unit, area));
  const VoronoiAreas c = SphereVoronoiAreas(sites, Clipping());
  EXPECT_EQ(c.method, VoronoiMethod::kQhull);
  const VoronoiAreas q = SphereVoronoiAreas(sites);
  for (size_t k = 0; k < sites.size(); ++k) EXPECT_EQ(c.area[k], q.area[k]);
}

// A site ringed by many close neighbours has a cell of as many sides: the VPL update's VPL
// sites next to its fine silhouette samples (cornell at 300 VPLs had a cell of more than 64,
// which fell back to Qhull and took the VPL update from 7 ms to 50). 150 sites irregularly
// spaced on a circle about the site (every bisector then bounds its cell), random sites
// farther out.
TEST(VoronoiCells, ManySidedCellsAreClipped) {
  Rng rng(5);
  constexpr int kRing = 150;
  std::vector<Vec3> sphere = {{0, 0, 1}};
  std::vector<Point2> disc = {{0, 0}};
  for (int k = 0; k < kRing; ++k) {
    const double phi = 2 * kPiD * (k + 0.3 * rng.NextFloat()) / kRing;
    const double theta = 15 * kPiD / 180, r = 0.3;
    sphere.push_back(Vec3(static_cast<float>(std::sin(theta) * std::cos(phi)),
                          static_cast<float>(std::sin(theta) * std::sin(phi)),
                          static_cast<float>(std::cos(theta))));
    disc.push_back({r * std::cos(phi), r * std::sin(phi)});
  }
  while (sphere.size() < 2000) {
    const Vec3 d = UniformSphere(rng);
    if (d.z < std::cos(25 * kPiD / 180)) sphere.push_back(d);
  }
  while (disc.size() < 2000) {
    const double x = 2 * rng.NextFloat() - 1, y = 2 * rng.NextFloat() - 1;
    if (x * x + y * y <= 0.81 && x * x + y * y > 0.16) disc.push_back({x, y});
  }
  const VoronoiAreas cs = SphereVoronoiAreas(sphere, Clipping());
  ExpectSameCells(cs, SphereVoronoiAreas(sphere), 4 * kPiD);
  const VoronoiAreas cd = DiscVoronoiAreas(disc, 0.9, Clipping());
  ExpectSameCells(cd, DiscVoronoiAreas(disc, 0.9), kPiD * 0.81);
  // The ringed cells are polygons of 150 sides about the circles their bisectors touch, of
  // radius 7.5 degrees and 0.15.
  const double cap = 2 * kPiD * (1 - std::cos(7.5 * kPiD / 180));
  EXPECT_NEAR(cs.area[0], cap, 1e-3 * cap);
  EXPECT_NEAR(cd.area[0], kPiD * 0.15 * 0.15, 1e-3 * kPiD * 0.15 * 0.15);
}

TEST(VoronoiCells, DiscEqualsQhull) {
  Rng rng(41);
  std::vector<Point2> uniform, mixed;
  while (uniform.size() < 3000) {
    const double x = 2 * rng.NextFloat() - 1, y = 2 * rng.NextFloat() - 1;
    if (x * x + y * y <= 0.64) uniform.push_back({x, y});  // disc of radius 0.8
  }
  uniform.push_back({0.85, 0.1});  // outside the disc: clipped to what they own inside
  uniform.push_back({-1.5, 0.2});
  // A coarse lattice (cell centres) with a fine one in a band, plus random sites: the escape
  // and silhouette samples of the VPL update.
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j) {
      const double x = -0.8 + (i + 0.5) * 0.04, y = -0.8 + (j + 0.5) * 0.04;
      if (std::abs(x - 0.2) < 0.1)
        for (int a = 0; a < 4; ++a)
          for (int b = 0; b < 4; ++b)
            mixed.push_back({x - 0.02 + (a + 0.5) * 0.01, y - 0.02 + (b + 0.5) * 0.01});
      else if (x > 0.3)
        mixed.push_back({x, y});
    }
  while (mixed.size() < 5000) {
    const double x = 2 * rng.NextFloat() - 1, y = 2 * rng.NextFloat() - 1;
    if (x * x + y * y <= 0.64 && x < 0.1) mixed.push_back({x, y});
  }
  // Dense towards the rim, as a spot's disc sees the walls about it (sin of a uniform angle),
  // with sites on the rim, just outside it and at the centre: each cell starts cut by the
  // disc's tangent at its site's direction.
  std::vector<Point2> rim = {{0, 0}, {0.8, 0}, {0, -0.8}, {0.81, 0.05}, {-0.6, 0.6}};
  while (rim.size() < 4000) {
    const double theta = 1.57 * rng.NextFloat(), phi = 2 * kPiD * rng.NextFloat();
    rim.push_back({0.8 * std::sin(theta) * std::cos(phi), 0.8 * std::sin(theta) * std::sin(phi)});
  }
  for (const auto* sites : {&uniform, &mixed, &rim}) {
    const VoronoiAreas q = DiscVoronoiAreas(*sites, 0.8);
    const VoronoiAreas c = DiscVoronoiAreas(*sites, 0.8, Clipping());
    ExpectSameCells(c, q, kPiD * 0.64);
  }
}

// Cells started from the last frame's neighbours against the cells searched afresh and against
// Qhull, over 8 frames of sites of type P: small moves (a tenth of the spacing), a jump (frame
// 3: half the sites by about their spacing), a tenth leaving and as many coming with one site
// duplicated (frame 4), every key handed to the next site (frame 6: all hints wrong).
// move(p, step) moves a site, fresh() draws a new one; areas(sites, keys, kept, fresh, qhull)
// computes the three.
template <class P, class Move, class Fresh, class Areas>
void ExpectKeptCellsOverFrames(std::vector<P> sites, double spacing, double total, Move&& move,
                               Fresh&& fresh, Areas&& areas) {
  std::vector<uint32_t> keys(sites.size());
  for (size_t k = 0; k < keys.size(); ++k) keys[k] = static_cast<uint32_t>(k);
  auto nextKey = static_cast<uint32_t>(keys.size());
  CellHistory history;
  for (int frame = 0; frame < 8; ++frame) {
    if (frame == 3) {
      for (size_t k = 0; k < sites.size(); k += 2) sites[k] = move(sites[k], 2 * spacing);
    } else if (frame == 4) {
      for (size_t k = 0; k < sites.size(); k += 10) sites[k] = fresh(), keys[k] = nextKey++;
      sites.push_back(sites[7]), keys.push_back(nextKey++);
    } else if (frame == 6) {
      std::rotate(keys.begin(), keys.begin() + 1, keys.end());
    } else if (frame > 0) {
      for (P& p : sites) p = move(p, 0.1 * spacing);
    }
    std::vector<double> kept, searched, qhull;
    areas(sites, keys, history, kept, searched, qhull);
    ASSERT_EQ(kept.size(), sites.size()) << "frame " << frame;
    // From frame 4 on the last site may duplicate site 7 (until they move apart).
    const size_t n = sites.size();
    const bool dup = frame >= 4 && std::memcmp(&sites[7], &sites[n - 1], sizeof(P)) == 0;
    double sum = 0;
    for (size_t k = 0; k < n; ++k) {
      EXPECT_NEAR(kept[k], searched[k], 1e-12 * total) << "frame " << frame << " site " << k;
      if (!dup || (k != 7 && k != n - 1)) {  // Qhull may give the pair's cell to the other
        EXPECT_NEAR(kept[k], qhull[k], 1e-9 * total) << "frame " << frame << " site " << k;
      }
      sum += kept[k];
    }
    if (dup) {
      EXPECT_NEAR(kept[7] + kept[n - 1], qhull[7] + qhull[n - 1], 1e-9 * total);
      EXPECT_EQ(kept[7] == 0, kept[n - 1] != 0);
    }
    EXPECT_NEAR(sum, total, 1e-9 * total);
    const CellHistory::Stats& st = history.stats();
    EXPECT_EQ(st.clipped + st.searched, n);
    EXPECT_EQ(st.overlaps, 0) << "frame " << frame;  // the check alone found every wrong cell
    if (frame == 0) {
      EXPECT_EQ(st.searched, n);
    }
    // Small moves keep most cells (random sites have many short Voronoi edges).
    if (frame == 1 || frame == 2 || frame == 7) {
      EXPECT_GT(st.clipped, n / 2) << "frame " << frame;
    }
  }
}

TEST(VoronoiCells, DiscCellsFromTheLastFrameEqualSearchedCells) {
  Rng rng(43);
  auto randomInDisc = [&] {
    for (;;) {
      const double x = 2 * rng.NextFloat() - 1, y = 2 * rng.NextFloat() - 1;
      if (x * x + y * y <= 1) return Point2{0.8 * x, 0.8 * y};
    }
  };
  // Random sites, a lattice patch (co-circular quads) and a site outside the disc.
  std::vector<Point2> sites;
  while (sites.size() < 4000) sites.push_back(randomInDisc());
  for (int i = 0; i < 12; ++i)
    for (int j = 0; j < 12; ++j) sites.push_back({0.3 + 0.01 * i, -0.2 + 0.01 * j});
  sites.push_back({0.85, 0.1});
  ExpectKeptCellsOverFrames(
      sites, 0.02, kPiD * 0.64,
      [&](Point2 p, double step) {
        return Point2{p.x + step * (rng.NextFloat() - 0.5), p.y + step * (rng.NextFloat() - 0.5)};
      },
      randomInDisc,
      [](const std::vector<Point2>& p, const std::vector<uint32_t>& keys, CellHistory& history,
         std::vector<double>& kept, std::vector<double>& searched, std::vector<double>& qhull) {
        ASSERT_TRUE(ClipDiscCells(p, keys, 0.8, kept, history));
        ASSERT_TRUE(ClipDiscCells(p, 0.8, searched));
        qhull = DiscVoronoiAreas(p, 0.8).area;
      });
}

TEST(VoronoiCells, SphereCellsFromTheLastFrameEqualSearchedCells) {
  Rng rng(47);
  // Random directions and a fine lattice patch (co-circular quads).
  std::vector<Vec3> sites;
  while (sites.size() < 4000) sites.push_back(UniformSphere(rng));
  for (int i = 0; i < 12; ++i)
    for (int j = 0; j < 12; ++j)
      sites.push_back(Normalize(Vec3(0.9f, -0.1f + 0.01f * i, -0.1f + 0.01f * j)));
  ExpectKeptCellsOverFrames(
      sites, 0.03, 4 * kPiD,
      [&](Vec3 d, double step) {
        const Vec3 r(rng.NextFloat() - 0.5f, rng.NextFloat() - 0.5f, rng.NextFloat() - 0.5f);
        return Normalize(d + r * static_cast<float>(step));
      },
      [&] { return UniformSphere(rng); },
      [](const std::vector<Vec3>& d, const std::vector<uint32_t>& keys, CellHistory& history,
         std::vector<double>& kept, std::vector<double>& searched, std::vector<double>& qhull) {
        std::vector<double> xyz;  // normalised in double, as SphereVoronoiAreas does
        for (const Vec3& v : d) {
          const double x = v.x, y = v.y, z = v.z, inv = 1 / std::sqrt(x * x + y * y + z * z);
          xyz.insert(xyz.end(), {x * inv, y * inv, z * inv});
        }
        ASSERT_TRUE(ClipSphereCells(xyz, keys, kept, history));
        ASSERT_TRUE(ClipSphereCells(xyz, searched));
        qhull = SphereVoronoiAreas(d).area;
      });
}

TEST(VoronoiCells, DiscClosedFormsAndDuplicates) {
  // Three sites on a line: cuts at x = -0.25 and 0.25.
  const std::vector<Point2> line = {{-0.5, 0}, {0, 0}, {0.5, 0}};
  const VoronoiAreas l = DiscVoronoiAreas(line, 1, Clipping());
  EXPECT_EQ(l.method, VoronoiMethod::kClipping);
  const double side = std::acos(0.25) - 0.25 * std::sqrt(1 - 0.0625);
  EXPECT_NEAR(l.area[0], side, 1e-12);
  EXPECT_NEAR(l.area[1], kPiD - 2 * side, 1e-12);
  EXPECT_NEAR(l.area[2], side, 1e-12);
  // The centre of a regular octagon: the octagon of apothem 0.3.
  std::vector<Point2> octagon = {{0, 0}};
  for (int k = 0; k < 8; ++k)
    octagon.push_back({0.6 * std::cos(kPiD * k / 4), 0.6 * std::sin(kPiD * k / 4)});
  const VoronoiAreas o = DiscVoronoiAreas(octagon, 1, Clipping());
  EXPECT_NEAR(o.area[0], 8 * 0.3 * 0.3 * std::tan(kPiD / 8), 1e-12);
  for (int k = 2; k < 9; ++k) EXPECT_NEAR(o.area[k], o.area[1], 1e-12);
  // A square lattice: interior cells are the lattice squares.
  std::vector<Point2> grid;
  for (int i = -6; i <= 6; ++i)
    for (int j = -6; j <= 6; ++j) grid.push_back({0.1 * i, 0.1 * j});
  const VoronoiAreas g = DiscVoronoiAreas(grid, 1, Clipping());
  EXPECT_NEAR(g.area[6 * 13 + 6], 0.01, 1e-12);  // the centre
  // Exact and near duplicates.
  const std::vector<Point2> dup = {
      {0.1, 0.1}, {0.1, 0.1}, {0.1, 0.1 + 1e-13}, {-0.5, 0.2}, {0.3, -0.6}};
  const VoronoiAreas d = DiscVoronoiAreas(dup, 1, Clipping());
  EXPECT_EQ(d.method, VoronoiMethod::kClipping);
  EXPECT_EQ(d.area[1], 0);
  const std::vector<Point2> nodup = {{0.1, 0.1}, {-0.5, 0.2}, {0.3, -0.6}};
  const VoronoiAreas nd = DiscVoronoiAreas(nodup, 1);
  EXPECT_NEAR(d.area[0] + d.area[2], nd.area[0], 1e-9);
  EXPECT_NEAR(d.area[3], nd.area[1], 1e-9);
}

}  // namespace
}  // namespace lcgi
