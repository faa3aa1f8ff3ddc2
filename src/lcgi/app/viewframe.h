// The 8-bit frames the viewer shows and `view --record` / `animate` pipe to ffmpeg: tone mapping
// of a rendered image (the same sRGB encoding as WriteImage's PNG), overlays (dots, text boxes
// with the built-in font), projection of scene points to pixels, and PNG screenshots.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "lcgi/render/camera.h"
#include "lcgi/render/image.h"

namespace lcgi::app {

/// An 8-bit sRGB colour.
struct Rgb8 {
  uint8_t r = 0, g = 0, b = 0;
};

/// A width x height frame of 8-bit sRGB pixels, 3 bytes per pixel (R, G, B), row-major, row 0
/// at the top: SDL_PIXELFORMAT_RGB24 and ffmpeg's rgb24.
struct Frame8 {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgb;  ///< 3 * width * height bytes

  void Resize(int w, int h);
  [[nodiscard]] Rgb8 At(int x, int y) const;
  void Set(int x, int y, Rgb8 c);
  /// Mixes c over pixel (x, y) with opacity alpha in [0, 1]; outside the frame nothing.
  void Blend(int x, int y, Rgb8 c, float alpha);
};

/// The 8-bit sRGB code of linear value v scaled by `scale` (= 2^exposure), exactly as
/// WriteImage's PNG encodes it: lround(255 * LinearToSrgb(clamp(v * scale, 0, 1))); NaN -> 0.
[[nodiscard]] uint8_t EncodeSrgb8(float v, float scale);

/// Tone maps image into frame (resized to width x height): each output pixel takes the image
/// pixel under its centre (nearest, so a half-size render is upscaled by pixel doubling), then
/// EncodeSrgb8 with 2^exposure. Parallel over rows; a lookup table replaces the transfer curve
/// (the result equals EncodeSrgb8 except for values within 1/8192 of a code boundary).
void ToneMap(const Image& image, float exposure, int width, int height, Frame8& frame);

/// The frame as a linear image (the inverse sRGB curve of each code), so that WriteImage(.png)
/// with exposure 0 stores the frame's exact bytes.
[[nodiscard]] Image ToLinear(const Frame8& frame);

/// Writes the frame as a PNG (through WriteImage: a temporary name, then renamed).
void WritePng(const std::string& path, const Frame8& frame);

/// A filled disc of radius r pixels (r = 0: one pixel) at (x, y).
void DrawDot(Frame8& frame, int x, int y, int r, Rgb8 c);
/// A rectangle mixed over the frame with opacity alpha.
void FillRect(Frame8& frame, int x, int y, int w, int h, Rgb8 c, float alpha);
/// Text with the built-in font (viewfont.h) at scale s: each character takes 6s x 9s pixels;
/// '\n' starts a new line. Returns the width drawn, pixels.
int DrawText(Frame8& frame, int x, int y, std::string_view text, Rgb8 c, int s = 1);
/// The width and height text takes at scale s, pixels.
[[nodiscard]] std::pair<int, int> TextSize(std::string_view text, int s = 1);

/// The pixel position (continuous: pixel (i, j) spans [i, i+1) x [j, j+1)) of world point p in a
/// width x height image of the camera; false when p is behind the camera or outside the image.
[[nodiscard]] bool ProjectToPixel(const PinholeCamera& camera, Vec3 p, int width, int height,
                                  float& px, float& py);

/// A colour map for a value t in [0, 1]: dark blue -> red -> yellow -> white (a "hot" map, for
/// the VPL overlay's intensities).
[[nodiscard]] Rgb8 HeatColour(float t);

}  // namespace lcgi::app
