// Structure check of PLY files before assimp reads them. Format: G. Turk, "The PLY Polygon File
// Format" (1994), paulbourke.net/dataformats/ply.
#pragma once

#include <string>
#include <string_view>

namespace lcgi {

/// True when `bytes` begin like a PLY file: a first line "ply".
[[nodiscard]] bool LooksLikePly(std::string_view bytes);

/// Throws Error("<path>: not a valid PLY file: <what>", one line) unless `bytes` are a complete
/// PLY file: a header of known lines (format, element, property, comment, obj_info) ending in
/// end_header, and a body holding every element instance the header declares (binary: walked by
/// the property sizes, list counts read in the file's byte order; ASCII: that many numbers),
/// each face with at least 3 vertex indices. assimp 5.2's PLY reader follows a broken header or
/// a short body out of its buffer (SIGSEGV, found by tests/fuzz/mesh_fuzz.cpp), its triangulation
/// aborts on a face without indices, and it reserves whatever counts a header claims, so it is
/// only given files this accepts.
void CheckPlyStructure(std::string_view bytes, const std::string& path);

}  // namespace lcgi
