// The light motion of `view` (Space), `animate` and `bench frame`: the scene's light animation
// (LightsAt, thesis §5.1), or, for a scene without one, the first light swinging along x by a
// tenth of the scene's diagonal either side of its position (period 10 s), so every scene moves.
#pragma once

#include <vector>

#include "lcgi/scene/scene.h"

namespace lcgi::app {

/// The lights at time t, s: LightsAt(scene, t) when the scene has an animation, else the
/// fallback swing of the first light (no lights: none).
[[nodiscard]] std::vector<Light> MovingLights(const Scene& scene, float t);

/// Whether MovingLights uses the scene's own animation.
[[nodiscard]] inline bool HasOwnAnimation(const Scene& scene) {
  return scene.animation.enabled && scene.animation.light >= 0 &&
         scene.animation.light < static_cast<int>(scene.lights.size());
}

}  // namespace lcgi::app
