// Reading scenes: built-in names or JSON scene files (format: docs/scene-format.md).
#pragma once

#include <string>
#include <vector>

#include "lcgi/scene/scene.h"

namespace lcgi {

struct SceneLoadOptions {
  /// Folder holding the Stanford meshes; empty = $LCGI_MESH_DIR, else ../shared/meshes
  /// relative to the project root.
  std::string meshDir;
};

/// Loads a built-in scene by name (cornell, sphere, maze, maze-rotated, colourful, buddha) or a
/// JSON scene file. Throws Error with a one-line message naming the file and field on bad input.
[[nodiscard]] Scene LoadScene(const std::string& nameOrPath, const SceneLoadOptions& options = {});

/// Names of the built-in scenes.
[[nodiscard]] std::vector<std::string> BuiltinSceneNames();

}  // namespace lcgi
