#include "lcgi/app/sceneargs.h"

#include <cmath>
#include <sstream>
#include <vector>

#include "lcgi/app/validators.h"
#include "lcgi/scene/sceneloader.h"
#include "lcgi/util/error.h"

namespace lcgi::app {

Vec3 ParseVec3(const std::string& text, const std::string& option) {
  std::vector<float> values;
  for (const std::string& item : SplitList(text, option)) {
    try {
      size_t used = 0;
      const float v = std::stof(item, &used);
      if (used != item.size() || !std::isfinite(v)) throw std::invalid_argument(item);
      values.push_back(v);
    } catch (const std::exception&) {
      throw Error(option + ": '" + text + "' is not a list of numbers X,Y,Z");
    }
  }
  if (values.size() != 3)
    throw Error(option + ": expected 3 comma-separated numbers, got " +
                std::to_string(values.size()));
  return {values[0], values[1], values[2]};
}

void AddSceneOptions(CLI::App& app, SceneArgs& args) {
  app.add_option("scene", args.scene, "built-in scene name or JSON scene file")
      ->capture_default_str();
  app.add_option("--mesh-dir", args.meshDir, "folder with the Stanford meshes (or $LCGI_MESH_DIR)");
  app.add_option("--light-pos", args.lightPos, "first light's position X,Y,Z")->check(NonEmpty());
  app.add_option("--light-dir", args.lightDir, "first light's direction X,Y,Z (spot axis)")
      ->check(NonEmpty());
  app.add_option("--light-intensity", args.lightIntensity, "first light's intensity R,G,B (W/sr)")
      ->check(NonEmpty());
  app.add_option("--light-type", args.lightType, "first light's type")
      ->check(CLI::IsMember({"point", "spot"}));
  app.add_option("--light-time", args.lightTime,
                 "pose of the animated light at time T (s); where a moving light starts");
  app.add_option("--camera-pos", args.cameraPos, "camera position X,Y,Z")->check(NonEmpty());
  app.add_option("--camera-target", args.cameraTarget, "camera target X,Y,Z")->check(NonEmpty());
  app.add_option("--fov", args.fov, "vertical field of view, degrees")
      ->check(FiniteRange(1, 179, "degrees"));
}

Scene LoadSceneFromArgs(const SceneArgs& args) {
  SceneLoadOptions options;
  options.meshDir = args.meshDir;
  Scene scene = LoadScene(args.scene, options);
  if (args.lightTime && !std::isfinite(*args.lightTime))
    throw Error("--light-time: must be a finite time in seconds");
  if (args.lightTime) scene.lights = LightsAt(scene, *args.lightTime);
  const bool overrideLight = !args.lightPos.empty() || !args.lightDir.empty() ||
                             !args.lightIntensity.empty() || !args.lightType.empty();
  if (overrideLight && scene.lights.empty()) scene.lights.push_back(Light{});
  if (overrideLight) scene.animation.enabled = false;  // an explicit pose wins over the path
  // Positions within the reach Scene::Validate allows, named by their option here.
  const auto position = [](const std::string& text, const std::string& option) {
    const Vec3 p = ParseVec3(text, option);
    if (!WithinReach(p)) throw Error(option + ": coordinates must be within 1e15 m of the origin");
    return p;
  };
  if (!args.lightPos.empty()) scene.lights[0].position = position(args.lightPos, "--light-pos");
  if (!args.lightDir.empty()) {
    const Vec3 d = ParseVec3(args.lightDir, "--light-dir");
    if (LengthSquared(d) == 0) throw Error("--light-dir: the direction must not be zero");
    scene.lights[0].direction = Normalize(d);
  }
  if (!args.lightIntensity.empty()) {
    const Vec3 i = ParseVec3(args.lightIntensity, "--light-intensity");
    if (MinComponent(i) < 0) throw Error("--light-intensity: intensities must not be negative");
    if (MaxComponent(i) > kMaxIntensity)
      throw Error("--light-intensity: intensities must be at most 1e30 W/sr");
    scene.lights[0].intensity = Rgb{i.x, i.y, i.z};
  }
  if (!args.lightType.empty())
    scene.lights[0].type = args.lightType == "spot" ? LightType::kSpot : LightType::kPoint;
  if (!args.cameraPos.empty()) scene.camera.position = position(args.cameraPos, "--camera-pos");
  if (!args.cameraTarget.empty())
    scene.camera.target = position(args.cameraTarget, "--camera-target");
  if (args.fov) scene.camera.fovYDeg = *args.fov;
  if ((!args.cameraPos.empty() || !args.cameraTarget.empty()) &&
      LengthSquared(scene.camera.target - scene.camera.position) == 0)
    throw Error("--camera-target: the camera looks at its own position");
  scene.Validate();
  return scene;
}

}  // namespace lcgi::app
