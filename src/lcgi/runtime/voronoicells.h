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

}  // namespace lcgi
