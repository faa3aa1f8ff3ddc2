// VPLs as a structure of arrays and the SIMD kernel that sums sixteen of them for four receivers
// at once: the inner loop of the brute force and of Lightcuts' exactly summed small clusters.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "lcgi/precompute/surfacepoint.h"
#include "lcgi/util/math.h"

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

namespace lcgi {

/// Lights as structure of arrays, padded to a multiple of kWidth with black lights far away.
struct SoaLights {
  static constexpr uint32_t kWidth = 16;
  uint32_t count = 0, padded = 0;
  std::vector<float> x, y, z, nx, ny, nz, r, g, b;

  /// Light i at vpls[i] (position, normal) emitting intensity[i] (W/sr along the normal).
  /// Throws lcgi::Error when the sizes differ.
  void Assign(std::span<const Vpl> vpls, std::span<const Rgb> intensity);
};

#if defined(__AVX512F__)
/// Four receivers as the kernel reads them, with sixteen partial sums per colour channel each.
struct FourReceivers {
  __m512 px[4], py[4], pz[4], qx[4], qy[4], qz[4];
  __m512 r[4], g[4], b[4];

  /// Receiver k at x with normal n, its sums zero.
  void Set(uint32_t k, Vec3 x, Vec3 n) {
    px[k] = _mm512_set1_ps(x.x), py[k] = _mm512_set1_ps(x.y), pz[k] = _mm512_set1_ps(x.z);
    qx[k] = _mm512_set1_ps(n.x), qy[k] = _mm512_set1_ps(n.y), qz[k] = _mm512_set1_ps(n.z);
    r[k] = g[k] = b[k] = _mm512_setzero_ps();
  }
};

/// Adds I_i cos+(theta) cos+(phi) / d^2 of lights [i, i + 16) to receiver k's sums for the lights
/// whose bit is set in mask[k] (bit l: light i + l). The reciprocal is rcp14 (relative error
/// below 2^-14); clamp > 0 caps each light's M * G (CutOptions::clamp).
inline void AccumulateLights16(const SoaLights& s, uint32_t i, const __mmask16 mask[4],
                               FourReceivers& q, float clamp) {
  const __m512 zero = _mm512_setzero_ps();
  const __m512 vx = _mm512_loadu_ps(&s.x[i]), vy = _mm512_loadu_ps(&s.y[i]),
               vz = _mm512_loadu_ps(&s.z[i]);
  const __m512 mx = _mm512_loadu_ps(&s.nx[i]), my = _mm512_loadu_ps(&s.ny[i]),
               mz = _mm512_loadu_ps(&s.nz[i]);
  const __m512 ir = _mm512_loadu_ps(&s.r[i]), ig = _mm512_loadu_ps(&s.g[i]),
               ib = _mm512_loadu_ps(&s.b[i]);
  // d^2 >= 1.1e-19 m^2, so d^4 is a normal float: a light at the receiver gives 0 * finite, not
  // NaN (the added (3e-10 m)^2 changes nothing else; an fmadd instead of a mul, no extra step).
  const __m512 tiny = _mm512_set1_ps(1.1e-19f);
  const __m512 negClamp = _mm512_set1_ps(-clamp);
  for (uint32_t k = 0; k < 4; ++k) {
    const __m512 dx = _mm512_sub_ps(vx, q.px[k]), dy = _mm512_sub_ps(vy, q.py[k]),
                 dz = _mm512_sub_ps(vz, q.pz[k]);
    const __m512 d2 =
        _mm512_fmadd_ps(dz, dz, _mm512_fmadd_ps(dy, dy, _mm512_fmadd_ps(dx, dx, tiny)));
    __m512 ct =
        _mm512_fmadd_ps(q.qz[k], dz, _mm512_fmadd_ps(q.qy[k], dy, _mm512_mul_ps(q.qx[k], dx)));
    __m512 cp = _mm512_fmadd_ps(mz, dz, _mm512_fmadd_ps(my, dy, _mm512_mul_ps(mx, dx)));
    ct = _mm512_maskz_max_ps(0xffff, ct, zero);
    cp = _mm512_maskz_min_ps(0xffff, cp, zero);  // -cos(phi) |d|, clamped at 0
    __m512 w = _mm512_mul_ps(_mm512_mul_ps(ct, cp),
                             _mm512_maskz_rcp14_ps(0xffff, _mm512_mul_ps(d2, d2)));  // negated
    if (clamp > 0) w = _mm512_maskz_max_ps(0xffff, w, negClamp);
    q.r[k] = _mm512_mask3_fnmadd_ps(w, ir, q.r[k], mask[k]);
    q.g[k] = _mm512_mask3_fnmadd_ps(w, ig, q.g[k], mask[k]);
    q.b[k] = _mm512_mask3_fnmadd_ps(w, ib, q.b[k], mask[k]);
  }
}

#endif

}  // namespace lcgi
