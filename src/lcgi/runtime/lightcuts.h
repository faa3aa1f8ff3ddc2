// Lightcuts (thesis §4.1.1, Algorithm 1; Walter et al. 2005) with the thesis' precomputed
// visibility bound (§4.2.1) and bounding-sphere or bounding-box cluster bounds (§4.2.2):
// per receiver, a cut through the light tree whose clusters' error bounds are all below
// tau times the estimate.
#pragma once

#include <cstdint>
#include <span>

#include "lcgi/precompute/lighttree.h"
#include "lcgi/precompute/surfacepoint.h"
#include "lcgi/runtime/bounds.h"
#include "lcgi/runtime/cuthistory.h"
#include "lcgi/runtime/exactterms.h"
#include "lcgi/runtime/receivergroups.h"
#include "lcgi/runtime/treerefresh.h"
#include "lcgi/util/bits.h"
#include "lcgi/util/math.h"

namespace lcgi {

/// Lightcuts settings.
struct CutOptions {
  float tau = 0.02f;             ///< relative error threshold (of the estimate's luminance)
  uint32_t maxCut = 1000;        ///< largest cut per receiver (nodes)
  Bound bound = Bound::kSphere;  ///< cluster bound: bounding spheres (thesis) or boxes (Walter)
  bool visibilityBound = true;   ///< §4.2.1: skip clusters with no visible light
  /// Clamp of each light's M * G (1/m^2), 0 = off. When on, every light contributes at most
  /// I * clamp: this removes the 1/d^2 spikes of VPLs close to the receiver (corners) at the
  /// price of a bias (energy lost where d is small); the brute force must use the same clamp to
  /// be compared.
  float clamp = 0;
  /// Refine one cut shared by each group of 16 spatial neighbours (every node evaluated for the
  /// 16 at once, refined while its bound is too large for any of them), then per receiver
  /// where a bound of the shared cut is still too large for its own estimate. Off: every
  /// receiver builds its cut from the root. The result obeys the same error criterion either way.
  bool reuseCuts = true;
  /// Cut reuse: a cluster of at most this many lights that the shared cut would refine is
  /// summed exactly over its lights for the 16 receivers instead, with the brute force's kernel
  /// (its error is then 0; refining it would take up to 2 count - 1 node evaluations, each
  /// dearer than a light term). 1 = the plain algorithm; 0 = automatic: 2^21 / VPLs, clamped to
  /// [64, 512] (colourful, CPU time: at 6.5k VPLs 256 -> 512 -> 1024 gave 0.87x / 0.94x / 0.92x
  /// the brute force's speed, 96 0.71x; at 65k VPLs 32 to 256 were alike within the noise).
  uint32_t exactLeaves = 0;
  bool parallel = true;  ///< run receiver groups in parallel (oneTBB)
};

/// What one ComputeIrradiance call did.
struct CutStats {
  uint64_t receivers = 0;
  uint64_t cutNodes = 0;            ///< sum over receivers of the final cut size
  uint64_t nodesEvaluated = 0;      ///< cluster estimate + bound evaluations (per receiver)
  uint64_t groupEvaluations = 0;    ///< cut reuse: 16-wide node evaluations of shared cuts
  uint64_t receiversRefined = 0;    ///< cut reuse: receivers that refined the shared cut alone
  uint64_t exactLights = 0;         ///< cut reuse: lights of the exactly summed clusters, per group
  uint64_t exactLightsStored = 0;   ///< of those, the lights summed from stored terms
  uint64_t startNodes = 0;          ///< cut reuse: nodes of CutHistory cuts the groups started from
  uint64_t boundEvaluations = 0;    ///< cut reuse: 16-wide cluster bounds computed (not kept)
  bool termCacheRestarted = false;  ///< the term cache started over after this call (EndFrame)
  [[nodiscard]] double MeanCutSize() const {
    return receivers ? static_cast<double>(cutNodes) / static_cast<double>(receivers) : 0.0;
  }
};

/// Whether this build has cut reuse: 16-wide lanes (AVX-512 or AVX2, lanes.h). Without them
/// CutOptions::reuseCuts and exactLeaves are ignored (every receiver cuts from the root).
[[nodiscard]] bool CutReuseBuilt();

/// Whether ComputeIrradiance reads the receiver groups' interleaved rows (ReceiverGroups::Lines):
/// with cut reuse in a build that has it. Otherwise it reads only their order.
[[nodiscard]] bool ReadsInterleavedRows(const CutOptions& options);

/// out[j] = the Lightcuts estimate of the indirect irradiance at receivers[j], W/m^2, RGB
/// (E = sum over the cut of I_C M G V of the cluster's representative; DESIGN.md "Radiometry").
/// lighting: this frame's RefreshTree of tree; visibility: rows = receivers, columns = VPLs in
/// leaf order, a set bit = visible and facing. Receivers are processed in Morton order, in
/// groups of 16 (ReceiverGroups, made here for each call).
/// Throws lcgi::Error on mismatched sizes.
void ComputeIrradiance(const LightTree& tree, const TreeLighting& lighting,
                       std::span<const SurfacePoint> receivers, const BitMatrix& visibility,
                       const CutOptions& options, std::span<Rgb> out, CutStats* stats = nullptr);

/// The same with the receivers' groups made beforehand (ReceiverGroups(receivers, visibility)
/// of these receivers and this visibility: it does not change from frame to frame; made with
/// interleave = ReadsInterleavedRows(options) or true), and, with cut reuse, the exactly summed
/// clusters' terms kept in terms (when given) for the next calls (StoredTermsBuilt()), and
/// each group's shared cut started from its cut of the last call and kept in history (when
/// given; cuthistory.h: the result then depends on the calls before).
void ComputeIrradiance(const LightTree& tree, const TreeLighting& lighting,
                       std::span<const SurfacePoint> receivers, const BitMatrix& visibility,
                       const ReceiverGroups& groups, const CutOptions& options, std::span<Rgb> out,
                       CutStats* stats = nullptr, ExactTermCache* terms = nullptr,
                       CutHistory* history = nullptr);

/// Whether this build keeps exact clusters' terms (cut reuse and half-float conversions: F16C or
/// AVX-512). Without, ComputeIrradiance ignores its ExactTermCache.
[[nodiscard]] bool StoredTermsBuilt();

}  // namespace lcgi
