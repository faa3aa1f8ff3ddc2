#include "lcgi/app/viewanimation.h"

#include <cmath>

namespace lcgi::app {

std::vector<Light> MovingLights(const Scene& scene, float t) {
  if (HasOwnAnimation(scene) || scene.lights.empty()) return LightsAt(scene, t);
  std::vector<Light> lights = scene.lights;
  const Bounds3 b = scene.Bounds();
  const float swing = 0.1f * Length(b.upper - b.lower);
  lights[0].position.x += swing * std::sin(2 * kPi * t / 10);
  return lights;
}

}  // namespace lcgi::app
