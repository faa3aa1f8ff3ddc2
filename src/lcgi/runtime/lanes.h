// One source for scalar and 16-wide maths: the cluster bounds and the light estimates are
// written once as templates over a "lane" type, and instantiated with float (one receiver) and,
// when the compiler targets AVX-512, with F16 (sixteen receivers at once).
#pragma once

#include <cmath>
#include <cstdint>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

namespace lcgi::lanes {

// Scalar lane: plain floats and bools.
inline float Sqrt(float a) {
  return std::sqrt(a);
}
inline float Max(float a, float b) {
  return a > b ? a : b;
}
inline float Min(float a, float b) {
  return a < b ? a : b;
}
inline float Abs(float a) {
  return std::fabs(a);
}
inline float Select(bool m, float a, float b) {
  return m ? a : b;
}
/// +1 or -1 with the sign of a (+1 for +0).
inline float SignOf(float a) {
  return std::copysign(1.0f, a);
}
/// 1 / a (exact for floats; for F16 a refined hardware estimate, relative error ~1e-7).
inline float Rcp(float a) {
  return 1.0f / a;
}
/// 1 / sqrt(a), likewise.
inline float Rsqrt(float a) {
  return 1.0f / std::sqrt(a);
}
/// sqrt(a) for a >= 0 (for F16 through Rsqrt, with sqrt(0) = 0).
inline float SqrtFast(float a) {
  return std::sqrt(a);
}

#if defined(__AVX512F__)
/// A mask of 16 lanes.
struct M16 {
  __mmask16 k;
  friend M16 operator|(M16 a, M16 b) { return {static_cast<__mmask16>(a.k | b.k)}; }
  friend M16 operator&(M16 a, M16 b) { return {static_cast<__mmask16>(a.k & b.k)}; }
};

/// Sixteen floats, one per receiver.
struct F16 {
  __m512 v;
  F16() = default;
  F16(__m512 x) : v(x) {}                 // NOLINT: implicit on purpose
  F16(float s) : v(_mm512_set1_ps(s)) {}  // NOLINT: broadcasts, so templates can mix scalars
  static F16 Load(const float* p) { return _mm512_loadu_ps(p); }
  void Store(float* p) const { _mm512_storeu_ps(p, v); }
  friend F16 operator+(F16 a, F16 b) { return _mm512_add_ps(a.v, b.v); }
  friend F16 operator-(F16 a, F16 b) { return _mm512_sub_ps(a.v, b.v); }
  friend F16 operator*(F16 a, F16 b) { return _mm512_mul_ps(a.v, b.v); }
  friend F16 operator/(F16 a, F16 b) { return _mm512_div_ps(a.v, b.v); }
  friend F16 operator-(F16 a) { return _mm512_sub_ps(_mm512_setzero_ps(), a.v); }
  friend M16 operator<(F16 a, F16 b) { return {_mm512_cmp_ps_mask(a.v, b.v, _CMP_LT_OQ)}; }
  friend M16 operator<=(F16 a, F16 b) { return {_mm512_cmp_ps_mask(a.v, b.v, _CMP_LE_OQ)}; }
  friend M16 operator>(F16 a, F16 b) { return {_mm512_cmp_ps_mask(a.v, b.v, _CMP_GT_OQ)}; }
  friend M16 operator>=(F16 a, F16 b) { return {_mm512_cmp_ps_mask(a.v, b.v, _CMP_GE_OQ)}; }
};
// The zero-masked forms with a full mask: GCC 12's unmasked ones trip -Wuninitialized.
inline constexpr __mmask16 kAll = 0xffff;
inline F16 Sqrt(F16 a) {
  return _mm512_maskz_sqrt_ps(kAll, a.v);
}
inline F16 Max(F16 a, F16 b) {
  return _mm512_maskz_max_ps(kAll, a.v, b.v);
}
inline F16 Min(F16 a, F16 b) {
  return _mm512_maskz_min_ps(kAll, a.v, b.v);
}
inline F16 Abs(F16 a) {
  return _mm512_abs_ps(a.v);
}
/// m ? a : b per lane.
inline F16 Select(M16 m, F16 a, F16 b) {
  return _mm512_mask_blend_ps(m.k, b.v, a.v);
}
/// rcp14 and one Newton step: x (2 - a x); 1/0 = inf and 1/inf = 0 kept exact.
inline F16 Rcp(F16 a) {
  const __m512 x = _mm512_maskz_rcp14_ps(kAll, a.v);
  const __m512 e = _mm512_fnmadd_ps(a.v, x, _mm512_set1_ps(2.0f));
  return _mm512_mask_mul_ps(x, _mm512_cmp_ps_mask(e, e, _CMP_ORD_Q), x, e);
}
/// rsqrt14 and one Newton step: x (1.5 - 0.5 a x^2); rsqrt(0) = inf, rsqrt(inf) = 0.
inline F16 Rsqrt(F16 a) {
  const __m512 x = _mm512_maskz_rsqrt14_ps(kAll, a.v);
  const __m512 hx = _mm512_mul_ps(_mm512_set1_ps(0.5f), _mm512_mul_ps(a.v, x));
  const __m512 e = _mm512_fnmadd_ps(hx, x, _mm512_set1_ps(1.5f));
  return _mm512_mask_mul_ps(x, _mm512_cmp_ps_mask(e, e, _CMP_ORD_Q), x, e);
}
inline F16 SqrtFast(F16 a) {
  return a * Rsqrt(Max(a, F16(1e-30f)));
}
inline F16 SignOf(F16 a) {
  const __m512i sign = _mm512_and_si512(_mm512_castps_si512(a.v), _mm512_set1_epi32(INT32_MIN));
  return _mm512_castsi512_ps(_mm512_or_si512(sign, _mm512_castps_si512(_mm512_set1_ps(1.0f))));
}
/// The sum of the sixteen lanes (GCC 12's _mm512_reduce_add_ps trips -Wmaybe-uninitialized).
inline float Sum16(F16 v) {
  __m512 m = _mm512_maskz_add_ps(kAll, v.v, _mm512_maskz_shuffle_f32x4(kAll, v.v, v.v, 0x4e));
  m = _mm512_maskz_add_ps(kAll, m, _mm512_maskz_shuffle_f32x4(kAll, m, m, 0xb1));
  m = _mm512_maskz_add_ps(kAll, m, _mm512_maskz_permute_ps(kAll, m, 0x4e));
  m = _mm512_maskz_add_ps(kAll, m, _mm512_maskz_permute_ps(kAll, m, 0xb1));
  return _mm512_cvtss_f32(m);
}
/// The largest of the sixteen lanes, in the same four steps.
inline float Max16(F16 v) {
  __m512 m = _mm512_maskz_max_ps(kAll, v.v, _mm512_mask_shuffle_f32x4(v.v, kAll, v.v, v.v, 0x4e));
  m = _mm512_maskz_max_ps(kAll, m, _mm512_mask_shuffle_f32x4(m, kAll, m, m, 0xb1));
  m = _mm512_maskz_max_ps(kAll, m, _mm512_mask_permute_ps(m, kAll, m, 0x4e));
  m = _mm512_maskz_max_ps(kAll, m, _mm512_mask_permute_ps(m, kAll, m, 0xb1));
  return _mm512_cvtss_f32(m);
}
#endif

}  // namespace lcgi::lanes
