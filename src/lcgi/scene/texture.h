// Albedo textures of mesh files (MTL map_Kd, glTF baseColorTexture): 8-bit sRGB images decoded
// to linear RGB, sampled bilinearly with wrap-around.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "lcgi/util/math.h"

namespace lcgi {

/// A texture coordinate (OpenGL convention, as assimp gives them: t = 0 is the image's bottom
/// row).
struct TexCoord {
  float s = 0, t = 0;
};

/// A linear-RGB image for the diffuse reflectance.
struct Texture {
  int width = 0, height = 0;
  /// 8-bit sRGB, 3 per texel, row 0 at the top of the image (a quarter of linear floats'
  /// memory: a scene may hold dozens of textures of millions of texels).
  std::vector<uint8_t> srgb;
  uint64_t hash = 0;  ///< of the size and texels (Scene::GeometryHash)
  std::string name;   ///< the file, or the mesh file and "*index" for an embedded one

  /// Texel (x, y), linear RGB in [0, 1], y = 0 the top row.
  [[nodiscard]] Rgb Texel(int x, int y) const;
  /// Bilinear sample at c, the image repeated in both directions (texel centres at
  /// ((i + 0.5) / width, 1 - (j + 0.5) / height)).
  [[nodiscard]] Rgb Sample(TexCoord c) const;
};

/// The largest width or height of a texture, texels.
inline constexpr int kMaxTextureSide = 16384;
/// The most texels the textures of one mesh file may hold together (3 GiB): a small file can
/// hold many large images that compress well.
inline constexpr uint64_t kMaxFileTexels = uint64_t{1} << 30;

/// Decodes an image file's bytes (PNG, JPEG, BMP, TGA and the other formats stb_image reads;
/// alpha is ignored, 8-bit channels are sRGB). Throws Error naming `name` when the bytes are
/// not an image it reads or the image is larger than kMaxTextureSide.
[[nodiscard]] std::shared_ptr<const Texture> DecodeTexture(std::span<const uint8_t> bytes,
                                                           const std::string& name);
/// Reads and decodes an image file (a regular file). Throws Error naming `path`.
[[nodiscard]] std::shared_ptr<const Texture> LoadTexture(const std::string& path);

}  // namespace lcgi
