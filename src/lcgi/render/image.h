// Images: linear RGB pixels in memory, written as OpenEXR (linear) or PNG (tone-mapped sRGB).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "lcgi/util/math.h"
#include "lcgi/util/srgb.h"

namespace lcgi {

/// A width x height image of linear RGB pixels, row-major, row 0 at the top.
/// Pixel values are outgoing radiance, W/(m^2 sr), RGB, when a Renderer made the image.
struct Image {
  int width = 0;
  int height = 0;
  std::vector<Rgb> pixels;  ///< width * height pixels, pixel (x, y) at y * width + x

  Image() = default;
  /// A black image of the given size.
  Image(int w, int h) : width(w), height(h), pixels(static_cast<size_t>(w) * h) {}

  [[nodiscard]] Rgb& At(int x, int y) { return pixels[static_cast<size_t>(y) * width + x]; }
  [[nodiscard]] const Rgb& At(int x, int y) const {
    return pixels[static_cast<size_t>(y) * width + x];
  }
};

/// How WriteImage turns linear pixels into a file.
struct ImageWriteOptions {
  /// Exposure in stops: PNG pixels are scaled by 2^exposure before the sRGB transfer curve.
  /// EXR files always store the unscaled linear values.
  float exposure = 0;
  /// EXR only: store 16-bit half floats (true) or 32-bit floats (false).
  bool halfFloat = true;
};

/// Writes an image; the format follows the extension (case-insensitive):
/// - .exr: OpenEXR, linear R, G, B channels (half or float), ZIP compression;
/// - .png: 8-bit sRGB: v * 2^exposure, clamped to [0, 1], then the sRGB OETF (IEC 61966-2-1).
/// The file is written under a temporary name in the same folder, then renamed, so an existing
/// file is never left half-written. Throws Error naming the file on an unknown extension or a
/// failed write.
void WriteImage(const std::string& path, const Image& image, const ImageWriteOptions& options = {});

/// Checks, before any work is done, that WriteImage can write path: the extension is .exr or
/// .png and the folder exists. Throws Error naming the file otherwise.
void CheckImagePath(const std::string& path);

/// Reads an .exr (linear R, G, B; missing channels read as 0) or a .png (8-bit sRGB, decoded
/// with the inverse sRGB curve to linear values in [0, 1]; no exposure is undone).
/// Throws Error naming the file when it cannot be read.
[[nodiscard]] Image ReadImage(const std::string& path);

/// The relative L1 difference sum |a - b| / sum |b| over all pixels and channels (a and b of one
/// size): 0 for two black images, infinity for a black b and a not black a.
[[nodiscard]] double RelativeL1(const Image& a, const Image& b);

}  // namespace lcgi
