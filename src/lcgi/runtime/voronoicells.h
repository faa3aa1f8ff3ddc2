// Voronoi cell areas by clipping each cell on its own (the cell-based approach of Voro++,
// Rycroft 2009, "Voro++: a three-dimensional Voronoi cell library in C++"): for every site, a
// convex polygon that contains its cell is cut by the bisectors of the sites met in rings of
// cells of a uniform grid around it, until no unvisited site can reach the polygon (every
// unvisited site is at least twice as far from the site as the polygon's farthest vertex).
// Each cell is exact (the same cell as the Delaunay dual of Qhull) and independent of the
// others, so the cells are computed in parallel with no merging step.
// - Disc: the polygon starts as the square around the disc cut by the disc's tangent at the
//   site's direction (so that a cell at the rim starts small); the area of the clipped cell
//   inside the disc is the exact circle-polygon intersection (CirclePolygonArea).
// - Sphere: cells are clipped in the gnomonic projection onto the tangent plane at the site
//   (great circles map to lines, the bisector plane of unit sites s and t is the line
//   u (t1.t) + v (t2.t) <= |s - t|^2 / 2 in the tangent frame (t1, t2)); the area is the fan of
//   spherical triangles from the site (Van Oosterom and Strackee 1983), summed as the argument
//   of one complex product (one atan2 per cell). A cell that reaches 83 degrees from its site
//   (sparse or one-sided sites) cannot be represented: the whole computation then reports
//   failure and the caller uses Qhull.
// Exact duplicates: the first of them (lowest index) gets the cell, the others 0, as with Qhull.
// From frame to frame (CellHistory): each cell is first clipped by its last frame's
// neighbours alone and the cells are checked against each other; a vertex inside the disc must
// be a vertex of all three cells that meet there (why that makes them exact: the .cpp). Only the
// cells that fail are searched in the grid.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "lcgi/runtime/voronoi.h"

namespace lcgi {

/// Spherical Voronoi cell areas (sr) of unit vectors given as interleaved double xyz (length
/// 3 n, |v| = 1 to rounding). Fills area (size n) and returns true; false when some cell is too
/// large for the gnomonic projection or has too many vertices (area is then unspecified).
/// Only the cells of the sites with index < needed are computed (the others bound them and
/// get area 0).
[[nodiscard]] bool ClipSphereCells(std::span<const double> unitXyz, std::vector<double>& area,
                                   size_t needed = SIZE_MAX);

/// Areas of the Voronoi cells of the points clipped to the disc of the given radius about the
/// origin (the points may lie outside the disc). Returns false only for a degenerate cell with
/// too many vertices (area is then unspecified). Only the cells of the sites with index <
/// needed are computed (the others get area 0).
[[nodiscard]] bool ClipDiscCells(std::span<const Point2> points, double radius,
                                 std::vector<double>& area, size_t needed = SIZE_MAX);

/// The neighbours of the cells of the last diagram, by site key, from which the cells of the
/// next diagram of similar sites (the next frame's, after the light moved) start.
class CellHistory {
 public:
  /// What the last call did.
  struct Stats {
    size_t clipped = 0;   ///< cells clipped only by their last neighbours and checked
    size_t searched = 0;  ///< cells searched in the grid (no history, or the check failed)
    int rounds = 0;       ///< rounds of checks that found cells to search
    /// Times the cells passed the check but their areas summed to more than the domain's (a
    /// gap in the check; every clipped cell is then searched): 0 unless something is wrong.
    int overlaps = 0;
  };
  void Clear() {
    begin_.clear();
    count_.clear();
    neighbours_.clear();
    stats_ = {};
  }
  [[nodiscard]] bool Empty() const { return begin_.empty(); }
  /// The keys of the last diagram's neighbours of the site with this key (none if unknown).
  [[nodiscard]] std::span<const uint32_t> Neighbours(uint32_t key) const {
    if (key >= begin_.size()) return {};
    return std::span<const uint32_t>(neighbours_).subspan(begin_[key], count_[key]);
  }
  [[nodiscard]] const Stats& stats() const { return stats_; }

 private:
  friend struct CellHistoryAccess;
  std::vector<uint32_t> begin_, count_;  ///< per key: its range of neighbours_ (0 if unknown)
  std::vector<uint32_t> neighbours_;     ///< neighbours' keys, in the last call's grid order
  Stats stats_;
};

/// ClipDiscCells for all sites, each cell first clipped only by the bisectors of the sites
/// (matched by key: one unique key per site) that were its neighbours in history's last call,
/// then all cells checked against each other (see the .cpp): the cells that fail the check, or
/// have no history, are searched in the grid. The same cells to rounding; history then holds
/// this call's neighbours. Much faster when few neighbours changed.
[[nodiscard]] bool ClipDiscCells(std::span<const Point2> points, std::span<const uint32_t> keys,
                                 double radius, std::vector<double>& area, CellHistory& history);

/// ClipSphereCells for all sites from the last call's neighbours, as the ClipDiscCells above.
[[nodiscard]] bool ClipSphereCells(std::span<const double> unitXyz, std::span<const uint32_t> keys,
                                   std::vector<double>& area, CellHistory& history);

}  // namespace lcgi
