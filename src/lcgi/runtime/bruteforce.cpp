// Brute-force VPL sum: a scalar baseline and a SIMD kernel (AVX-512 or AVX2).
#include "lcgi/runtime/bruteforce.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <string>
#include <vector>

#include "lcgi/runtime/lanes.h"
#include "lcgi/runtime/vplsoa.h"
#include "lcgi/util/error.h"

#if defined(__AVX512F__) || defined(__AVX2__)
#include <immintrin.h>
#endif

namespace lcgi {
namespace {

constexpr uint32_t kReceiversPerPass = 4;

// The thesis' baseline: every receiver, every VPL, one bit test each.
void ScalarRange(std::span<const Vpl> vpls, std::span<const Rgb> intensity,
                 std::span<const SurfacePoint> receivers, const BitMatrix& visibility,
                 std::span<Rgb> out, uint32_t begin, uint32_t end, float clamp) {
  for (uint32_t j = begin; j < end; ++j) {
    const Vec3 x = receivers[j].position, n = receivers[j].normal;
    const BitRow row = visibility.Row(j);
    Rgb e;
    for (uint32_t i = 0; i < vpls.size(); ++i) {
      if (!row.Test(i)) continue;
      const Vec3 d = vpls[i].position - x;
      const float d2 = Dot(d, d);
      const float ct = std::max(0.0f, Dot(n, d));
      const float cp = std::max(0.0f, -Dot(vpls[i].normal, d));
      if (d2 <= 0) continue;
      float mg = ct * cp / (d2 * d2);
      if (clamp > 0) mg = std::min(mg, clamp);
      e += intensity[i] * mg;
    }
    out[j] = e;
  }
}

#if defined(__AVX512F__)
// Four receivers against 16 VPLs per step; the 16 visibility bits of each receiver are its mask.
void SimdPass(const SoaLights& s, std::span<const SurfacePoint> receivers, const BitMatrix& vis,
              std::span<Rgb> out, uint32_t j0, uint32_t nr, float clamp) {
  FourReceivers q;
  const uint64_t* rows[kReceiversPerPass];
  for (uint32_t k = 0; k < kReceiversPerPass; ++k) {
    const uint32_t j = j0 + std::min(k, nr - 1);
    q.Set(k, receivers[j].position, receivers[j].normal);
    rows[k] = vis.RowWords(j);
  }
  for (uint32_t i = 0; i < s.padded; i += SoaLights::kWidth) {
    const uint32_t word = i >> 6, shift = i & 63;
    __mmask16 m[kReceiversPerPass];
    uint32_t any = 0;
    for (uint32_t k = 0; k < kReceiversPerPass; ++k) {
      m[k] = static_cast<__mmask16>(rows[k][word] >> shift);
      any |= m[k];
    }
    if (any == 0) continue;  // no receiver of the pass sees these 16 VPLs
    AccumulateLights16(s, i, m, q, clamp);
  }
  for (uint32_t k = 0; k < nr; ++k)
    out[j0 + k] = Rgb(lanes::Sum16(q.r[k]), lanes::Sum16(q.g[k]), lanes::Sum16(q.b[k]));
}
#elif defined(__AVX2__)
constexpr uint32_t kWidth = 8;  // SoaLights pads to 16, a multiple

inline float Sum8(__m256 v) {
  const __m128 s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  const __m128 t = _mm_add_ps(s, _mm_movehl_ps(s, s));
  return _mm_cvtss_f32(_mm_add_ss(t, _mm_shuffle_ps(t, t, 1)));
}

void SimdPass(const SoaLights& s, std::span<const SurfacePoint> receivers, const BitMatrix& vis,
              std::span<Rgb> out, uint32_t j0, uint32_t nr, float clamp) {
  __m256 px[kReceiversPerPass], py[kReceiversPerPass], pz[kReceiversPerPass];
  __m256 qx[kReceiversPerPass], qy[kReceiversPerPass], qz[kReceiversPerPass];
  __m256 ar[kReceiversPerPass], ag[kReceiversPerPass], ab[kReceiversPerPass];
  const uint64_t* rows[kReceiversPerPass];
  for (uint32_t k = 0; k < kReceiversPerPass; ++k) {
    const uint32_t j = j0 + std::min(k, nr - 1);
    px[k] = _mm256_set1_ps(receivers[j].position.x);
    py[k] = _mm256_set1_ps(receivers[j].position.y);
    pz[k] = _mm256_set1_ps(receivers[j].position.z);
    qx[k] = _mm256_set1_ps(receivers[j].normal.x);
    qy[k] = _mm256_set1_ps(receivers[j].normal.y);
    qz[k] = _mm256_set1_ps(receivers[j].normal.z);
    ar[k] = ag[k] = ab[k] = _mm256_setzero_ps();
    rows[k] = vis.RowWords(j);
  }
  const __m256 zero = _mm256_setzero_ps();
  const __m256 negClamp = _mm256_set1_ps(clamp > 0 ? -clamp : -kInfinity);  // -inf: off
  const __m256i bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
  for (uint32_t i = 0; i < s.padded; i += kWidth) {
    const uint32_t word = i >> 6, shift = i & 63;
    uint32_t m[kReceiversPerPass], any = 0;
    for (uint32_t k = 0; k < kReceiversPerPass; ++k) {
      m[k] = static_cast<uint32_t>(rows[k][word] >> shift) & 0xffu;
      any |= m[k];
    }
    if (any == 0) continue;
    const __m256 vx = _mm256_loadu_ps(&s.x[i]), vy = _mm256_loadu_ps(&s.y[i]),
                 vz = _mm256_loadu_ps(&s.z[i]);
    const __m256 mx = _mm256_loadu_ps(&s.nx[i]), my = _mm256_loadu_ps(&s.ny[i]),
                 mz = _mm256_loadu_ps(&s.nz[i]);
    const __m256 ir = _mm256_loadu_ps(&s.r[i]), ig = _mm256_loadu_ps(&s.g[i]),
                 ib = _mm256_loadu_ps(&s.b[i]);
    for (uint32_t k = 0; k < kReceiversPerPass; ++k) {
      const __m256 mask = _mm256_castsi256_ps(_mm256_cmpeq_epi32(
          _mm256_and_si256(_mm256_set1_epi32(static_cast<int>(m[k])), bit), bit));
      const __m256 dx = _mm256_sub_ps(vx, px[k]), dy = _mm256_sub_ps(vy, py[k]),
                   dz = _mm256_sub_ps(vz, pz[k]);
      const __m256 d2 = _mm256_fmadd_ps(dz, dz, _mm256_fmadd_ps(dy, dy, _mm256_mul_ps(dx, dx)));
      __m256 ct = _mm256_fmadd_ps(qz[k], dz, _mm256_fmadd_ps(qy[k], dy, _mm256_mul_ps(qx[k], dx)));
      __m256 cp = _mm256_fmadd_ps(mz, dz, _mm256_fmadd_ps(my, dy, _mm256_mul_ps(mx, dx)));
      ct = _mm256_max_ps(ct, zero);
      cp = _mm256_min_ps(cp, zero);
      __m256 w = _mm256_mul_ps(_mm256_mul_ps(ct, cp), _mm256_rcp_ps(_mm256_mul_ps(d2, d2)));
      w = _mm256_and_ps(_mm256_max_ps(w, negClamp), mask);
      ar[k] = _mm256_fnmadd_ps(w, ir, ar[k]);
      ag[k] = _mm256_fnmadd_ps(w, ig, ag[k]);
      ab[k] = _mm256_fnmadd_ps(w, ib, ab[k]);
    }
  }
  for (uint32_t k = 0; k < nr; ++k) out[j0 + k] = Rgb(Sum8(ar[k]), Sum8(ag[k]), Sum8(ab[k]));
}
#endif

}  // namespace

void BruteForceIrradiance(std::span<const Vpl> vpls, std::span<const Rgb> intensity,
                          std::span<const SurfacePoint> receivers, const BitMatrix& visibility,
                          std::span<Rgb> out, const BruteForceOptions& options) {
  if (intensity.size() != vpls.size())
    throw Error("BruteForceIrradiance: " + std::to_string(intensity.size()) + " intensities for " +
                std::to_string(vpls.size()) + " VPLs");
  if (visibility.rows() != receivers.size() || visibility.cols() != vpls.size())
    throw Error("BruteForceIrradiance: visibility is " + std::to_string(visibility.rows()) + " x " +
                std::to_string(visibility.cols()) + ", expected " +
                std::to_string(receivers.size()) + " receivers x " + std::to_string(vpls.size()) +
                " VPLs");
  if (out.size() != receivers.size())
    throw Error("BruteForceIrradiance: output has " + std::to_string(out.size()) + " entries for " +
                std::to_string(receivers.size()) + " receivers");
  const auto m = static_cast<uint32_t>(receivers.size());
  if (m == 0) return;
#if defined(__AVX512F__) || defined(__AVX2__)
  if (options.vectorised && !vpls.empty()) {
    SoaLights soa;
    soa.Assign(vpls, intensity);
    const uint32_t passes = (m + kReceiversPerPass - 1) / kReceiversPerPass;
    auto run = [&](uint32_t p0, uint32_t p1) {
      for (uint32_t p = p0; p < p1; ++p) {
        const uint32_t j0 = p * kReceiversPerPass;
        SimdPass(soa, receivers, visibility, out, j0, std::min(kReceiversPerPass, m - j0),
                 options.clamp);
      }
    };
    if (options.parallel) {
      tbb::parallel_for(tbb::blocked_range<uint32_t>(0, passes, 8),
                        [&](const tbb::blocked_range<uint32_t>& r) { run(r.begin(), r.end()); });
    } else {
      run(0, passes);
    }
    return;
  }
#endif
  if (options.parallel) {
    tbb::parallel_for(tbb::blocked_range<uint32_t>(0, m, 16),
                      [&](const tbb::blocked_range<uint32_t>& r) {
                        ScalarRange(vpls, intensity, receivers, visibility, out, r.begin(), r.end(),
                                    options.clamp);
                      });
  } else {
    ScalarRange(vpls, intensity, receivers, visibility, out, 0, m, options.clamp);
  }
}

}  // namespace lcgi
