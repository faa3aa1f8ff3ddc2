// Check of the material libraries an OBJ file names (Wavefront MTL), before assimp reads them.
#include "lcgi/scene/objcheck.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <vector>

#include "lcgi/util/error.h"
#include "lcgi/util/files.h"

namespace lcgi {

namespace {

/// The lines of `bytes` as assimp's OBJ and MTL readers split them: at '\n', '\r', '\f' and NUL
/// ("\r\n" is one line end).
std::vector<std::string_view> Lines(std::string_view bytes) {
  std::vector<std::string_view> lines;
  size_t begin = 0;
  for (size_t i = 0; i <= bytes.size(); ++i) {
    if (i < bytes.size() && bytes[i] != '\n' && bytes[i] != '\r' && bytes[i] != '\f' &&
        bytes[i] != '\0')
      continue;
    lines.push_back(bytes.substr(begin, i - begin));
    if (i + 1 < bytes.size() && bytes[i] == '\r' && bytes[i + 1] == '\n') ++i;
    begin = i + 1;
  }
  return lines;
}

bool IsBlank(char c) {
  return c == ' ' || c == '\t' || c == '\v';
}

std::string_view TrimmedFront(std::string_view s) {
  while (!s.empty() && IsBlank(s.front())) s.remove_prefix(1);
  return s;
}

std::string_view Trimmed(std::string_view s) {
  s = TrimmedFront(s);
  while (!s.empty() && IsBlank(s.back())) s.remove_suffix(1);
  return s;
}

/// True when `line` starts with `prefix`, ignoring case.
bool StartsWithNoCase(std::string_view line, std::string_view prefix) {
  return line.size() >= prefix.size() &&
         std::equal(prefix.begin(), prefix.end(), line.begin(), [](char a, char b) {
           return std::tolower(static_cast<unsigned char>(a)) ==
                  std::tolower(static_cast<unsigned char>(b));
         });
}

/// The texture statements of MTL, matched as assimp does: by the start of the line (so
/// "map_bumpy" is a map_bump). Matched here ignoring case and leading blanks as well, which
/// refuses more than assimp would crash on, never less.
bool IsTextureStatement(std::string_view line) {
  for (std::string_view t : {"map_", "bump", "norm", "disp", "refl", "decal"})
    if (StartsWithNoCase(line, t)) return true;
  return false;
}

/// assimp 5.2's MTL reader also writes an "a" (anisotropy) statement's value, which it reads
/// on from the next lines if need be, into the current material ("a\n1 1 1" before any newmtl:
/// SIGSEGV, found by tests/fuzz/mesh_fuzz.cpp); no other statement's first letter did. Matched
/// ignoring case and leading blanks, as the textures.
bool IsAnisotropyStatement(std::string_view line) {
  return StartsWithNoCase(line, "a");
}

bool IsLineEnd(char c) {
  return c == '\n' || c == '\r' || c == '\f' || c == '\0';
}

}  // namespace

std::string MaterialLibraryLines(std::istream& in, size_t chunkBytes) {
  constexpr std::string_view kKeyword = "mtllib";
  std::string out;
  std::string line;       // the unfinished line without its leading blanks, while it may be one
  bool skipping = false;  // the unfinished line is known not to be one
  bool atStart = true;    // no byte of the unfinished line seen yet but blanks
  const auto mayBeKeyword = [&] {
    return line.compare(0, std::min(line.size(), kKeyword.size()), kKeyword, 0,
                        std::min(line.size(), kKeyword.size())) == 0;
  };
  std::vector<char> chunk(std::max<size_t>(chunkBytes, 1));
  while (in) {
    in.read(chunk.data(), static_cast<std::streamsize>(chunk.size()));
    std::string_view data(chunk.data(), static_cast<size_t>(in.gcount()));
    while (!data.empty()) {
      const size_t end =
          static_cast<size_t>(std::find_if(data.begin(), data.end(), IsLineEnd) - data.begin());
      if (!skipping) {
        std::string_view piece = data.substr(0, end);
        if (atStart) piece = TrimmedFront(piece);
        atStart = atStart && piece.empty();
        line.append(piece);
        if (!mayBeKeyword()) {
          skipping = true;
          line.clear();
        }
      }
      if (end == data.size()) break;  // the line goes on in the next piece
      if (!skipping && line.size() >= kKeyword.size()) out.append(line).push_back('\n');
      line.clear();
      skipping = false;
      atStart = true;
      data.remove_prefix(end + 1);
    }
  }
  if (!skipping && line.size() >= kKeyword.size()) out.append(line).push_back('\n');
  return out;
}

void CheckMtl(std::string_view mtl, const std::string& objPath, const std::string& mtlPath) {
  for (std::string_view line : Lines(mtl)) {
    // assimp starts a material only at "newmtl" at the very start of a line.
    if (line.starts_with("newmtl")) return;
    line = TrimmedFront(line);
    const bool texture = IsTextureStatement(line);
    if (texture || IsAnisotropyStatement(line)) {
      std::string word(line.substr(0, std::min<size_t>(line.find_first_of(" \t\v"), 32)));
      for (char& c : word)
        if (!std::isprint(static_cast<unsigned char>(c))) c = '?';
      // The line as an editor counts it: NUL and form feed end assimp's lines, not an editor's.
      const std::string_view before = mtl.substr(0, static_cast<size_t>(line.data() - mtl.data()));
      size_t number = 1;
      for (size_t k = 0; k < before.size(); ++k)
        number += before[k] == '\n' ||
                  (before[k] == '\r' && (k + 1 == before.size() || before[k + 1] != '\n'));
      throw Error(objPath + ": material library " + mtlPath + ", line " + std::to_string(number) +
                  (texture ? ": texture statement '" : ": material statement '") + word +
                  "' before the first newmtl");
    }
  }
}

void CheckObjMaterialLibraries(std::string_view obj, const std::string& objPath) {
  namespace fs = std::filesystem;
  const fs::path folder = fs::path(objPath).parent_path();
  std::set<fs::path> candidates;
  const auto add = [&](std::string_view name) {
    if (name.empty()) return;
    const fs::path p(name);
    candidates.insert(p.is_absolute() ? p : folder / p);
  };
  for (std::string_view line : Lines(obj)) {
    line = TrimmedFront(line);
    if (!line.starts_with("mtllib")) continue;
    const std::string_view rest = line.substr(6);
    add(TrimmedFront(rest));
    add(Trimmed(rest));
    for (std::string_view words = rest; !(words = TrimmedFront(words)).empty();) {
      const size_t end = std::min(words.size(), words.find_first_of(" \t\v"));
      add(words.substr(0, end));
      words.remove_prefix(end);
    }
  }
  if (objPath.size() >= 3) candidates.insert(objPath.substr(0, objPath.size() - 3) + "mtl");
  for (const fs::path& mtl : candidates) {
    std::error_code ec;
    // assimp reads no file where there is none, and fails on a folder with its own error; a
    // FIFO or a device would block it or never end.
    if (!fs::exists(mtl, ec) || fs::is_directory(mtl, ec)) continue;
    RequireRegularFile(mtl.string(), "material library");
    std::ifstream in(mtl, std::ios::binary);
    if (!in) continue;
    const std::string bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    CheckMtl(bytes, objPath, mtl.string());
  }
}

}  // namespace lcgi
