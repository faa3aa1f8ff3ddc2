// Point-set lookup (thesis §3.3): the irradiance stored at the sparse point set is read back at
// any surface position, by nearest point (for difference images, §5.3) or by Shepard
// interpolation (Shepard 1968, the inverse-distance weights with compact support of Franke and
// Nielson 1980: w = ((R - d) / (R d))^2), in a uniform 3D grid as in the thesis.
//
// Interpolation radius: every point carries the Poisson-disc radius r it was accepted with
// (SurfacePoint::radius, the minimum distance to its neighbours), so its influence radius is
// R = radiusScale * r (default 2.5: about 8-12 neighbours of a maximal Poisson-disc set have
// positive weight). Points without a radius (<= 0) take the distance to their nearest neighbour.
//
// Light must not leak through thin walls: a point contributes only when
// - its normal agrees with the receiver's, dot(n_j, n) > minNormalDot (weighted by
//   dot(n_j, n)^normalExponent), and
// - it does not lie behind the receiver's tangent plane, dot(n, p_j - p) >= -planeSlope d, and
//   the receiver does not lie behind its tangent plane, dot(n_j, p - p_j) >= -planeSlope d
//   (the slope tolerates curvature: surfaces with curvature radius above about 2 R pass).
// When no point has a positive weight the nearest point with an agreeing normal (within
// fallbackScale * R_max) is used, and black when there is none.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "lcgi/precompute/surfacepoint.h"
#include "lcgi/runtime/pointgrid.h"
#include "lcgi/util/math.h"

namespace lcgi {

/// Options of the point-set lookup.
struct PointSetOptions {
  float radiusScale = 2.5f;   ///< interpolation radius R_j = radiusScale * points[j].radius
  float minNormalDot = 0.5f;  ///< normals must agree better than this (cos 60 degrees)
  float normalExponent = 2;   ///< weight factor dot(n_j, n)^normalExponent
  float planeSlope = 0.25f;   ///< tangent-plane test tolerance (see the file comment)
  float fallbackScale = 4;    ///< fallback nearest search radius, in units of the largest R
  /// Interpolation grid cell size, in units of the 75th percentile of R: smaller cells mean
  /// fewer candidates per query but more list entries (memory).
  float cellScale = 1.5f;
};

/// The point set in a uniform grid. Queries are const and thread-safe.
class PointSet {
 public:
  PointSet() = default;
  explicit PointSet(std::span<const SurfacePoint> points, const PointSetOptions& options = {});

  /// Index of the point nearest to p whose normal agrees with n (dot > minNormalDot), or -1
  /// when there is none (exact search, not limited in distance).
  [[nodiscard]] int Nearest(Vec3 p, Vec3 n) const;

  /// Shepard interpolation of per-point values (indexed like the build points; e.g. irradiance,
  /// W/m^2, RGB) at surface point p with unit normal n. Exactly values[j] at a point j (with an
  /// agreeing normal).
  [[nodiscard]] Rgb Interpolate(Vec3 p, Vec3 n, std::span<const Rgb> values) const;

  /// Per-point values laid out as the interpolation grid reads them (one copy per grid entry,
  /// in the order of the cells' lists): made by Layout, once per frame.
  struct GridValues {
    std::vector<float> r, g, b;        ///< per grid entry, then kPad zeros
    std::span<const Rgb> values;       ///< the values as given, indexed like the build points
    const PointSet* layout = nullptr;  ///< the point set that laid them out
  };
  /// Lays out per-point values (indexed like the build points; they must outlive the result).
  [[nodiscard]] GridValues Layout(std::span<const Rgb> values) const;
  /// The same into out, reusing its memory (a frame loop: no fresh pages to fault in).
  void Layout(std::span<const Rgb> values, GridValues& out) const;
  /// Interpolate(p, n, values.values), faster: the candidates' values are read in order, and
  /// the candidates are weighed and summed 16 at a time with AVX-512, 8 with AVX2 (the sums'
  /// rounding differs from the other form's). Black for values laid out by another PointSet (or by
  /// this one before it was moved or copied).
  [[nodiscard]] Rgb Interpolate(Vec3 p, Vec3 n, const GridValues& values) const;
  /// out[i] = Interpolate(p[i], n[i], values) for a batch of queries (e.g. the hits of a packet
  /// of primary rays; taken 16 at a time): the queries in one grid cell share the candidates of
  /// the cell whose balls meet the queries' bounding box, and weigh only those, not the whole
  /// cell, several queries at once in SIMD lanes (the same result but for the sums' rounding).
  void InterpolateBatch(std::span<const Vec3> p, std::span<const Vec3> n, const GridValues& values,
                        std::span<Rgb> out) const;

  /// Interpolate(p, n, values) as weights of the values: appends (build index, weight) pairs
  /// whose weighted sum is the interpolation (to rounding): the weights over their sum, one
  /// pair of weight 1 at a point itself or for the fallback's point, none where it is black.
  void InterpolationWeights(Vec3 p, Vec3 n, std::vector<uint32_t>& index,
                            std::vector<float>& weight) const;

  /// InterpolationWeights for a batch of queries (as InterpolateBatch, the queries in one grid
  /// cell sharing the candidates that can reach them): each query's pairs appended in turn,
  /// and after them the number of pairs so far appended to ends.
  void InterpolationWeightsBatch(std::span<const Vec3> p, std::span<const Vec3> n,
                                 std::vector<uint32_t>& index, std::vector<float>& weight,
                                 std::vector<uint32_t>& ends) const;

  /// Tells point sets apart (copies share it): what a LookupPlan of its weights depends on.
  [[nodiscard]] uint64_t id() const { return id_; }
  /// Number of points.
  [[nodiscard]] size_t size() const { return buildIndex_.size(); }
  /// The interpolation radius of point j (build index), m.
  [[nodiscard]] float InterpolationRadius(size_t j) const { return radius_[j]; }
  /// Entries of the interpolation grid (each point is listed in every cell its ball overlaps).
  [[nodiscard]] size_t GridEntries() const { return entries_.record.size(); }
  /// Cell size of the interpolation grid, m.
  [[nodiscard]] float cellSize() const { return cell_; }
  [[nodiscard]] const PointSetOptions& options() const { return options_; }

 private:
  /// One point as the interpolation reads it.
  struct Record {
    Vec3 position;
    float radius;  ///< interpolation radius R, m
    Vec3 normal;
    uint32_t record;  ///< record number: grid order, index of the ordered values
  };
  static_assert(sizeof(Record) == 32);

  template <typename ValueOf>
  Rgb InterpolateWith(Vec3 p, Vec3 n, ValueOf&& valueOf) const;
  // No point has a positive weight: the nearest with an agreeing normal (see the file comment).
  template <typename ValueOf>
  Rgb Fallback(Vec3 p, Vec3 n, ValueOf&& valueOf) const;
  // Its point: the build index of the nearest point with an agreeing normal within
  // fallbackScale * R_max, or -1.
  [[nodiscard]] int FallbackPoint(Vec3 p, Vec3 n) const;
  // An interpolation's result from its sums: the value of the point at p itself (exactRecord, or
  // ~0u), the weighted mean, or the fallback when no weight is positive.
  [[nodiscard]] Rgb Resolve(uint32_t exactRecord, float weight, Rgb weighted, Vec3 p, Vec3 n,
                            std::span<const Rgb> values) const;
  // Groups the queries at p, 16 at a time, by grid cell, with the cell's candidates whose balls
  // meet the group's box copied (and their values, given values): group(shared, count, lanes,
  // numLanes) for each group, single(i) for a query alone in its cell, outside the grid or in a
  // cell too full to copy (InterpolateBatch, InterpolationWeightsBatch).
  template <class Single, class Group>
  void ForEachGroup(std::span<const Vec3> p, const GridValues* values, Single&& single,
                    Group&& group) const;
  // The cell of the interpolation grid holding p, or -1 outside the grid.
  [[nodiscard]] int64_t CellAt(Vec3 p) const;

  PointSetOptions options_;
  uint64_t id_ = 0;
  std::vector<uint32_t> buildIndex_;  // per record number: build index
  std::vector<uint32_t> recordOf_;    // per build index: record number (~0u if left out)
  std::vector<float> radius_;         // per build index
  std::vector<Vec3> normal_;          // per build index
  PointGrid nearest_;                 // every point once, for Nearest
  // Interpolation grid: every point is listed in every cell its ball of radius R overlaps, so a
  // query reads one cell.
  Vec3 origin_;
  float cell_ = 1, inv_ = 1;
  int dims_[3] = {0, 0, 0};
  float maxRadius_ = 0, minRadius_ = 0;
  std::vector<uint32_t> start_;  // per cell + 1
  /// The cells' lists: copies of the records in structure-of-arrays form (32 bytes per entry),
  /// so a query streams through contiguous runs and evaluates its candidates without branches
  /// (vectorised). The float arrays (and GridValues' r, g, b) end in kPad zeros, so that the
  /// 16-wide loop reads whole vectors past a cell's last entry (masked loads are slow on AVX2).
  static constexpr size_t kPad = 16;
  struct Entries {
    std::vector<float> x, y, z, radius, nx, ny, nz;
    std::vector<uint32_t> record;
  } entries_;
};

}  // namespace lcgi
