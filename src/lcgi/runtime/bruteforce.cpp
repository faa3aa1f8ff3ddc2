// Brute-force VPL sum: a scalar baseline and a SIMD kernel (AVX-512 or AVX2, vplsoa.h).
#include "lcgi/runtime/bruteforce.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <string>
#include <vector>

#include "lcgi/runtime/lanes.h"
#include "lcgi/runtime/vplsoa.h"
#include "lcgi/util/error.h"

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

#if defined(LCGI_LANES16)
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
    uint16_t m[kReceiversPerPass];
    uint32_t any = 0;
    for (uint32_t k = 0; k < kReceiversPerPass; ++k) {
      m[k] = static_cast<uint16_t>(rows[k][word] >> shift);
      any |= m[k];
    }
    if (any == 0) continue;  // no receiver of the pass sees these 16 VPLs
    AccumulateLights16(s, i, m, q, clamp);
  }
  for (uint32_t k = 0; k < nr; ++k) out[j0 + k] = q.Sum(k);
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
#if defined(LCGI_LANES16)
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
