// Check of the material libraries (MTL) an OBJ file names, before assimp reads them. Format:
// Wavefront, "MTL material format" (paulbourke.net/dataformats/mtl).
#pragma once

#include <cstddef>
#include <istream>
#include <string>
#include <string_view>

namespace lcgi {

/// The lines of the stream that start, after blanks, with "mtllib" (the lines as assimp splits
/// them: at '\n', '\r', '\f' and NUL), each without its leading blanks and followed by '\n'.
/// Reads the stream in pieces of `chunkBytes`, so that a large mesh file is not held in memory
/// for a check that needs only these lines.
std::string MaterialLibraryLines(std::istream& in, size_t chunkBytes = size_t{1} << 20);

/// Throws Error("<obj path>: material library <mtl path>, line <n>: <what>", one line) if an MTL
/// file assimp would read for the OBJ file `objPath` (`obj`: its bytes, or only its mtllib
/// lines, MaterialLibraryLines) gives a texture statement
/// (map_*, bump, norm, disp, refl, decal) before its first newmtl: assimp 5.2's MTL reader sets
/// that texture on a material that does not exist (SIGSEGV, found by tests/fuzz/mesh_fuzz.cpp);
/// likewise an anisotropy statement ("a..."; "material statement" in the message).
/// The files checked are those of every `mtllib` line (the rest of the line and each of its
/// words, beside the OBJ file unless absolute) and assimp's fallback, the OBJ's path with its
/// last three characters replaced by "mtl"; names that are no readable file are skipped, as
/// assimp skips them.
void CheckObjMaterialLibraries(std::string_view obj, const std::string& objPath);

/// The check of one MTL file's bytes, `mtlPath` for the message only.
void CheckMtl(std::string_view mtl, const std::string& objPath, const std::string& mtlPath);

}  // namespace lcgi
