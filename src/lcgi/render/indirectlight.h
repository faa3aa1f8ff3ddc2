// The plug for indirect light: whatever computes indirect irradiance (Lightcuts over VPLs with
// point-set interpolation, thesis §3.3; a brute-force VPL sum; a test fixture) implements this
// and the Renderer adds rho * E_ind / pi at every primary hit.
#pragma once

#include <cstddef>
#include <span>

#include "lcgi/util/math.h"

namespace lcgi {

/// Indirect irradiance at surface points, evaluated by the Renderer at the primary hits of one
/// 16-ray packet at a time, from several threads at once (implementations must be thread-safe
/// for concurrent const calls). Per-frame work (VPL update, cuts) happens before Render().
class IndirectLight {
 public:
  virtual ~IndirectLight() = default;

  /// Indirect irradiance E_ind, W/m^2, RGB, arriving at point p on the side of unit normal n.
  /// n is the shading normal turned towards the viewer.
  [[nodiscard]] virtual Rgb Irradiance(Vec3 p, Vec3 n) const = 0;

  /// The same for a batch of points (at most 16: one packet); out[i] = Irradiance(p[i], n[i]).
  /// Override to vectorise or share work between neighbouring points.
  virtual void IrradianceBatch(std::span<const Vec3> p, std::span<const Vec3> n,
                               std::span<Rgb> out) const {
    for (size_t i = 0; i < p.size(); ++i) out[i] = Irradiance(p[i], n[i]);
  }
};

}  // namespace lcgi
