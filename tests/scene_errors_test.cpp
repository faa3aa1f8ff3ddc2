// Bad scene input: each is an Error with one line naming the file, the field and the problem.
#include <gtest/gtest.h>

#include <filesystem>
#include <initializer_list>
#include <string>

#include "lcgi/scene/sceneloader.h"
#include "lcgi/util/error.h"
#include "scene_testutil.h"

namespace lcgi {
namespace {

namespace fs = std::filesystem;

constexpr const char* kBox = R"({"type": "box", "min": [0, 0, 0], "max": [1, 1, 1]})";
constexpr const char* kTriangle = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

/// Loads `path` and returns the Error's message (fails the test if it loads).
std::string ErrorOf(const std::string& path, const SceneLoadOptions& options = {}) {
  try {
    (void)LoadScene(path, options);
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.find('\n'), std::string::npos) << "not one line: " << m;
    return m;
  }
  ADD_FAILURE() << path << " loaded";
  return "";
}

/// Writes `json` to a fresh scene file and returns its load error.
std::string SceneError(const std::string& json, std::string* file = nullptr) {
  const std::string path = test::WriteFile(test::ScratchFolder() / "bad.json", json);
  if (file) *file = path;
  return ErrorOf(path);
}

/// Expects `message` to contain each of `parts`.
void ExpectMentions(const std::string& message, std::initializer_list<std::string> parts) {
  for (const std::string& p : parts)
    EXPECT_NE(message.find(p), std::string::npos) << "'" << p << "' missing from: " << message;
}

TEST(SceneErrors, MalformedJsonGivesLineAndColumn) {
  std::string file;
  const std::string m =
      SceneError("{\n  \"shapes\": [\n    {\"type\": \"box\",,}\n  ]\n}\n", &file);
  ExpectMentions(m, {file + ": ", "malformed JSON", "line 3", "column"});
}

TEST(SceneErrors, MisspeltKeySuggestsTheClosest) {
  std::string file;
  const std::string m =
      SceneError(std::string(R"({"camera": {"fov_y_dge": 40}, "shapes": [)") + kBox + "]}", &file);
  ExpectMentions(m, {file + ": camera.fov_y_dge: ", "unknown key", "did you mean 'fov_y_deg'"});
}

TEST(SceneErrors, MisspeltTopLevelKey) {
  const std::string m = SceneError(std::string(R"({"shape": [)") + kBox + "]}");
  ExpectMentions(m, {": shape: unknown key 'shape'", "'shapes'"});
}

TEST(SceneErrors, MisspeltShapeKey) {
  const std::string m = SceneError(R"({"shapes": [{"type": "sphere", "raduis": 1}]})");
  ExpectMentions(m, {"shapes[0].raduis", "did you mean 'radius'"});
}

TEST(SceneErrors, VectorWithWrongComponentCount) {
  const std::string m = SceneError(std::string(R"({"shapes": [)") + kBox +
                                   R"(], "lights": [{"type": "point", "position": [1, 2],
                                   "intensity": [1, 1, 1]}]})");
  ExpectMentions(m, {"lights[0].position: ", "expected 3 numbers", "got 2"});
}

TEST(SceneErrors, NonNumber) {
  const std::string m = SceneError(R"({"shapes": [{"type": "sphere", "radius": "big"}]})");
  ExpectMentions(m, {"shapes[0].radius: ", "expected a number", "string"});
}

TEST(SceneErrors, NegativeIntensity) {
  const std::string m = SceneError(std::string(R"({"shapes": [)") + kBox +
                                   R"(], "lights": [{"type": "point", "position": [0, 0, 0],
                                   "intensity": [1, -1, 1]}]})");
  ExpectMentions(m, {"lights[0].intensity: ", "negative"});
}

TEST(SceneErrors, AlbedoOutOfRange) {
  const std::string m = SceneError(std::string(R"({"materials": {"hot": {"albedo": [1.5, 0, 0]}},
                                   "shapes": [)") +
                                   kBox + "]}");
  ExpectMentions(m, {"materials.hot.albedo: ", "[0, 1]"});
}

TEST(SceneErrors, UnknownMaterialName) {
  const std::string m =
      SceneError(R"({"shapes": [{"type": "box", "size": [1, 1, 1], "material": "gold"}]})");
  ExpectMentions(m, {"shapes[0].material: ", "unknown material 'gold'"});
}

TEST(SceneErrors, UnknownShapeType) {
  const std::string m = SceneError(R"({"shapes": [{"type": "torus"}]})");
  ExpectMentions(m, {"shapes[0].type: ", "unknown shape 'torus'"});
}

TEST(SceneErrors, NoGeometry) {
  std::string file;
  const std::string m = SceneError(R"({"camera": {"fov_y_deg": 40}})", &file);
  ExpectMentions(m, {file + ": ", "no geometry"});
}

TEST(SceneErrors, AnimationOfAMissingLight) {
  const std::string m = SceneError(std::string(R"({"shapes": [)") + kBox +
                                   R"(], "lights": [{"type": "point", "position": [0, 0, 0],
                                   "intensity": 1}], "animation": {"light": 1}})");
  ExpectMentions(m, {"animation.light: ", "[0, 0]"});
}

TEST(SceneErrors, MissingMeshFile) {
  std::string file;
  const std::string m = SceneError(R"({"meshes": [{"file": "nowhere.obj"}]})", &file);
  ExpectMentions(m, {file + ": meshes[0].file: ", "nowhere.obj", "not found"});
}

TEST(SceneErrors, UnreadableMesh) {
  const fs::path dir = test::ScratchFolder();
  std::string garbage;
  for (int i = 0; i < 4096; ++i) garbage += static_cast<char>((i * 7919 + 13) % 251);
  test::WriteFile(dir / "junk.ply", garbage);
  const std::string file =
      test::WriteFile(dir / "scene.json", R"({"meshes": [{"file": "junk.ply"}]})");
  ExpectMentions(ErrorOf(file), {file + ": meshes[0].file: ", "junk.ply"});
}

TEST(SceneErrors, MeshWithoutTriangles) {
  const fs::path dir = test::ScratchFolder();
  test::WriteFile(dir / "points.obj", "v 0 0 0\nv 1 0 0\n");
  const std::string file =
      test::WriteFile(dir / "scene.json", R"({"meshes": [{"file": "points.obj"}]})");
  ExpectMentions(ErrorOf(file), {"meshes[0].file: ", "points.obj"});
}

TEST(SceneErrors, NanVertex) {
  const fs::path dir = test::ScratchFolder();
  test::WriteFile(dir / "nan.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  const std::string file =
      test::WriteFile(dir / "scene.json", R"({"meshes": [{"file": "nan.obj"}]})");
  ExpectMentions(ErrorOf(file), {file + ": meshes[0].file: ", "nan.obj", "not a finite number"});
}

TEST(SceneErrors, MtlColourOutOfRange) {
  const fs::path dir = test::ScratchFolder();
  test::WriteFile(dir / "t.obj", std::string("mtllib t.mtl\nusemtl m\n") + kTriangle);
  test::WriteFile(dir / "t.mtl", "newmtl m\nKd 2 0 0\n");
  const std::string file =
      test::WriteFile(dir / "scene.json", R"({"meshes": [{"file": "t.obj"}]})");
  ExpectMentions(ErrorOf(file), {"meshes[0].file: ", "t.obj", "material 'm'", "Kd"});
}

TEST(SceneErrors, UnknownSceneName) {
  const std::string m = ErrorOf("cornel");
  ExpectMentions(m, {"cornel: ", "unknown scene", "did you mean 'cornell'"});
}

TEST(SceneErrors, MissingSceneFile) {
  ExpectMentions(ErrorOf("/nonexistent/x.json"), {"/nonexistent/x.json: ", "not found"});
}

TEST(SceneErrors, ExtendsCycle) {
  const fs::path dir = test::ScratchFolder();
  test::WriteFile(dir / "a.json", R"({"extends": "b.json"})");
  test::WriteFile(dir / "b.json", R"({"extends": "a.json"})");
  ExpectMentions(ErrorOf((dir / "a.json").string()), {"extends: ", "cycle"});
}

TEST(SceneErrors, CameraLookingAtItself) {
  const std::string m = SceneError(std::string(R"({"camera": {"position": [1, 1, 1],
                                   "target": [1, 1, 1]}, "shapes": [)") +
                                   kBox + "]}");
  ExpectMentions(m, {"camera.target: "});
}

}  // namespace
}  // namespace lcgi
