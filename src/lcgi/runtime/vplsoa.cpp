// VPLs as a structure of arrays.
#include "lcgi/runtime/vplsoa.h"

#include <string>

#include "lcgi/util/error.h"

namespace lcgi {

void SoaLights::Assign(std::span<const Vpl> vpls, std::span<const Rgb> intensity) {
  if (intensity.size() != vpls.size())
    throw Error("SoaLights: " + std::to_string(intensity.size()) + " intensities for " +
                std::to_string(vpls.size()) + " VPLs");
  count = static_cast<uint32_t>(vpls.size());
  padded = (count + kWidth - 1) / kWidth * kWidth;
  for (auto* v : {&x, &y, &z, &nx, &ny, &nz, &r, &g, &b}) v->assign(padded, 0);
  for (uint32_t i = count; i < padded; ++i) x[i] = 1e30f;  // far away, black
  for (uint32_t i = 0; i < count; ++i) {
    x[i] = vpls[i].position.x, y[i] = vpls[i].position.y, z[i] = vpls[i].position.z;
    nx[i] = vpls[i].normal.x, ny[i] = vpls[i].normal.y, nz[i] = vpls[i].normal.z;
    r[i] = intensity[i].r, g[i] = intensity[i].g, b[i] = intensity[i].b;
  }
}

}  // namespace lcgi
