// Indirect light read back from the point set (thesis §3.3): the renderer's IndirectLight over a
// PointSet whose per-point irradiance was computed for this frame.
#pragma once

#include <span>

#include "lcgi/render/indirectlight.h"
#include "lcgi/runtime/pointset.h"

namespace lcgi {

/// How the irradiance of the point set is read at a shading point.
enum class Lookup : uint8_t {
  kInterpolate,  ///< Shepard interpolation (the default)
  kNearest,      ///< the nearest point's value (the thesis' difference images, §5.3)
};

/// IndirectLight over a point set and its per-point irradiance (W/m^2, RGB, indexed like the
/// points the PointSet was built from). The values must stay alive and unchanged while the
/// light is used (it lays them out for the interpolation when it is made: one per frame).
class PointSetLight final : public IndirectLight {
 public:
  PointSetLight(const PointSet& points, std::span<const Rgb> irradiance, Lookup lookup)
      : points_(points), irradiance_(irradiance), lookup_(lookup) {
    if (lookup == Lookup::kInterpolate) laidOut_ = points.Layout(irradiance);
  }

  /// The next frame's irradiance (the same rules), reusing the layout's memory.
  void SetIrradiance(std::span<const Rgb> irradiance) {
    irradiance_ = irradiance;
    if (lookup_ == Lookup::kInterpolate) points_.Layout(irradiance, laidOut_);
  }

  [[nodiscard]] Rgb Irradiance(Vec3 p, Vec3 n) const override {
    if (lookup_ == Lookup::kInterpolate) return points_.Interpolate(p, n, laidOut_);
    const int j = points_.Nearest(p, n);
    return j < 0 ? Rgb{} : irradiance_[j];
  }

  void IrradianceBatch(std::span<const Vec3> p, std::span<const Vec3> n,
                       std::span<Rgb> out) const override {
    if (lookup_ != Lookup::kInterpolate) return IndirectLight::IrradianceBatch(p, n, out);
    points_.InterpolateBatch(p, n, laidOut_, out);
  }

  /// The point set's weights depend on the points and the lookup only.
  [[nodiscard]] uint64_t PlanSource() const override {
    return 2 * points_.id() + (lookup_ == Lookup::kNearest ? 1 : 0);
  }
  void Plan(std::span<const Vec3> p, std::span<const Vec3> n, LookupPlan& plan) const override {
    if (lookup_ == Lookup::kInterpolate)
      return points_.InterpolationWeightsBatch(p, n, plan.value, plan.weight, plan.start);
    for (size_t i = 0; i < p.size(); ++i) {
      if (const int j = points_.Nearest(p[i], n[i]); j >= 0) {
        plan.value.push_back(static_cast<uint32_t>(j));
        plan.weight.push_back(1);
      }
      plan.start.push_back(static_cast<uint32_t>(plan.value.size()));
    }
  }
  void Evaluate(const LookupPlan& plan, std::span<Rgb> out) const override {
    for (size_t i = 0; i < out.size(); ++i) {
      Rgb e;
      for (uint32_t k = plan.start[i]; k < plan.start[i + 1]; ++k)
        if (plan.value[k] < irradiance_.size()) e += irradiance_[plan.value[k]] * plan.weight[k];
      out[i] = e;
    }
  }

 private:
  const PointSet& points_;
  std::span<const Rgb> irradiance_;
  Lookup lookup_;
  PointSet::GridValues laidOut_;  // for Lookup::kInterpolate
};

}  // namespace lcgi
