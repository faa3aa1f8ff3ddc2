#include "lcgi/app/viewframe.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>

#include "lcgi/app/viewfont.h"

namespace lcgi::app {

void Frame8::Resize(int w, int h) {
  width = w;
  height = h;
  rgb.assign(static_cast<size_t>(w) * h * 3, 0);
}

Rgb8 Frame8::At(int x, int y) const {
  const uint8_t* p = &rgb[(static_cast<size_t>(y) * width + x) * 3];
  return {p[0], p[1], p[2]};
}

void Frame8::Set(int x, int y, Rgb8 c) {
  if (x < 0 || y < 0 || x >= width || y >= height) return;
  uint8_t* p = &rgb[(static_cast<size_t>(y) * width + x) * 3];
  p[0] = c.r, p[1] = c.g, p[2] = c.b;
}

void Frame8::Blend(int x, int y, Rgb8 c, float alpha) {
  if (x < 0 || y < 0 || x >= width || y >= height) return;
  uint8_t* p = &rgb[(static_cast<size_t>(y) * width + x) * 3];
  const uint8_t src[3] = {c.r, c.g, c.b};
  for (int k = 0; k < 3; ++k)
    p[k] = static_cast<uint8_t>(std::lround(p[k] + (src[k] - p[k]) * alpha));
}

uint8_t EncodeSrgb8(float v, float scale) {
  const float s = v * scale;
  if (std::isnan(s)) return 0;
  return static_cast<uint8_t>(std::lround(LinearToSrgb(s) * 255.0f));
}

namespace {

/// Exact encoding by thresholds: threshold[k] is the smallest float encoding to code >= k
/// (EncodeSrgb8 is monotonic), and a coarse table gives the starting code for a value.
class SrgbEncoder {
 public:
  SrgbEncoder() {
    threshold_[0] = 0;
    for (int k = 1; k < 256; ++k) {
      // Bisection over the bit patterns of floats in [0, 1] (ordered like the values).
      uint32_t lo = 0, hi = std::bit_cast<uint32_t>(1.0f);
      while (lo < hi) {
        const uint32_t mid = lo + (hi - lo) / 2;
        if (EncodeSrgb8(std::bit_cast<float>(mid), 1) >= k)
          hi = mid;
        else
          lo = mid + 1;
      }
      threshold_[k] = std::bit_cast<float>(lo);
    }
    threshold_[256] = INFINITY;
    for (int i = 0; i < kCoarse; ++i) {
      const float v = static_cast<float>(i) / kCoarse;
      int k = 0;
      while (threshold_[k + 1] <= v) ++k;
      coarse_[i] = static_cast<uint8_t>(k);
    }
  }

  /// EncodeSrgb8(s, 1) for the already scaled value s.
  [[nodiscard]] uint8_t Encode(float s) const {
    if (!(s > 0)) return 0;  // also NaN
    if (s >= 1) return 255;
    int k = coarse_[static_cast<int>(s * kCoarse)];
    while (s >= threshold_[k + 1]) ++k;
    return static_cast<uint8_t>(k);
  }

 private:
  static constexpr int kCoarse = 4096;
  std::array<float, 257> threshold_{};
  std::array<uint8_t, kCoarse> coarse_{};
};

const SrgbEncoder& Encoder() {
  static const SrgbEncoder encoder;
  return encoder;
}

}  // namespace

void ToneMap(const Image& image, float exposure, int width, int height, Frame8& frame) {
  if (frame.width != width || frame.height != height) frame.Resize(width, height);
  if (image.width <= 0 || image.height <= 0) return;
  const float scale = std::exp2(exposure);
  const SrgbEncoder& enc = Encoder();
  // Source column of each output column: the image pixel under the output pixel's centre.
  std::vector<int> column(width);
  for (int x = 0; x < width; ++x)
    column[x] = std::min(image.width - 1, static_cast<int>((x + 0.5) * image.width / width));
  tbb::parallel_for(tbb::blocked_range<int>(0, height, 16), [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y != r.end(); ++y) {
      const int sy =
          std::min(image.height - 1, static_cast<int>((y + 0.5) * image.height / height));
      const Rgb* src = &image.pixels[static_cast<size_t>(sy) * image.width];
      uint8_t* dst = &frame.rgb[static_cast<size_t>(y) * width * 3];
      for (int x = 0; x < width; ++x) {
        const Rgb& p = src[column[x]];
        dst[3 * x + 0] = enc.Encode(p.r * scale);
        dst[3 * x + 1] = enc.Encode(p.g * scale);
        dst[3 * x + 2] = enc.Encode(p.b * scale);
      }
    }
  });
}

Image ToLinear(const Frame8& frame) {
  static const auto kDecode = [] {
    std::array<float, 256> t{};
    for (int k = 0; k < 256; ++k) t[k] = SrgbToLinear(k / 255.0f);
    return t;
  }();
  Image image(frame.width, frame.height);
  for (size_t i = 0; i < image.pixels.size(); ++i)
    image.pixels[i] = Rgb{kDecode[frame.rgb[3 * i]], kDecode[frame.rgb[3 * i + 1]],
                          kDecode[frame.rgb[3 * i + 2]]};
  return image;
}

void WritePng(const std::string& path, const Frame8& frame) {
  WriteImage(path, ToLinear(frame));
}

void DrawDot(Frame8& frame, int x, int y, int r, Rgb8 c) {
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx)
      if (dx * dx + dy * dy <= r * r + r) frame.Set(x + dx, y + dy, c);
}

void FillRect(Frame8& frame, int x, int y, int w, int h, Rgb8 c, float alpha) {
  const int x0 = std::max(0, x), y0 = std::max(0, y);
  const int x1 = std::min(frame.width, x + w), y1 = std::min(frame.height, y + h);
  for (int j = y0; j < y1; ++j)
    for (int i = x0; i < x1; ++i) frame.Blend(i, j, c, alpha);
}

int DrawText(Frame8& frame, int x, int y, std::string_view text, Rgb8 c, int s) {
  int cx = x, cy = y, widest = 0;
  for (char ch : text) {
    if (ch == '\n') {
      cx = x;
      cy += kCellHeight * s;
      continue;
    }
    const auto rows = GlyphRows(ch);
    for (int gy = 0; gy < kGlyphHeight; ++gy)
      for (int gx = 0; gx < kGlyphWidth; ++gx)
        if (rows[gy] & (1u << (kGlyphWidth - 1 - gx)))
          for (int sy = 0; sy < s; ++sy)
            for (int sx = 0; sx < s; ++sx) frame.Set(cx + gx * s + sx, cy + (gy + 1) * s + sy, c);
    cx += kCellWidth * s;
    widest = std::max(widest, cx - x);
  }
  return widest;
}

std::pair<int, int> TextSize(std::string_view text, int s) {
  int lines = 1, column = 0, widest = 0;
  for (char ch : text) {
    if (ch == '\n') {
      ++lines;
      column = 0;
    } else {
      widest = std::max(widest, ++column);
    }
  }
  return {widest * kCellWidth * s, lines * kCellHeight * s};
}

bool ProjectToPixel(const PinholeCamera& camera, Vec3 p, int width, int height, float& px,
                    float& py) {
  const Vec3 d = p - camera.origin;
  const float z = Dot(d, camera.forward);
  if (z <= 0) return false;
  // Direction(sx, sy) = forward + right (2 sx - 1) tanHalfY aspect + up (1 - 2 sy) tanHalfY.
  const float x = Dot(d, camera.right) / (z * camera.tanHalfY * camera.aspect);
  const float y = Dot(d, camera.up) / (z * camera.tanHalfY);
  px = 0.5f * (x + 1) * width;
  py = 0.5f * (1 - y) * height;
  return px >= 0 && py >= 0 && px < width && py < height;
}

Rgb8 HeatColour(float t) {
  t = std::clamp(std::isnan(t) ? 0.0f : t, 0.0f, 1.0f);
  // Four stops: (0.1, 0.1, 0.5) at 0, red at 1/3, yellow at 2/3, white at 1.
  static constexpr float kStops[4][3] = {
      {0.1f, 0.1f, 0.5f}, {0.9f, 0.1f, 0.1f}, {1.0f, 0.9f, 0.1f}, {1.0f, 1.0f, 1.0f}};
  const float f = t * 3;
  const int i = std::min(2, static_cast<int>(f));
  const float u = f - i;
  auto mix = [&](int c) {
    return static_cast<uint8_t>(
        std::lround(255 * (kStops[i][c] + (kStops[i + 1][c] - kStops[i][c]) * u)));
  };
  return {mix(0), mix(1), mix(2)};
}

}  // namespace lcgi::app
