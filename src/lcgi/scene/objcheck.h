// Check of the material libraries (MTL) an OBJ file names, before assimp reads them. Format:
// Wavefront, "MTL material format" (paulbourke.net/dataformats/mtl).
#pragma once

#include <string>
#include <string_view>

namespace lcgi {

/// Throws Error("<obj path>: material library <mtl path>, line <n>: <what>", one line) if an MTL
/// file assimp would read for the OBJ file `objPath` (holding `obj`) gives a texture statement
/// (map_*, bump, norm, disp, refl, decal) before its first newmtl: assimp 5.2's MTL reader sets
/// that texture on a material that does not exist (SIGSEGV, found by tests/fuzz/mesh_fuzz.cpp).
/// The files checked are those of every `mtllib` line (the rest of the line and each of its
/// words, beside the OBJ file unless absolute) and assimp's fallback, the OBJ's path with its
/// last three characters replaced by "mtl"; names that are no readable file are skipped, as
/// assimp skips them.
void CheckObjMaterialLibraries(std::string_view obj, const std::string& objPath);

/// The check of one MTL file's bytes, `mtlPath` for the message only.
void CheckMtl(std::string_view mtl, const std::string& objPath, const std::string& mtlPath);

}  // namespace lcgi
