// The one error type of lcgi: a message that names the file, the field and what was wrong.
#pragma once

#include <cstdio>
#include <stdexcept>
#include <string>
#include <string_view>

namespace lcgi {

/// Thrown for bad input (scene, mesh, cache, option). what() is one line meant for the user,
/// e.g. "scenes/x.json: lights[0].intensity: expected 3 numbers, got 2".
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Text from the input as an error message shows it: bytes outside printable ASCII as \xNN and
/// at most `max` characters (then "..."), so that the message stays one readable line of
/// reasonable length whatever the input held.
inline std::string Shown(std::string_view text, size_t max = 80) {
  std::string out;
  for (const char c : text) {
    if (out.size() >= max) return out + "...";
    const auto u = static_cast<unsigned char>(c);
    if (u >= 0x20 && u < 0x7f) {
      out += c;
    } else {
      char hex[5];
      std::snprintf(hex, sizeof hex, "\\x%02x", u);
      out += hex;
    }
  }
  return out;
}

}  // namespace lcgi
