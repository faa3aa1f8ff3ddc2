// Voronoi cell areas of sites on the unit sphere and in a disc: the solid-angle measure behind
// the VPL energy update (thesis §3.4, after Laine et al. 2007, "Incremental Instant Radiosity").
// Two algorithms (VoronoiOptions::algorithm):
// - Qhull (reentrant libqhull_r): on the sphere the Delaunay triangulation is the convex hull of
//   the unit vectors, in the plane it is Qhull's lifted-paraboloid Delaunay ('d'). Measured on
//   this machine: about 6-9 us of CPU per site whatever the options ('Qt', 'Qz', 'Q3 Q5 Q8' change
//   it by +-15%), i.e. 40 ms at 6.5k and 0.6 s at 65k sites: too slow for a frame.
// - Cell clipping (voronoicells.h): every cell clipped on its own by its grid neighbours'
//   bisectors, exact and parallel, about 1.1 (disc) and 1.7 (sphere) us of CPU per site; falls
//   back to Qhull when a cell is too large for it (sites on one side of the sphere only).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "lcgi/util/math.h"

namespace lcgi {

/// A point in the plane, double precision.
struct Point2 {
  double x = 0, y = 0;
};

/// How a set of cell areas was computed.
enum class VoronoiMethod : uint8_t {
  kNone,      ///< no sites
  kExact,     ///< closed form (one site, or all sites on one circle of the sphere)
  kQhull,     ///< Qhull with its default facet merging
  kJoggle,    ///< Qhull with joggled input ('QJ'), after the default run failed
  kSampling,  ///< dense stratified samples assigned to their nearest site (last resort)
  kClipping,  ///< each cell clipped on its own (voronoicells.h)
};

/// Which algorithm to try first (both are exact; see the file comment).
enum class VoronoiAlgorithm : uint8_t {
  kQhull,     ///< Qhull, then Qhull with joggle, then dense sampling
  kClipping,  ///< per-cell clipping, then the Qhull chain when a cell does not fit it
};

class CellHistory;

/// Options of the Voronoi area computations.
struct VoronoiOptions {
  /// Samples of the dense nearest-site assignment used when Qhull fails (the count is lowered
  /// for very many sites so that samples x sites stays below about 2e8).
  int fallbackSamples = 1 << 18;
  /// For tests: skip Qhull and use the dense sampling assignment.
  bool forceSampling = false;
  /// Parallel Qhull runs over slabs of the domain (each exact for the cells it keeps, checked;
  /// one global run when a check fails): 0 = automatic (one per thread from 20000 sites on),
  /// 1 = always one run, k = k slabs (at most one per 1000 sites).
  int slabs = 0;
  /// The algorithm tried first.
  VoronoiAlgorithm algorithm = VoronoiAlgorithm::kQhull;
  /// Only the first cellsNeeded sites need their areas; the others only bound those cells.
  /// Clipping then computes just those cells (the others' areas are 0, and the areas sum to
  /// the domain's area minus the others' share); Qhull computes all anyway.
  size_t cellsNeeded = SIZE_MAX;
  /// Cells by clipping only: the last call's cells' neighbours (voronoicells.h), which
  /// start this call's cells and are replaced by them, and one unique key per input site that
  /// names the same site from call to call. All cells are then computed (cellsNeeded is
  /// ignored); the same areas to rounding.
  CellHistory* history = nullptr;
  std::span<const uint32_t> keys;
  /// The history is used only when at least this share of the valid sites' cells is needed
  /// (it computes them all, a search only the needed ones: with a light that sees few VPLs
  /// among its escape samples the search is cheaper); else the cells are searched and the
  /// history emptied.
  double keptMinNeeded = 0.5;
};

/// Cell areas and how they were obtained.
struct VoronoiAreas {
  std::vector<double> area;  ///< per input site; sr on the sphere, units^2 in the disc
  VoronoiMethod method = VoronoiMethod::kNone;
  int slabs = 1;       ///< parallel Qhull runs that produced the areas
  double qhullMs = 0;  ///< for benchmarks: CPU time inside qh_new_qhull, summed over the runs
};

/// Areas (sr) of the spherical Voronoi cells of the given directions (normalised here; zero or
/// non-finite directions get area 0). The areas sum to 4 pi whenever there is a valid site.
/// Voronoi vertices are the outward facet normals of the convex hull of the unit vectors; a
/// cell's area is a fan of spherical triangles around its site (Van Oosterom and Strackee 1983).
/// Exact duplicates share nothing: one of them gets the cell, the others 0.
[[nodiscard]] VoronoiAreas SphereVoronoiAreas(std::span<const Vec3> directions,
                                              const VoronoiOptions& options = {});

/// Areas of the Voronoi cells of the given points clipped to the disc of the given radius about
/// the origin (exact circle-polygon intersection). Far ghost sites (radius 4x) bound every cell
/// and never claim disc area, so the areas sum to pi radius^2 whenever there is a valid site.
/// Sites outside the disc are allowed (their cells are clipped like any other).
[[nodiscard]] VoronoiAreas DiscVoronoiAreas(std::span<const Point2> points, double radius,
                                            const VoronoiOptions& options = {});

/// Area of the intersection of a simple polygon (either orientation, vertices in order) with
/// the disc of the given radius about the origin; positive.
[[nodiscard]] double CirclePolygonArea(std::span<const Point2> polygon, double radius);

/// Stratified unit directions over the whole sphere: the spherical Fibonacci lattice of n points.
[[nodiscard]] Vec3 FibonacciSphere(int i, int n);
/// Stratified points in the disc of the given radius: Vogel's sunflower spiral of n points.
[[nodiscard]] Point2 SunflowerDisc(int i, int n, double radius);

}  // namespace lcgi
