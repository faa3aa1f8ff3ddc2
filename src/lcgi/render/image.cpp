#include "lcgi/render/image.h"

#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "lcgi/util/error.h"
#include "lcgi/util/files.h"

// stb's single-file libraries, warnings off: the writer local to this file (static), the reader's
// implementation in scene/texture.cpp.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wunused-but-set-variable"
#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb_image.h>
#include <stb_image_write.h>
#pragma GCC diagnostic pop

namespace lcgi {

double RelativeL1(const Image& a, const Image& b) {
  double diff = 0, ref = 0;
  for (size_t i = 0; i < std::min(a.pixels.size(), b.pixels.size()); ++i)
    for (int c = 0; c < 3; ++c) {
      diff += std::abs(static_cast<double>(a.pixels[i][c]) - b.pixels[i][c]);
      ref += std::abs(static_cast<double>(b.pixels[i][c]));
    }
  return ref > 0 ? diff / ref : (diff > 0 ? INFINITY : 0.0);
}

namespace {

enum class Format { kExr, kPng };

Format FormatOf(const std::string& path) {
  const std::string ext = LowerCaseExtension(path);
  if (ext == ".exr") return Format::kExr;
  if (ext == ".png") return Format::kPng;
  throw Error(path + ": unknown image format '" + ext + "' (use .png or .exr)");
}

void WriteExr(const std::string& path, const Image& image, bool halfFloat) {
  const Imf::PixelType type = halfFloat ? Imf::HALF : Imf::FLOAT;
  Imf::Header header(image.width, image.height);
  header.compression() = Imf::ZIP_COMPRESSION;
  for (const char* c : {"R", "G", "B"}) header.channels().insert(c, Imf::Channel(type));
  // The frame buffer must have the file's pixel type: halves are converted here.
  std::vector<Imath::half> halves;
  const char* base = reinterpret_cast<const char*>(image.pixels.data());
  size_t xs = sizeof(Rgb), channel = sizeof(float);
  if (halfFloat) {
    halves.resize(image.pixels.size() * 3);
    for (size_t i = 0; i < image.pixels.size(); ++i)
      for (int c = 0; c < 3; ++c) halves[3 * i + c] = Imath::half(image.pixels[i][c]);
    base = reinterpret_cast<const char*>(halves.data());
    xs = 3 * sizeof(Imath::half), channel = sizeof(Imath::half);
  }
  const size_t ys = xs * image.width;
  Imf::FrameBuffer fb;
  auto* data = const_cast<char*>(base);
  fb.insert("R", Imf::Slice(type, data, xs, ys));
  fb.insert("G", Imf::Slice(type, data + channel, xs, ys));
  fb.insert("B", Imf::Slice(type, data + 2 * channel, xs, ys));
  Imf::OutputFile file(path.c_str(), header);
  file.setFrameBuffer(fb);
  file.writePixels(image.height);
}

void WritePng(const std::string& path, const Image& image, float exposure) {
  const float scale = std::exp2(exposure);
  std::vector<uint8_t> bytes(image.pixels.size() * 3);
  for (size_t i = 0; i < image.pixels.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      const float v = image.pixels[i][c] * scale;
      // NaN would survive clamp: map it to black.
      const float s = std::isnan(v) ? 0.0f : LinearToSrgb(v);
      bytes[3 * i + c] = static_cast<uint8_t>(std::lround(s * 255.0f));
    }
  if (!stbi_write_png(path.c_str(), image.width, image.height, 3, bytes.data(), image.width * 3))
    throw std::runtime_error("stb_image_write failed");
}

Image ReadExr(const std::string& path) {
  Imf::InputFile file(path.c_str());
  const Imath::Box2i dw = file.header().dataWindow();
  Image image(dw.max.x - dw.min.x + 1, dw.max.y - dw.min.y + 1);
  char* base = reinterpret_cast<char*>(image.pixels.data());
  const size_t xs = sizeof(Rgb), ys = sizeof(Rgb) * image.width;
  Imf::FrameBuffer fb;
  fb.insert("R", Imf::Slice::Make(Imf::FLOAT, base + offsetof(Rgb, r), dw, xs, ys));
  fb.insert("G", Imf::Slice::Make(Imf::FLOAT, base + offsetof(Rgb, g), dw, xs, ys));
  fb.insert("B", Imf::Slice::Make(Imf::FLOAT, base + offsetof(Rgb, b), dw, xs, ys));
  file.setFrameBuffer(fb);
  file.readPixels(dw.min.y, dw.max.y);
  return image;
}

Image ReadPng(const std::string& path) {
  int w = 0, h = 0, n = 0;
  uint8_t* data = stbi_load(path.c_str(), &w, &h, &n, 3);
  if (!data) throw Error(path + ": cannot read the PNG file (" + stbi_failure_reason() + ")");
  Image image(w, h);
  float table[256];
  for (int i = 0; i < 256; ++i) table[i] = SrgbToLinear(i / 255.0f);
  for (size_t i = 0; i < image.pixels.size(); ++i)
    image.pixels[i] = Rgb{table[data[3 * i]], table[data[3 * i + 1]], table[data[3 * i + 2]]};
  stbi_image_free(data);
  return image;
}

}  // namespace

void CheckImagePath(const std::string& path) {
  (void)FormatOf(path);
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty() && !std::filesystem::is_directory(parent))
    throw Error(path + ": the folder " + parent.string() + " does not exist");
}

void WriteImage(const std::string& path, const Image& image, const ImageWriteOptions& options) {
  const Format format = FormatOf(path);
  if (image.width <= 0 || image.height <= 0 ||
      image.pixels.size() != static_cast<size_t>(image.width) * image.height)
    throw Error(path + ": the image is empty or its pixel count does not match its size");
  const std::string tmp = TemporaryPath(path);
  try {
    if (format == Format::kExr)
      WriteExr(tmp, image, options.halfFloat);
    else
      WritePng(tmp, image, options.exposure);
    std::filesystem::rename(tmp, path);
  } catch (const std::exception& e) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw Error(path + ": cannot write the image (" + e.what() + ")");
  }
}

Image ReadImage(const std::string& path) {
  const Format format = FormatOf(path);
  if (!std::filesystem::exists(path)) throw Error(path + ": no such file");
  try {
    return format == Format::kExr ? ReadExr(path) : ReadPng(path);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(path + ": cannot read the image (" + e.what() + ")");
  }
}

}  // namespace lcgi
