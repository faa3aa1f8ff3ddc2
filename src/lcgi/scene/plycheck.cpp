// Structure check of PLY files (G. Turk, "The PLY Polygon File Format", 1994).
#include "lcgi/scene/plycheck.h"

#include <charconv>
#include <cstdint>
#include <cstring>
#include <vector>

#include "lcgi/util/error.h"

namespace lcgi {

namespace {

enum class Format { kNone, kAscii, kLittleEndian, kBigEndian };

struct Type {
  int bytes = 0;  ///< 0 = not a PLY type
  bool integer = false;
  bool isSigned = false;
};

Type TypeOf(std::string_view name) {
  static const struct {
    const char* names[2];
    Type type;
  } kTypes[] = {
      {{"char", "int8"}, {1, true, true}},      {{"uchar", "uint8"}, {1, true, false}},
      {{"short", "int16"}, {2, true, true}},    {{"ushort", "uint16"}, {2, true, false}},
      {{"int", "int32"}, {4, true, true}},      {{"uint", "uint32"}, {4, true, false}},
      {{"float", "float32"}, {4, false, true}}, {{"double", "float64"}, {8, false, true}},
  };
  for (const auto& t : kTypes)
    if (name == t.names[0] || name == t.names[1]) return t.type;
  return {};
}

struct Property {
  Type value;
  Type count;            ///< bytes == 0: a scalar, else a list with counts of this type
  bool polygon = false;  ///< face vertex_indices: at least 3 (assimp aborts on fewer)
};

struct Element {
  std::string name;
  uint64_t count = 0;
  std::vector<Property> properties;
};

std::vector<std::string_view> Words(std::string_view line) {
  std::vector<std::string_view> words;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
  return words;
}

/// A header word as it may appear in a one-line message: printable ASCII, at most 24 characters.
std::string Printable(std::string_view word) {
  std::string out;
  for (char c : word.substr(0, 24)) out += c >= 0x20 && c < 0x7f ? c : '?';
  if (word.size() > 24) out += "...";
  return out;
}

bool ParseCount(std::string_view word, uint64_t& out) {
  const auto [end, ec] = std::from_chars(word.data(), word.data() + word.size(), out);
  return ec == std::errc() && end == word.data() + word.size();
}

/// Reads an integer of type t at p in the file's byte order.
int64_t ReadInteger(const char* p, const Type& t, bool bigEndian) {
  uint64_t u = 0;
  for (int i = 0; i < t.bytes; ++i) {
    const auto byte = static_cast<uint8_t>(p[bigEndian ? i : t.bytes - 1 - i]);
    u = u << 8 | byte;
  }
  if (t.isSigned && t.bytes < 8 && (u >> (8 * t.bytes - 1)) & 1) u |= ~uint64_t{0} << (8 * t.bytes);
  return static_cast<int64_t>(u);
}

/// Largest count a list count of type t can hold.
int64_t MaxOf(const Type& t) {
  return t.isSigned ? (int64_t{1} << (8 * t.bytes - 1)) - 1 : (int64_t{1} << (8 * t.bytes)) - 1;
}

}  // namespace

bool LooksLikePly(std::string_view bytes) {
  return bytes.starts_with("ply\n") || bytes.starts_with("ply\r\n");
}

void CheckPlyStructure(std::string_view bytes, const std::string& path) {
  const auto fail = [&path](const std::string& what) {
    return Error(path + ": not a valid PLY file: " + what);
  };
  size_t pos = 0;
  int lineNumber = 0;
  std::string_view line;
  const auto nextLine = [&]() {
    const size_t end = bytes.find('\n', pos);
    if (end == std::string_view::npos) return false;
    line = bytes.substr(pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos = end + 1;
    ++lineNumber;
    return true;
  };
  if (!nextLine() || line != "ply") throw fail("it does not start with a line 'ply'");

  Format format = Format::kNone;
  std::vector<Element> elements;
  for (bool ended = false; !ended;) {
    if (!nextLine()) throw fail("the header has no end_header line");
    const std::string at = "header line " + std::to_string(lineNumber);
    const std::vector<std::string_view> w = Words(line);
    if (w.empty()) throw fail(at + " is empty");
    if (w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "format") {
      if (format != Format::kNone) throw fail(at + ": a second format line");
      if (w.size() != 3 || w[2] != "1.0") throw fail(at + ": expected 'format <type> 1.0'");
      if (w[1] == "ascii")
        format = Format::kAscii;
      else if (w[1] == "binary_little_endian")
        format = Format::kLittleEndian;
      else if (w[1] == "binary_big_endian")
        format = Format::kBigEndian;
      else
        throw fail(at + ": unknown format '" + Printable(w[1]) + "'");
    } else if (w[0] == "element") {
      if (format == Format::kNone) throw fail(at + ": an element before the format line");
      uint64_t count = 0;
      if (w.size() != 3 || !ParseCount(w[2], count) || count > UINT32_MAX)
        throw fail(at + ": expected 'element <name> <count>' with a count below 2^32");
      elements.push_back({std::string(w[1]), count, {}});
    } else if (w[0] == "property") {
      if (elements.empty()) throw fail(at + ": a property before any element");
      Property p;
      if (w.size() == 5 && w[1] == "list") {
        p.count = TypeOf(w[2]);
        p.value = TypeOf(w[3]);
        if (!p.count.integer || !p.value.bytes)
          throw fail(at + ": expected 'property list <integer type> <type> <name>'");
        p.polygon =
            elements.back().name == "face" && (w[4] == "vertex_indices" || w[4] == "vertex_index");
      } else {
        p.value = TypeOf(w.size() == 3 ? w[1] : std::string_view());
        if (!p.value.bytes) throw fail(at + ": expected 'property <type> <name>'");
      }
      elements.back().properties.push_back(p);
    } else if (w[0] == "end_header") {
      if (w.size() != 1) throw fail(at + ": expected 'end_header' alone");
      ended = true;
    } else {
      throw fail(at + ": unknown keyword '" + Printable(w[0]) + "'");
    }
  }
  if (format == Format::kNone) throw fail("the header has no format line");
  for (const Element& e : elements)
    if (e.count > 0 && e.properties.empty())
      throw fail("element '" + Printable(e.name) + "' has instances but no properties");

  const auto shortBody = [&](const Element& e, uint64_t i) {
    return fail("the body ends at " + Printable(e.name) + " " + std::to_string(i) + " of the " +
                std::to_string(e.count) + " the header declares");
  };
  if (format != Format::kAscii) {
    const bool big = format == Format::kBigEndian;
    const uint64_t size = bytes.size();
    uint64_t p = pos;
    for (const Element& e : elements)
      for (uint64_t i = 0; i < e.count; ++i)
        for (const Property& prop : e.properties) {
          if (!prop.count.bytes) {
            if (size - p < static_cast<uint64_t>(prop.value.bytes)) throw shortBody(e, i);
            p += prop.value.bytes;
            continue;
          }
          if (size - p < static_cast<uint64_t>(prop.count.bytes)) throw shortBody(e, i);
          const int64_t n = ReadInteger(bytes.data() + p, prop.count, big);
          p += prop.count.bytes;
          if (n < 0)
            throw fail(Printable(e.name) + " " + std::to_string(i) + ": a negative list length");
          if (prop.polygon && n < 3)
            throw fail("face " + std::to_string(i) + " has fewer than 3 vertex indices");
          if ((size - p) / prop.value.bytes < static_cast<uint64_t>(n)) throw shortBody(e, i);
          p += static_cast<uint64_t>(n) * prop.value.bytes;
        }
    return;
  }

  // ASCII: whitespace-separated numbers (integers for integer types), lists as a count and
  // that many numbers.
  const char* p = bytes.data() + pos;
  const char* const end = bytes.data() + bytes.size();
  const auto isSpace = [](char c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v';
  };
  // 1 = a number of type t (its value in `value` for integers), 0 = the body ended, -1 = bad.
  const auto nextNumber = [&](const Type& t, int64_t& value) {
    while (p < end && isSpace(*p)) ++p;
    const char* start = p;
    while (p < end && !isSpace(*p)) ++p;
    if (p == start) return 0;
    if (*start == '+') ++start;
    if (t.integer) {
      const auto [stop, ec] = std::from_chars(start, p, value);
      return ec == std::errc() && stop == p ? 1 : -1;
    }
    double v = 0;
    const auto [stop, ec] = std::from_chars(start, p, v);
    return ec == std::errc() && stop == p ? 1 : -1;
  };
  for (const Element& e : elements)
    for (uint64_t i = 0; i < e.count; ++i)
      for (const Property& prop : e.properties) {
        const auto bad = [&](const char* what) {
          return fail(Printable(e.name) + " " + std::to_string(i) + ": " + what);
        };
        int64_t n = 0;
        int got = nextNumber(prop.count.bytes ? prop.count : prop.value, n);
        if (got == 0) throw shortBody(e, i);
        if (got < 0) throw bad("not a number of its property's type");
        if (!prop.count.bytes) continue;
        if (n < 0 || n > MaxOf(prop.count)) throw bad("a bad list length");
        if (prop.polygon && n < 3) throw bad("fewer than 3 vertex indices");
        for (int64_t v = 0; n > 0; --n) {
          got = nextNumber(prop.value, v);
          if (got == 0) throw shortBody(e, i);
          if (got < 0) throw bad("not a number of its property's type");
        }
      }
}

}  // namespace lcgi
