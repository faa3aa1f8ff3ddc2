// VPL intensity updater (thesis §3.4, after Laine et al. 2007, "Incremental Instant Radiosity
// for Real-Time Indirect Illumination"): each VPL receives the power of the real lights that
// falls into its Voronoi cell of directions as seen from the light.
//
// Per light, the VPLs that see the light (shadow ray) and face it are sites. Their directions
// from the light are mapped to a 2D domain whose area measures emitted power:
// - cosine spot (I(w) = I0 max(0, dot(w, axis))): the unit disc of the frame z = axis, by
//   dropping z (the Nusselt analogue: disc area = cosine-weighted solid angle); a spot with a
//   cut-off cone cos(theta) >= c uses the disc of radius sqrt(1 - c^2);
// - point light: the unit sphere (spherical Voronoi cells).
// A site's share of the light's power is its cell's area over the domain's area.
//
// Open scenes: emission that escapes (directions that hit nothing) must not go to the VPLs at
// the silhouette. About `escapeSamples` directions on a grid over the domain (a cube map for a
// point light, a square over the disc for a spot) are traced from the light. A grid cell wholly
// in the escaping region gets one "escape" site at its centre, whose cell's power is discarded.
// Cells whose centre and corners disagree straddle a silhouette; they and their neighbours form
// the silhouette band and are sampled with escapeRefinement^2 sub-samples each: the misses
// become escape sites, the hits become sites whose cells' power goes to the nearest VPL site.
// In the band the VPLs are left out of the diagram (a VPL closer to the silhouette than the
// samples would push the boundary outwards), so the boundary between kept and discarded power
// lies halfway between hit and miss samples of the fine spacing (4096 samples, refinement 4:
// about 0.009 rad) without a bias to either side; band VPLs receive the power of the hit
// samples nearest to them (a band VPL with no such sample receives nothing).
// Limitations: escaping features thinner than a coarse cell (about 0.035 rad) can be missed,
// and emission that hits geometry without VPLs (or only back faces) still goes to the nearest
// VPL site. A closed scene adds no sites at all.
//
// The cells (VplEnergyOptions::method): by default each cell is clipped on its own from its
// grid neighbours' bisectors (voronoicells.h). This is exact, not a quadrature: the cells equal
// Qhull's Delaunay duals to rounding (1e-14 sr on 65k random sites; voronoicells_test checks
// every cell to 1e-9 of the domain's area, VplEnergy.* run with both methods or with the new
// default), and the cells are independent, so they are computed in parallel. With a
// VplEnergyHistory the cells start from their last frame's neighbours (CellHistory). Only the
// cells whose power is kept (VPL sites and hit samples) are computed; the escape sites only bound
// them, and their share is what the others do not get. Qhull (kQhull) costs 6-9 us of CPU per
// site whatever its options and is the fallback when a spherical cell does not fit the
// clipping (VPL directions on one side of the sphere only, e.g. escapeSamples = 0 in an open
// scene). A quadrature (domain samples given to their nearest site) was not needed: for 1% per
// cell it takes some 10^3 samples per cell, against some 45 neighbour tests for the exact cell.
// Measured figures: VplEnergyBench.DISABLED_Stages, and the commit that made clipping the
// default.
#pragma once

#include <span>
#include <vector>

#include "lcgi/precompute/surfacepoint.h"
#include "lcgi/rt/raytracer.h"
#include "lcgi/runtime/voronoi.h"
#include "lcgi/runtime/voronoicells.h"
#include "lcgi/scene/scene.h"

namespace lcgi {

/// Options of the VPL energy update.
struct VplEnergyOptions {
  /// Stratified directions traced per light to detect escaping emission (see the file comment);
  /// 0 = assume a closed scene (every direction reaches a VPL's neighbourhood).
  int escapeSamples = 4096;
  /// Cells of the escape grid that straddle a silhouette are split into this many sub-samples
  /// per side (see the file comment).
  int escapeRefinement = 4;
  /// How the Voronoi cells are computed (replaces voronoi.algorithm); see the file comment.
  VoronoiAlgorithm method = VoronoiAlgorithm::kClipping;
  /// Voronoi fallback settings (dense sampling when Qhull fails on degenerate input).
  VoronoiOptions voronoi;
  /// With a VplEnergyHistory (the pipeline's): each frame's cells start from their last
  /// frame's neighbours (voronoicells.h, CellHistory). Off for comparisons: the same powers
  /// to rounding.
  bool keepCells = true;
};

/// What happened in one update, for tests and diagnostics.
struct VplEnergyStats {
  int sites = 0;         ///< VPL sites, summed over the lights
  int escapeSites = 0;   ///< escape sites, summed over the lights
  int hitSamples = 0;    ///< silhouette samples that hit geometry, summed over the lights
  int cellsKept = 0;     ///< Voronoi cells that kept their last frame's neighbours (history)
  int cellOverlaps = 0;  ///< CellHistory::Stats::overlaps, summed (0 unless the check has a gap)
  Rgb emitted;           ///< total power of the lights, W, RGB
  Rgb escaped;           ///< power given to escape sites (discarded), W, RGB
  std::vector<VoronoiMethod> methods;  ///< per light: how the cell areas were computed
  std::vector<int> slabs;              ///< per light: parallel Qhull runs used
  // For benchmarks: process CPU time of the stages (all threads), ms, summed over the lights
  // (with several lights updated in parallel, each light's stages include the others' work).
  double shadowMs = 0;   ///< shadow rays from the VPLs to the light (which VPLs are sites)
  double escapeMs = 0;   ///< escape samples traced from the light (coarse grid + silhouette)
  double projectMs = 0;  ///< site directions, silhouette band test, projection to the domain
  double cellsMs = 0;    ///< Voronoi cells and their areas (Qhull or clipping)
  double qhullMs = 0;    ///< of cellsMs: inside qh_new_qhull, summed over parallel runs
  double assignMs = 0;   ///< hit samples' cells given to their nearest VPL site

  /// Adds o's counts, lists and times to these.
  void Add(const VplEnergyStats& o);
};

/// What the update keeps from frame to frame to go faster: per light, the neighbours of the
/// Voronoi cells (voronoicells.h), from which the next frame's cells start.
/// The same powers to rounding as without it.
struct VplEnergyHistory {
  std::vector<CellHistory> lights;
};

/// The fraction of one light's power (0..1) that each VPL receives; fractions of the escape
/// sites are reported in *escaped. Zero for VPLs that cannot see the light or face away.
/// history: this light's cells of the last frame (the same VPLs), replaced by this frame's.
[[nodiscard]] std::vector<double> LightPowerFractions(const RayTracer& tracer,
                                                      std::span<const Vpl> vpls, const Light& light,
                                                      const VplEnergyOptions& options = {},
                                                      double* escaped = nullptr,
                                                      VplEnergyStats* stats = nullptr,
                                                      CellHistory* history = nullptr);

/// Power Phi_i (W, RGB) each VPL receives from the real lights, summed over the lights.
/// history: the last frame's (the same VPLs; resized to the lights), replaced by this frame's.
[[nodiscard]] std::vector<Rgb> ComputeVplPower(const RayTracer& tracer, std::span<const Vpl> vpls,
                                               std::span<const Light> lights,
                                               const VplEnergyOptions& options = {},
                                               VplEnergyStats* stats = nullptr,
                                               VplEnergyHistory* history = nullptr);

/// Radiant intensity along the normal of each VPL, W/sr, RGB: I_i = albedo_i Phi_i / pi (the
/// VPL re-emits albedo_i Phi_i as a cosine emitter, I_i(w) = I_i max(0, dot(w, n_i))).
[[nodiscard]] std::vector<Rgb> VplIntensities(std::span<const Vpl> vpls,
                                              std::span<const Rgb> power);

}  // namespace lcgi
