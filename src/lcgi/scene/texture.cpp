#include "lcgi/scene/texture.h"

#include <array>
#include <cmath>
#include <fstream>
#include <iterator>

#include "lcgi/util/error.h"
#include "lcgi/util/files.h"
#include "lcgi/util/rng.h"
#include "lcgi/util/srgb.h"

// stb_image's implementation (render/image.cpp reads PNG files with it too), warnings off.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wunused-but-set-variable"
#define STB_IMAGE_IMPLEMENTATION
#define STBI_NO_HDR  // 8-bit formats only: an HDR albedo is not a reflectance
#define STBI_NO_PIC
#define STBI_NO_PNM
#include <stb_image.h>
#pragma GCC diagnostic pop

namespace lcgi {

namespace {

// 8-bit sRGB to linear.
const std::array<float, 256>& LinearTable() {
  static const std::array<float, 256> table = [] {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i) t[i] = SrgbToLinear(static_cast<float>(i) / 255.0f);
    return t;
  }();
  return table;
}

}  // namespace

Rgb Texture::Texel(int x, int y) const {
  const std::array<float, 256>& linear = LinearTable();
  const uint8_t* p = &srgb[3 * (static_cast<size_t>(y) * width + x)];
  return Rgb{linear[p[0]], linear[p[1]], linear[p[2]]};
}

Rgb Texture::Sample(TexCoord c) const {
  // Texel space with texel centres at integers; the image repeats.
  const float x = c.s * static_cast<float>(width) - 0.5f;
  const float y = (1 - c.t) * static_cast<float>(height) - 0.5f;
  const float fx = std::floor(x), fy = std::floor(y);
  const float ax = x - fx, ay = y - fy;
  const auto wrap = [](float v, int n) {
    const auto i = static_cast<long long>(v) % n;
    return static_cast<int>(i < 0 ? i + n : i);
  };
  if (!std::isfinite(fx) || !std::isfinite(fy) || std::abs(fx) > 1e15f || std::abs(fy) > 1e15f)
    return Texel(0, 0);
  const int x0 = wrap(fx, width), x1 = x0 + 1 == width ? 0 : x0 + 1;
  const int y0 = wrap(fy, height), y1 = y0 + 1 == height ? 0 : y0 + 1;
  const auto at = [this](int i, int j) { return Texel(i, j); };
  return (at(x0, y0) * (1 - ax) + at(x1, y0) * ax) * (1 - ay) +
         (at(x0, y1) * (1 - ax) + at(x1, y1) * ax) * ay;
}

std::shared_ptr<const Texture> DecodeTexture(std::span<const uint8_t> bytes,
                                             const std::string& name) {
  if (bytes.size() > static_cast<size_t>(INT32_MAX))
    throw Error(name + ": the texture file is larger than 2 GB");
  int w = 0, h = 0, channels = 0;
  const auto length = static_cast<int>(bytes.size());
  if (!stbi_info_from_memory(bytes.data(), length, &w, &h, &channels))
    throw Error(name + ": cannot read the texture (" + stbi_failure_reason() + ")");
  if (w <= 0 || h <= 0 || w > kMaxTextureSide || h > kMaxTextureSide)
    throw Error(name + ": the texture is " + std::to_string(w) + " x " + std::to_string(h) +
                " texels; at most " + std::to_string(kMaxTextureSide) + " on a side are read");
  uint8_t* data = stbi_load_from_memory(bytes.data(), length, &w, &h, &channels, 3);
  if (!data) throw Error(name + ": cannot read the texture (" + stbi_failure_reason() + ")");
  auto texture = std::make_shared<Texture>();
  texture->width = w;
  texture->height = h;
  texture->name = name;
  const size_t n = static_cast<size_t>(w) * h;
  texture->srgb.assign(data, data + 3 * n);
  uint64_t hash = HashBytes(0xcbf29ce484222325ull, &w, sizeof(w));
  hash = HashBytes(hash, &h, sizeof(h));
  texture->hash = HashBytes(hash, data, n * 3);
  stbi_image_free(data);
  return texture;
}

std::shared_ptr<const Texture> LoadTexture(const std::string& path) {
  RequireRegularFile(path, "texture file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open the texture file");
  const std::vector<uint8_t> bytes{std::istreambuf_iterator<char>(in),
                                   std::istreambuf_iterator<char>()};
  return DecodeTexture(bytes, path);
}

}  // namespace lcgi
