// One source for scalar and 16-wide maths: the cluster bounds and the light estimates are
// written once as templates over a "lane" type, and instantiated with float (one receiver) and,
// when the compiler targets AVX-512 or AVX2 with FMA, with F16 (sixteen receivers at once: one
// AVX-512 register, or two AVX2 registers). LCGI_LANES16 is defined when F16 exists.
#pragma once

#include <cmath>
#include <cstdint>

#if defined(__AVX512F__)
#define LCGI_LANES16 1
#include <immintrin.h>
#elif defined(__AVX2__) && defined(__FMA__)
#define LCGI_LANES16 1
#include <immintrin.h>
#endif

namespace lcgi::lanes {

/// The instruction set of the 16-wide lanes, as the benchmarks report it.
#if defined(__AVX512F__)
inline constexpr const char* kIsa = "avx512";
#elif defined(LCGI_LANES16)
inline constexpr const char* kIsa = "avx2";
#else
inline constexpr const char* kIsa = "scalar";
#endif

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
  /// Bit l: lane l.
  static M16 FromBits(uint32_t bits) { return {static_cast<__mmask16>(bits)}; }
  [[nodiscard]] uint32_t Bits() const { return k; }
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
#elif defined(LCGI_LANES16)
// AVX2: sixteen lanes as two 8-lane registers, masks as two all-ones / zero lane vectors.

namespace detail {
/// Lane l all ones where bit l of bits (l < 8) is set, else zero.
inline __m256 LaneMask8(uint32_t bits) {
  const __m256i bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
  const __m256i v = _mm256_and_si256(_mm256_set1_epi32(static_cast<int>(bits & 0xffu)), bit);
  return _mm256_castsi256_ps(_mm256_cmpeq_epi32(v, bit));
}
}  // namespace detail

/// A mask of 16 lanes.
struct M16 {
  __m256 lo, hi;
  /// Bit l: lane l.
  static M16 FromBits(uint32_t bits) {
    return {detail::LaneMask8(bits), detail::LaneMask8(bits >> 8)};
  }
  [[nodiscard]] uint32_t Bits() const {
    return static_cast<uint32_t>(_mm256_movemask_ps(lo)) |
           static_cast<uint32_t>(_mm256_movemask_ps(hi)) << 8;
  }
  friend M16 operator|(M16 a, M16 b) {
    return {_mm256_or_ps(a.lo, b.lo), _mm256_or_ps(a.hi, b.hi)};
  }
  friend M16 operator&(M16 a, M16 b) {
    return {_mm256_and_ps(a.lo, b.lo), _mm256_and_ps(a.hi, b.hi)};
  }
};

/// Sixteen floats, one per receiver.
struct F16 {
  __m256 lo, hi;
  F16() = default;
  F16(__m256 l, __m256 h) : lo(l), hi(h) {}
  F16(float s) : lo(_mm256_set1_ps(s)), hi(lo) {}  // NOLINT: broadcasts, as the AVX-512 F16
  static F16 Load(const float* p) { return {_mm256_loadu_ps(p), _mm256_loadu_ps(p + 8)}; }
  void Store(float* p) const { _mm256_storeu_ps(p, lo), _mm256_storeu_ps(p + 8, hi); }
  friend F16 operator+(F16 a, F16 b) {
    return {_mm256_add_ps(a.lo, b.lo), _mm256_add_ps(a.hi, b.hi)};
  }
  friend F16 operator-(F16 a, F16 b) {
    return {_mm256_sub_ps(a.lo, b.lo), _mm256_sub_ps(a.hi, b.hi)};
  }
  friend F16 operator*(F16 a, F16 b) {
    return {_mm256_mul_ps(a.lo, b.lo), _mm256_mul_ps(a.hi, b.hi)};
  }
  friend F16 operator/(F16 a, F16 b) {
    return {_mm256_div_ps(a.lo, b.lo), _mm256_div_ps(a.hi, b.hi)};
  }
  friend F16 operator-(F16 a) { return F16(0.0f) - a; }
  friend M16 operator<(F16 a, F16 b) { return Cmp<_CMP_LT_OQ>(a, b); }
  friend M16 operator<=(F16 a, F16 b) { return Cmp<_CMP_LE_OQ>(a, b); }
  friend M16 operator>(F16 a, F16 b) { return Cmp<_CMP_GT_OQ>(a, b); }
  friend M16 operator>=(F16 a, F16 b) { return Cmp<_CMP_GE_OQ>(a, b); }

 private:
  template <int kOp>
  static M16 Cmp(F16 a, F16 b) {
    return {_mm256_cmp_ps(a.lo, b.lo, kOp), _mm256_cmp_ps(a.hi, b.hi, kOp)};
  }
};
inline F16 Sqrt(F16 a) {
  return {_mm256_sqrt_ps(a.lo), _mm256_sqrt_ps(a.hi)};
}
inline F16 Max(F16 a, F16 b) {
  return {_mm256_max_ps(a.lo, b.lo), _mm256_max_ps(a.hi, b.hi)};
}
inline F16 Min(F16 a, F16 b) {
  return {_mm256_min_ps(a.lo, b.lo), _mm256_min_ps(a.hi, b.hi)};
}
inline F16 Abs(F16 a) {
  const __m256 m = _mm256_castsi256_ps(_mm256_set1_epi32(INT32_MAX));
  return {_mm256_and_ps(a.lo, m), _mm256_and_ps(a.hi, m)};
}
/// m ? a : b per lane.
inline F16 Select(M16 m, F16 a, F16 b) {
  return {_mm256_blendv_ps(b.lo, a.lo, m.lo), _mm256_blendv_ps(b.hi, a.hi, m.hi)};
}
namespace detail {
// One Newton step x (2 - a x) on rcp's 12 bits; where it gives NaN (1/0, 1/inf) x stands.
inline __m256 Rcp8(__m256 a) {
  const __m256 x = _mm256_rcp_ps(a);
  const __m256 e = _mm256_fnmadd_ps(a, x, _mm256_set1_ps(2.0f));
  return _mm256_blendv_ps(x, _mm256_mul_ps(x, e), _mm256_cmp_ps(e, e, _CMP_ORD_Q));
}
// One Newton step x (1.5 - 0.5 a x^2) on rsqrt's 12 bits, likewise.
inline __m256 Rsqrt8(__m256 a) {
  const __m256 x = _mm256_rsqrt_ps(a);
  const __m256 hx = _mm256_mul_ps(_mm256_set1_ps(0.5f), _mm256_mul_ps(a, x));
  const __m256 e = _mm256_fnmadd_ps(hx, x, _mm256_set1_ps(1.5f));
  return _mm256_blendv_ps(x, _mm256_mul_ps(x, e), _mm256_cmp_ps(e, e, _CMP_ORD_Q));
}
inline float Sum8(__m256 v) {
  const __m128 s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  const __m128 t = _mm_add_ps(s, _mm_movehl_ps(s, s));
  return _mm_cvtss_f32(_mm_add_ss(t, _mm_shuffle_ps(t, t, 1)));
}
}  // namespace detail
/// 1 / a: rcp and one Newton step (relative error ~2e-7); 1/0 = inf and 1/inf = 0 kept exact.
inline F16 Rcp(F16 a) {
  return {detail::Rcp8(a.lo), detail::Rcp8(a.hi)};
}
/// 1 / sqrt(a), likewise; rsqrt(0) = inf, rsqrt(inf) = 0.
inline F16 Rsqrt(F16 a) {
  return {detail::Rsqrt8(a.lo), detail::Rsqrt8(a.hi)};
}
inline F16 SqrtFast(F16 a) {
  return a * Rsqrt(Max(a, F16(1e-30f)));
}
inline F16 SignOf(F16 a) {
  const __m256 sign = _mm256_castsi256_ps(_mm256_set1_epi32(INT32_MIN)), one = _mm256_set1_ps(1.0f);
  return {_mm256_or_ps(_mm256_and_ps(a.lo, sign), one),
          _mm256_or_ps(_mm256_and_ps(a.hi, sign), one)};
}
/// Eight lanes, one AVX2 register: half of F16, for maths whose temporaries would not fit the
/// registers sixteen wide (two registers per value).
struct M8 {
  __m256 m;
  /// Bit l: lane l.
  static M8 FromBits(uint32_t bits) { return {detail::LaneMask8(bits)}; }
  [[nodiscard]] uint32_t Bits() const { return static_cast<uint32_t>(_mm256_movemask_ps(m)); }
  friend M8 operator|(M8 a, M8 b) { return {_mm256_or_ps(a.m, b.m)}; }
  friend M8 operator&(M8 a, M8 b) { return {_mm256_and_ps(a.m, b.m)}; }
};
struct F8 {
  __m256 v;
  F8() = default;
  F8(__m256 x) : v(x) {}                 // NOLINT: implicit on purpose
  F8(float s) : v(_mm256_set1_ps(s)) {}  // NOLINT: broadcasts, as F16
  static F8 Load(const float* p) { return _mm256_loadu_ps(p); }
  void Store(float* p) const { _mm256_storeu_ps(p, v); }
  friend F8 operator+(F8 a, F8 b) { return _mm256_add_ps(a.v, b.v); }
  friend F8 operator-(F8 a, F8 b) { return _mm256_sub_ps(a.v, b.v); }
  friend F8 operator*(F8 a, F8 b) { return _mm256_mul_ps(a.v, b.v); }
  friend F8 operator/(F8 a, F8 b) { return _mm256_div_ps(a.v, b.v); }
  friend F8 operator-(F8 a) { return _mm256_sub_ps(_mm256_setzero_ps(), a.v); }
  friend M8 operator<(F8 a, F8 b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_LT_OQ)}; }
  friend M8 operator<=(F8 a, F8 b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_LE_OQ)}; }
  friend M8 operator>(F8 a, F8 b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_GT_OQ)}; }
  friend M8 operator>=(F8 a, F8 b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_GE_OQ)}; }
};
inline F8 Sqrt(F8 a) {
  return _mm256_sqrt_ps(a.v);
}
inline float Sum8(F8 v) {
  return detail::Sum8(v.v);
}
inline F8 Max(F8 a, F8 b) {
  return _mm256_max_ps(a.v, b.v);
}
inline F8 Min(F8 a, F8 b) {
  return _mm256_min_ps(a.v, b.v);
}
inline F8 Abs(F8 a) {
  return _mm256_and_ps(a.v, _mm256_castsi256_ps(_mm256_set1_epi32(INT32_MAX)));
}
inline F8 Select(M8 m, F8 a, F8 b) {
  return _mm256_blendv_ps(b.v, a.v, m.m);
}
inline F8 Rcp(F8 a) {
  return detail::Rcp8(a.v);
}
inline F8 Rsqrt(F8 a) {
  return detail::Rsqrt8(a.v);
}
inline F8 SqrtFast(F8 a) {
  return a * Rsqrt(Max(a, F8(1e-30f)));
}
inline F8 SignOf(F8 a) {
  const __m256 sign = _mm256_castsi256_ps(_mm256_set1_epi32(INT32_MIN));
  return _mm256_or_ps(_mm256_and_ps(a.v, sign), _mm256_set1_ps(1.0f));
}

/// The sum of the sixteen lanes.
inline float Sum16(F16 v) {
  return detail::Sum8(_mm256_add_ps(v.lo, v.hi));
}
/// The largest of the sixteen lanes.
inline float Max16(F16 v) {
  const __m256 m = _mm256_max_ps(v.lo, v.hi);
  __m128 s = _mm_max_ps(_mm256_castps256_ps128(m), _mm256_extractf128_ps(m, 1));
  s = _mm_max_ps(s, _mm_movehl_ps(s, s));
  return _mm_cvtss_f32(_mm_max_ss(s, _mm_shuffle_ps(s, s, 1)));
}
#endif

}  // namespace lcgi::lanes
