// Mesh files through assimp: OBJ (+MTL), PLY, glTF 2 (.gltf / .glb) and whatever else assimp reads.
#pragma once

#include <string>
#include <vector>

#include "lcgi/scene/scene.h"
#include "lcgi/scene/shapes.h"

namespace lcgi {

struct MeshLoadOptions {
  /// Where the file has no normals, smooth normals are generated across edges whose faces
  /// differ by less than this angle (degrees); sharper edges stay creased.
  float smoothingAngleDeg = 80;
  /// Read the materials' diffuse textures (false: the materials' colours alone).
  bool textures = true;
};

/// The triangles of a mesh file with its materials; TriMesh::slots index `materials`.
struct MeshFile {
  TriMesh mesh;
  std::vector<Material> materials;  ///< from the file (MTL Kd -> albedo, Ks, Ns, Ke)
  std::vector<bool> isDefault;      ///< per material: assimp's placeholder (the file has none)
};

/// Reads `path`: triangulated, the node hierarchy applied, normals kept where the file has
/// them, else generated. Throws Error "path: what is wrong" if the file is missing or
/// unreadable, holds no triangles, has a non-finite vertex or a colour outside [0, 1].
[[nodiscard]] MeshFile LoadMeshFile(const std::string& path, const MeshLoadOptions& options = {});

}  // namespace lcgi
