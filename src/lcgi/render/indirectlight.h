// The plug for indirect light: whatever computes indirect irradiance (Lightcuts over VPLs with
// point-set interpolation, thesis §3.3; a brute-force VPL sum; a test fixture) implements this
// and the Renderer adds rho * E_ind / pi at every primary hit.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "lcgi/util/math.h"

namespace lcgi {

/// The lookups at a fixed set of points (the primary hits of one view) as an IndirectLight
/// planned them, to be evaluated again each frame its values change: per point a run of (value,
/// weight) pairs, the point's irradiance being the weighted sum of the values.
struct LookupPlan {
  uint64_t source = 0;             ///< IndirectLight::PlanSource() of the light that made it
  std::vector<uint32_t> start{0};  ///< per point + 1: its pairs are [start[i], start[i + 1])
  std::vector<uint32_t> value;     ///< the light's own numbering of its values
  std::vector<float> weight;
};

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

  /// A light whose irradiance at fixed points is a fixed weighting of values that change from
  /// frame to frame (the point set's interpolation) returns an id of what the weights depend
  /// on, not 0, and implements Plan and Evaluate: the renderer then plans a view's lookups
  /// once (with PrimaryHits) and evaluates the plan in the frames after. 0: it cannot.
  [[nodiscard]] virtual uint64_t PlanSource() const { return 0; }
  /// Appends the lookups at these points to plan (its source is the caller's to set).
  virtual void Plan(std::span<const Vec3> /*p*/, std::span<const Vec3> /*n*/,
                    LookupPlan& /*plan*/) const {}
  /// out[i] = the irradiance of the plan's point i with this frame's values (out.size() points).
  virtual void Evaluate(const LookupPlan& /*plan*/, std::span<Rgb> /*out*/) const {}
};

}  // namespace lcgi
