// A tiny built-in bitmap font for the viewer's heads-up text (SDL2 has no text output): 5x7
// glyphs in a 6x9 cell, printable ASCII (lower case drawn as upper case; unknown characters as
// a hollow box).
#pragma once

#include <array>
#include <cstdint>

namespace lcgi::app {

/// Glyph size and the cell one character takes, pixels (at scale 1).
inline constexpr int kGlyphWidth = 5, kGlyphHeight = 7;
inline constexpr int kCellWidth = 6, kCellHeight = 9;

/// The 7 rows of character c, top first; bit 4 of a row is the leftmost pixel.
[[nodiscard]] std::array<uint8_t, kGlyphHeight> GlyphRows(char c);

}  // namespace lcgi::app
