// Structure check of binary glTF (GLB) files before assimp reads them. Format: the glTF 2.0
// specification, section "GLB File Format Specification" (registry.khronos.org/glTF).
#pragma once

#include <cstdint>
#include <istream>
#include <string>
#include <string_view>

namespace lcgi {

/// True when `bytes` begin like a GLB file: the magic "glTF".
[[nodiscard]] bool LooksLikeGlb(std::string_view bytes);

/// Throws Error("<path>: not a valid GLB file: <what>", one line) unless the GLB header and its
/// chunk headers hold together: the magic, version 2, a total length of at least the header
/// and at most the file's size (fileBytes), a first chunk of type JSON, and every chunk inside
/// that length. Reads only the headers, from `in`. assimp 5.2 allocates whatever the JSON chunk
/// claims before it checks it (4 GB for a 596-byte file whose length field is 0xffffffff).
void CheckGlbStructure(std::istream& in, uint64_t fileBytes, const std::string& path);

}  // namespace lcgi
