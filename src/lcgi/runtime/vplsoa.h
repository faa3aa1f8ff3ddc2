// VPLs as a structure of arrays and the SIMD kernels that sum sixteen of them for four receivers
// at once: the inner loop of the brute force and of Lightcuts' exactly summed small clusters
// (from the lights, or from their terms stored by an earlier frame).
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

// The kernels below work on sixteen lights [i, i + 16) for the four receivers of a
// FourReceivers. A light's term for a receiver is M G = cos+(theta) cos+(phi) / d^2 (1/m^2),
// capped at clamp when clamp > 0 (CutOptions::clamp); mask[k] bit l selects light i + l for
// receiver k. AccumulateLights16 adds I times the terms to the receivers' sums; with kStore it
// also writes receiver k's terms to out[k] as 16 half floats, divided by kTermScale (0 where
// mask[k] is clear), for AccumulateTerms16, which adds stored terms times this frame's
// intensities (ExactTermCache).

/// Stored terms are M G / kTermScale in half floats: 1/m^2 from 1e-3 (31 m away, the smallest
/// normal half float) to the largest half, 65504 * 16 = 1.05e6 (1 mm away; larger terms are
/// stored as that), with a relative rounding error below 2^-11.
inline constexpr float kTermScale = 16.0f;

#if defined(__AVX512F__)
#define LCGI_STORED_TERMS 1
/// The sixteen lights' positions and normals.
struct Lights16 {
  __m512 x, y, z, nx, ny, nz;
  Lights16(const SoaLights& s, uint32_t i)
      : x(_mm512_loadu_ps(&s.x[i])),
        y(_mm512_loadu_ps(&s.y[i])),
        z(_mm512_loadu_ps(&s.z[i])),
        nx(_mm512_loadu_ps(&s.nx[i])),
        ny(_mm512_loadu_ps(&s.ny[i])),
        nz(_mm512_loadu_ps(&s.nz[i])) {}
};

/// -M G of the sixteen lights for receiver k. The reciprocal is rcp14 (relative error below
/// 2^-14).
inline __m512 NegTerms16(const Lights16& l, const FourReceivers& q, uint32_t k, float clamp) {
  const __m512 zero = _mm512_setzero_ps();
  // d^2 >= 1.1e-19 m^2, so d^4 is a normal float: a light at the receiver gives 0 * finite, not
  // NaN (the added (3e-10 m)^2 changes nothing else; an fmadd instead of a mul, no extra step).
  const __m512 tiny = _mm512_set1_ps(1.1e-19f);
  const __m512 dx = _mm512_sub_ps(l.x, q.px[k]), dy = _mm512_sub_ps(l.y, q.py[k]),
               dz = _mm512_sub_ps(l.z, q.pz[k]);
  const __m512 d2 = _mm512_fmadd_ps(dz, dz, _mm512_fmadd_ps(dy, dy, _mm512_fmadd_ps(dx, dx, tiny)));
  __m512 ct =
      _mm512_fmadd_ps(q.qz[k], dz, _mm512_fmadd_ps(q.qy[k], dy, _mm512_mul_ps(q.qx[k], dx)));
  __m512 cp = _mm512_fmadd_ps(l.nz, dz, _mm512_fmadd_ps(l.ny, dy, _mm512_mul_ps(l.nx, dx)));
  ct = _mm512_maskz_max_ps(0xffff, ct, zero);
  cp = _mm512_maskz_min_ps(0xffff, cp, zero);  // -cos(phi) |d|, clamped at 0
  const __m512 w =
      _mm512_mul_ps(_mm512_mul_ps(ct, cp), _mm512_maskz_rcp14_ps(0xffff, _mm512_mul_ps(d2, d2)));
  return clamp > 0 ? _mm512_maskz_max_ps(0xffff, w, _mm512_set1_ps(-clamp)) : w;
}

template <bool kStore = false>
inline void AccumulateLights16(const SoaLights& s, uint32_t i, const uint16_t mask[4],
                               FourReceivers& q, float clamp, uint16_t* const* out = nullptr) {
  const Lights16 l(s, i);
  const __m512 ir = _mm512_loadu_ps(&s.r[i]), ig = _mm512_loadu_ps(&s.g[i]),
               ib = _mm512_loadu_ps(&s.b[i]);
  for (uint32_t k = 0; k < 4; ++k) {
    const __m512 w = NegTerms16(l, q, k, clamp);
    q.r[k] = _mm512_mask3_fnmadd_ps(w, ir, q.r[k], mask[k]);
    q.g[k] = _mm512_mask3_fnmadd_ps(w, ig, q.g[k], mask[k]);
    q.b[k] = _mm512_mask3_fnmadd_ps(w, ib, q.b[k], mask[k]);
    if constexpr (kStore) {
      const __m512 t = _mm512_maskz_min_ps(
          0xffff, _mm512_maskz_mul_ps(mask[k], w, _mm512_set1_ps(-1.0f / kTermScale)),
          _mm512_set1_ps(65504.0f));
      _mm256_storeu_si256(
          reinterpret_cast<__m256i*>(out[k]),
          _mm512_maskz_cvtps_ph(0xffff, t, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC));
    }
  }
}

/// Adds the stored terms (AccumulateLights16<true>) of lights [i, i + 16) times their intensities
/// to one receiver's sums (in units of kTermScale).
inline void AccumulateTerms16(const SoaLights& s, uint32_t i, const uint16_t* terms, kernel::Reg& r,
                              kernel::Reg& g, kernel::Reg& b) {
  // The maskz forms, here and above: GCC 12 warns of the plain ones' undefined source operand.
  const __m512 t =
      _mm512_maskz_cvtph_ps(0xffff, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(terms)));
  r = _mm512_fmadd_ps(t, _mm512_loadu_ps(&s.r[i]), r);
  g = _mm512_fmadd_ps(t, _mm512_loadu_ps(&s.g[i]), g);
  b = _mm512_fmadd_ps(t, _mm512_loadu_ps(&s.b[i]), b);
}

#elif defined(LCGI_LANES16)
/// Eight lights' positions and normals (AVX2 kernels work on two halves of eight).
struct Lights8 {
  __m256 x, y, z, nx, ny, nz;
  Lights8(const SoaLights& s, uint32_t i)
      : x(_mm256_loadu_ps(&s.x[i])),
        y(_mm256_loadu_ps(&s.y[i])),
        z(_mm256_loadu_ps(&s.z[i])),
        nx(_mm256_loadu_ps(&s.nx[i])),
        ny(_mm256_loadu_ps(&s.ny[i])),
        nz(_mm256_loadu_ps(&s.nz[i])) {}
};

/// The AVX-512 kernel's terms of eight lights for receiver k, negated: the reciprocal is rcp and
/// one Newton step, as accurate as rcp14 (rcp alone, relative error up to 1.5 2^-12, was 10-15%
/// faster on a Zen 1 EPYC, 1.78-2.13 against 2.24-2.44 ns per pair in
/// `lcgi_bench_cuts quick 20000 1 6506 65000`, but not within 1e-4 of exact).
/// negClamp: -clamp, or -infinity without a clamp.
inline __m256 NegTerms8(const Lights8& l, const FourReceivers& q, uint32_t k, __m256 negClamp) {
  const __m256 zero = _mm256_setzero_ps(), two = _mm256_set1_ps(2.0f);
  const __m256 tiny = _mm256_set1_ps(1.1e-19f);  // as in the AVX-512 kernel
  const __m256 big = _mm256_set1_ps(3.4e38f);
  const __m256 dx = _mm256_sub_ps(l.x, q.px[k]), dy = _mm256_sub_ps(l.y, q.py[k]),
               dz = _mm256_sub_ps(l.z, q.pz[k]);
  const __m256 d2 = _mm256_fmadd_ps(dz, dz, _mm256_fmadd_ps(dy, dy, _mm256_fmadd_ps(dx, dx, tiny)));
  __m256 ct =
      _mm256_fmadd_ps(q.qz[k], dz, _mm256_fmadd_ps(q.qy[k], dy, _mm256_mul_ps(q.qx[k], dx)));
  __m256 cp = _mm256_fmadd_ps(l.nz, dz, _mm256_fmadd_ps(l.ny, dy, _mm256_mul_ps(l.nx, dx)));
  ct = _mm256_max_ps(ct, zero);
  cp = _mm256_min_ps(cp, zero);  // -cos(phi) |d|, clamped at 0
  // d^4 at most the largest float, so that the Newton step gives 0, not NaN, far away.
  const __m256 d4 = _mm256_min_ps(_mm256_mul_ps(d2, d2), big);
  const __m256 x = _mm256_rcp_ps(d4);
  const __m256 inv = _mm256_mul_ps(x, _mm256_fnmadd_ps(d4, x, two));
  return _mm256_max_ps(_mm256_mul_ps(_mm256_mul_ps(ct, cp), inv), negClamp);
}
inline __m256 NegClamp8(float clamp) {
  return _mm256_set1_ps(clamp > 0 ? -clamp : -kInfinity);
}

/// A half of eight lights that no receiver's mask touches is skipped (its stored terms are 0).
template <bool kStore = false>
inline void AccumulateLights16(const SoaLights& s, uint32_t i, const uint16_t mask[4],
                               FourReceivers& q, float clamp, uint16_t* const* out = nullptr) {
#if !defined(__F16C__)
  static_assert(!kStore, "storing terms needs F16C (LCGI_STORED_TERMS)");
#endif
  const __m256 negClamp = NegClamp8(clamp);
  const uint32_t any = mask[0] | mask[1] | mask[2] | mask[3];
  for (uint32_t shift = 0; shift < 16; shift += 8) {
    if ((any >> shift & 0xffu) == 0) {
      if constexpr (kStore)
        for (uint32_t k = 0; k < 4; ++k)
          _mm_storeu_si128(reinterpret_cast<__m128i*>(out[k] + shift), _mm_setzero_si128());
      continue;
    }
    const uint32_t h = i + shift;
    const Lights8 l(s, h);
    const __m256 ir = _mm256_loadu_ps(&s.r[h]), ig = _mm256_loadu_ps(&s.g[h]),
                 ib = _mm256_loadu_ps(&s.b[h]);
    for (uint32_t k = 0; k < 4; ++k) {
      const __m256 w =
          _mm256_and_ps(NegTerms8(l, q, k, negClamp), lanes::detail::LaneMask8(mask[k] >> shift));
      q.r[k] = _mm256_fnmadd_ps(w, ir, q.r[k]);
      q.g[k] = _mm256_fnmadd_ps(w, ig, q.g[k]);
      q.b[k] = _mm256_fnmadd_ps(w, ib, q.b[k]);
#if defined(__F16C__)
      if constexpr (kStore) {
        const __m256 t = _mm256_min_ps(_mm256_mul_ps(w, _mm256_set1_ps(-1.0f / kTermScale)),
                                       _mm256_set1_ps(65504.0f));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(out[k] + shift),
                         _mm256_cvtps_ph(t, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC));
      }
#endif
    }
  }
}

#if defined(__F16C__)
#define LCGI_STORED_TERMS 1
inline void AccumulateTerms16(const SoaLights& s, uint32_t i, const uint16_t* terms, kernel::Reg& r,
                              kernel::Reg& g, kernel::Reg& b) {
  for (uint32_t h = 0; h < 16; h += 8) {
    const __m256 t = _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(terms + h)));
    r = _mm256_fmadd_ps(t, _mm256_loadu_ps(&s.r[i + h]), r);
    g = _mm256_fmadd_ps(t, _mm256_loadu_ps(&s.g[i + h]), g);
    b = _mm256_fmadd_ps(t, _mm256_loadu_ps(&s.b[i + h]), b);
  }
}
#endif
#endif

}  // namespace lcgi
