// The exact VPL sum, the reference Lightcuts is measured against (thesis §5, "brute force"):
// E(x) = sum_i I_i cos+(phi_i) cos+(theta_i) / |y_i - x|^2 V_i(x)  (DESIGN.md "Radiometry").
#pragma once

#include <span>

#include "lcgi/precompute/surfacepoint.h"
#include "lcgi/util/bits.h"
#include "lcgi/util/math.h"

namespace lcgi {

/// How the brute-force sum runs.
struct BruteForceOptions {
  /// true: the SIMD kernel (AVX-512 when compiled for it, else AVX2, else scalar) over
  /// structure-of-arrays VPLs, four receivers per pass, the visibility bits as lane masks.
  /// false: the plain scalar double loop, one receiver and one VPL at a time (thesis baseline).
  bool vectorised = true;
  /// Run receivers in parallel (oneTBB).
  bool parallel = true;
  /// Clamp of each light's M * G (1/m^2), 0 = off; the same bias as CutOptions::clamp.
  float clamp = 0;
};

/// out[j] = E(receivers[j]), W/m^2, RGB, for VPLs numbered as the visibility matrix's columns
/// (leaf order): vpls[i] at position y_i with normal n_i emitting intensity[i] (W/sr along n_i).
/// visibility: rows = receivers, columns = VPLs; a set bit means visible and facing.
/// Throws lcgi::Error on mismatched sizes.
void BruteForceIrradiance(std::span<const Vpl> vpls, std::span<const Rgb> intensity,
                          std::span<const SurfacePoint> receivers, const BitMatrix& visibility,
                          std::span<Rgb> out, const BruteForceOptions& options = {});

}  // namespace lcgi
