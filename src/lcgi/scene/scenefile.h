// The JSON scene reader (format: docs/scene-format.md).
#pragma once

#include <string>
#include <string_view>

#include "lcgi/scene/scene.h"
#include "lcgi/scene/sceneloader.h"

namespace lcgi {

/// Parses the JSON scene `text`. `label` names it in error messages (its path, or
/// "scenes/<name>.json" for a built-in); relative mesh paths resolve against `baseDir`
/// (empty: the working folder). `depth` counts "extends" nesting (cycles are an error).
/// Throws Error "label: field.path: what is wrong". The result has passed Scene::Validate().
[[nodiscard]] Scene ParseSceneJson(std::string_view text, const std::string& label,
                                   const std::string& baseDir, const SceneLoadOptions& options,
                                   int depth = 0);

/// Reads and parses the JSON scene file `path`.
[[nodiscard]] Scene LoadSceneFile(const std::string& path, const SceneLoadOptions& options,
                                  int depth = 0);

/// Loads the built-in scene `name` (nullopt-free: throws Error if there is none).
[[nodiscard]] Scene LoadBuiltinScene(const std::string& name, const SceneLoadOptions& options,
                                     int depth = 0);

/// Levenshtein distance (case-insensitive), for "did you mean" suggestions.
[[nodiscard]] size_t EditDistance(std::string_view a, std::string_view b);

/// The folder "$MESH_DIR/" paths resolve in: options.meshDir, else $LCGI_MESH_DIR, else
/// <project root>/../shared/meshes. `source` (optional) receives where it came from.
[[nodiscard]] std::string MeshFolder(const SceneLoadOptions& options,
                                     std::string* source = nullptr);

}  // namespace lcgi
