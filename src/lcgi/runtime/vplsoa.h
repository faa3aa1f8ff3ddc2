// VPLs as a structure of arrays and the SIMD kernel that sums sixteen of them for four receivers
// at once: the inner loop of the brute force and of Lightcuts' exactly summed small clusters.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "lcgi/precompute/surfacepoint.h"
#include "lcgi/util/math.h"

#include "lcgi/runtime/lanes.h"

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

#if defined(LCGI_LANES16)
namespace kernel {
#if defined(__AVX512F__)
using Reg = __m512;  // sixteen partial sums
inline Reg Broadcast(float v) {
  return _mm512_set1_ps(v);
}
inline float Total(Reg v) {
  return lanes::Sum16(v);
}
#else
using Reg = __m256;  // eight: both halves of sixteen lights add into one register (AVX2 has 16
                     // registers; sixteen sums per channel, 24 accumulators, spilled)
inline Reg Broadcast(float v) {
  return _mm256_set1_ps(v);
}
inline float Total(Reg v) {
  return lanes::detail::Sum8(v);
}
#endif
}  // namespace kernel

/// Four receivers as the kernel reads them, with partial sums per colour channel each.
struct FourReceivers {
  kernel::Reg px[4], py[4], pz[4], qx[4], qy[4], qz[4];
  kernel::Reg r[4], g[4], b[4];

  /// Receiver k at x with normal n, its sums zero.
  void Set(uint32_t k, Vec3 x, Vec3 n) {
    using kernel::Broadcast;
    px[k] = Broadcast(x.x), py[k] = Broadcast(x.y), pz[k] = Broadcast(x.z);
    qx[k] = Broadcast(n.x), qy[k] = Broadcast(n.y), qz[k] = Broadcast(n.z);
    r[k] = g[k] = b[k] = Broadcast(0.0f);
  }
  /// Receiver k's sums.
  [[nodiscard]] Rgb Sum(uint32_t k) const {
    return Rgb(kernel::Total(r[k]), kernel::Total(g[k]), kernel::Total(b[k]));
  }
};
#endif

#if defined(__AVX512F__)
/// Adds I_i cos+(theta) cos+(phi) / d^2 of lights [i, i + 16) to receiver k's sums for the lights
/// whose bit is set in mask[k] (bit l: light i + l). The reciprocal is rcp14 (relative error
/// below 2^-14); clamp > 0 caps each light's M * G (CutOptions::clamp).
inline void AccumulateLights16(const SoaLights& s, uint32_t i, const uint16_t mask[4],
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

#elif defined(LCGI_LANES16)
/// The AVX-512 kernel's sum on two halves of eight lights (the same terms; the reciprocal is
/// rcp and one Newton step, as accurate as rcp14: rcp alone, relative error up to 1.5 2^-12,
/// was 10-15% faster on a Zen 1 EPYC, 1.78-2.13 against 2.24-2.44 ns per pair in
/// `lcgi_bench_cuts quick 20000 1 6506 65000`, but not within 1e-4 of exact). A half that no
/// receiver's mask touches is skipped.
inline void AccumulateLights16(const SoaLights& s, uint32_t i, const uint16_t mask[4],
                               FourReceivers& q, float clamp) {
  const __m256 zero = _mm256_setzero_ps(), two = _mm256_set1_ps(2.0f);
  const __m256 tiny = _mm256_set1_ps(1.1e-19f);  // as in the AVX-512 kernel
  const __m256 big = _mm256_set1_ps(3.4e38f);
  const __m256 negClamp = _mm256_set1_ps(clamp > 0 ? -clamp : -kInfinity);  // -inf: off
  const uint32_t any = mask[0] | mask[1] | mask[2] | mask[3];
  for (uint32_t shift = 0; shift < 16; shift += 8) {
    if ((any >> shift & 0xffu) == 0) continue;
    const uint32_t l = i + shift;
    const __m256 vx = _mm256_loadu_ps(&s.x[l]), vy = _mm256_loadu_ps(&s.y[l]),
                 vz = _mm256_loadu_ps(&s.z[l]);
    const __m256 mx = _mm256_loadu_ps(&s.nx[l]), my = _mm256_loadu_ps(&s.ny[l]),
                 mz = _mm256_loadu_ps(&s.nz[l]);
    const __m256 ir = _mm256_loadu_ps(&s.r[l]), ig = _mm256_loadu_ps(&s.g[l]),
                 ib = _mm256_loadu_ps(&s.b[l]);
    for (uint32_t k = 0; k < 4; ++k) {
      const __m256 m = lanes::detail::LaneMask8(mask[k] >> shift);
      const __m256 dx = _mm256_sub_ps(vx, q.px[k]), dy = _mm256_sub_ps(vy, q.py[k]),
                   dz = _mm256_sub_ps(vz, q.pz[k]);
      const __m256 d2 =
          _mm256_fmadd_ps(dz, dz, _mm256_fmadd_ps(dy, dy, _mm256_fmadd_ps(dx, dx, tiny)));
      __m256 ct =
          _mm256_fmadd_ps(q.qz[k], dz, _mm256_fmadd_ps(q.qy[k], dy, _mm256_mul_ps(q.qx[k], dx)));
      __m256 cp = _mm256_fmadd_ps(mz, dz, _mm256_fmadd_ps(my, dy, _mm256_mul_ps(mx, dx)));
      ct = _mm256_max_ps(ct, zero);
      cp = _mm256_min_ps(cp, zero);  // -cos(phi) |d|, clamped at 0
      // d^4 at most the largest float, so that the Newton step gives 0, not NaN, far away.
      const __m256 d4 = _mm256_min_ps(_mm256_mul_ps(d2, d2), big);
      const __m256 x = _mm256_rcp_ps(d4);
      const __m256 inv = _mm256_mul_ps(x, _mm256_fnmadd_ps(d4, x, two));
      __m256 w = _mm256_mul_ps(_mm256_mul_ps(ct, cp), inv);  // negated
      w = _mm256_and_ps(_mm256_max_ps(w, negClamp), m);
      q.r[k] = _mm256_fnmadd_ps(w, ir, q.r[k]);
      q.g[k] = _mm256_fnmadd_ps(w, ig, q.g[k]);
      q.b[k] = _mm256_fnmadd_ps(w, ib, q.b[k]);
    }
  }
}
#endif

}  // namespace lcgi
