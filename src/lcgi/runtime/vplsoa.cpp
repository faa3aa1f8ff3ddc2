// VPLs as a structure of arrays.
#include "lcgi/runtime/vplsoa.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <string>

#include "lcgi/util/error.h"

namespace lcgi {

void SoaLights::Assign(std::span<const Vpl> vpls, std::span<const Rgb> intensity) {
  if (intensity.size() != vpls.size())
    throw Error("SoaLights: " + std::to_string(intensity.size()) + " intensities for " +
                std::to_string(vpls.size()) + " VPLs");
  count = static_cast<uint32_t>(vpls.size());
  padded = (count + kWidth - 1) / kWidth * kWidth;
  for (auto* v : {&x, &y, &z, &nx, &ny, &nz, &r, &g, &b}) {
    v->resize(padded);
    std::fill(v->begin() + count, v->end(), 0.0f);
  }
  std::fill(x.begin() + count, x.end(), 1e30f);  // far away, black
  // (In parallel: once per frame, and the arrays are larger than the caches at 65k VPLs.)
  tbb::parallel_for(tbb::blocked_range<uint32_t>(0, count, 4096), [&](const auto& range) {
    for (uint32_t i = range.begin(); i < range.end(); ++i) {
      x[i] = vpls[i].position.x, y[i] = vpls[i].position.y, z[i] = vpls[i].position.z;
      nx[i] = vpls[i].normal.x, ny[i] = vpls[i].normal.y, nz[i] = vpls[i].normal.z;
      r[i] = intensity[i].r, g[i] = intensity[i].g, b[i] = intensity[i].b;
    }
  });
}

}  // namespace lcgi
