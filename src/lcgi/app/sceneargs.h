// The options every scene-taking sub-command shares: the scene, the mesh folder and overrides
// of the light and the camera for scripting.
#pragma once

#include <optional>
#include <string>

#include "lcgi/app/command.h"
#include "lcgi/scene/scene.h"

namespace lcgi::app {

struct SceneArgs {
  std::string scene = "cornell";  ///< built-in name or JSON file
  std::string meshDir;            ///< --mesh-dir; empty = $LCGI_MESH_DIR or ../shared/meshes
  std::string lightPos, lightDir, lightIntensity, lightType;  ///< "X,Y,Z" / "point|spot"
  std::optional<float> lightTime;  ///< pose on the scene's animation path, s
  std::string cameraPos, cameraTarget;
  std::optional<float> fov;  ///< vertical field of view, degrees
};

/// Adds the positional scene argument and the override options to a sub-command.
void AddSceneOptions(CLI::App& app, SceneArgs& args);

/// Parses "X,Y,Z" into three finite floats, or throws Error naming the option.
[[nodiscard]] Vec3 ParseVec3(const std::string& text, const std::string& option);

/// Where the commands that move the light along the scene's path start on it: --light-time,
/// else 0 s.
[[nodiscard]] inline float PathStart(const SceneArgs& args) {
  return args.lightTime.value_or(0.0f);
}

/// Loads the scene and applies the overrides; throws Error naming the option on a bad value.
[[nodiscard]] Scene LoadSceneFromArgs(const SceneArgs& args);

}  // namespace lcgi::app
