// Built-in shapes of the scene files: box, quad, sphere, dodecahedron and a helical ramp.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "lcgi/scene/texture.h"
#include "lcgi/scene/transform.h"
#include "lcgi/util/math.h"

namespace lcgi {

/// An indexed triangle mesh in object space with one shading normal per vertex; faces that
/// should look flat have their own vertices. Triangles are counter-clockwise seen from the side
/// their normals point to.
struct TriMesh {
  std::vector<Vec3> positions;
  std::vector<Vec3> normals;  ///< one unit normal per position
  std::vector<TexCoord> uvs;  ///< one per position, or empty (no texture coordinates)
  std::vector<std::array<uint32_t, 3>> triangles;
  std::vector<uint32_t> slots;  ///< per-triangle material slot of the mesh file; empty = all 0

  /// Appends a flat triangle whose winding is chosen so that its normal points along `outward`.
  void AddFlatTriangle(Vec3 a, Vec3 b, Vec3 c, Vec3 outward);
  /// Appends a flat planar quad a-b-c-d (in order around it) facing `outward`: 2 triangles.
  void AddFlatQuad(Vec3 a, Vec3 b, Vec3 c, Vec3 d, Vec3 outward);
  /// Applies `t` to positions and normals, flipping windings if it mirrors.
  void ApplyTransform(const Transform& t);
  /// Replaces the normals of triangles [firstTriangle, end) (whose vertices no earlier triangle
  /// uses) by smooth ones: each corner averages the area-weighted normals of the faces around
  /// its position that differ from its own face by at most `maxAngleDeg`; corners across a
  /// sharper crease get their own vertex.
  void GenerateSmoothNormals(size_t firstTriangle, float maxAngleDeg);
};

/// The six faces of a box, as bits for MakeBox's `omitFaces`.
enum BoxFace : uint8_t {
  kFaceNegX = 1,
  kFacePosX = 2,
  kFaceNegY = 4,
  kFacePosY = 8,
  kFaceNegZ = 16,
  kFacePosZ = 32,
};

/// Axis-aligned box [lower, upper]: 12 triangles (2 per face), flat normals pointing out (or
/// in when `inward`, e.g. a room seen from inside); faces in `omitFaces` are left out.
[[nodiscard]] TriMesh MakeBox(Vec3 lower, Vec3 upper, bool inward = false, uint8_t omitFaces = 0);

/// Planar quad through 4 corners in order around it: 2 triangles, facing the side from which
/// the corners run counter-clockwise.
[[nodiscard]] TriMesh MakeQuad(const std::array<Vec3, 4>& corners);

/// Icosphere: the icosahedron with each triangle split into 4 `subdivisions` times
/// (20 * 4^subdivisions triangles), vertices on the sphere, smooth radial normals pointing out
/// (in when `inward`: the inside of a sphere seen from within).
[[nodiscard]] TriMesh MakeSphere(Vec3 centre, float radius, int subdivisions, bool inward = false);

/// Regular dodecahedron with circumradius `radius`: 12 flat pentagons, 36 triangles.
[[nodiscard]] TriMesh MakeDodecahedron(Vec3 centre, float radius);

/// A helical ramp: a solid ribbon winding up about the y axis.
struct SpiralOptions {
  Vec3 centre{0, 0, 0};      ///< centre of the bottom of the helix
  float innerRadius = 0.2;   ///< m
  float outerRadius = 0.5;   ///< m
  float height = 1;          ///< rise from the bottom to the top of the ramp, m
  float turns = 2;           ///< full turns
  float thickness = 0.05;    ///< vertical thickness of the ribbon, m
  int segmentsPerTurn = 64;  ///< resolution: 8 triangles per segment (+4 for the end caps)
};

/// The ramp of `options`: smooth normals along its four long faces, flat end caps;
/// 8 * segments + 4 triangles with segments = round(turns * segmentsPerTurn).
[[nodiscard]] TriMesh MakeSpiral(const SpiralOptions& options);

}  // namespace lcgi
