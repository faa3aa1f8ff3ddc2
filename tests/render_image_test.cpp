// Image files: EXR round trips, PNG tone mapping against the sRGB formula, bad names.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

#include "lcgi/render/image.h"
#include "lcgi/util/error.h"
#include "scratch.h"

namespace lcgi {
namespace {

namespace fs = std::filesystem;

/// A fresh folder for one test.

Image Gradient(int w, int h) {
  Image image(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      image.At(x, y) = Rgb{static_cast<float>(x) / w, static_cast<float>(y) / h * 3.5f,
                           0.001f * static_cast<float>(x * y) + 1e-3f};
  return image;
}

/// Number of entries in a folder (temporary files must not be left behind).
int Entries(const fs::path& dir) {
  int n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}

TEST(RenderImage, ExrFloatRoundTripIsExact) {
  const fs::path dir = test::ScratchFolder();
  const Image image = Gradient(19, 7);
  ImageWriteOptions o;
  o.halfFloat = false;
  WriteImage((dir / "a.exr").string(), image, o);
  const Image back = ReadImage((dir / "a.exr").string());
  ASSERT_EQ(back.width, 19);
  ASSERT_EQ(back.height, 7);
  EXPECT_EQ(back.pixels, image.pixels);
  EXPECT_EQ(Entries(dir), 1);
}

TEST(RenderImage, ExrHalfRoundTripIsWithinHalfPrecision) {
  const fs::path dir = test::ScratchFolder();
  const Image image = Gradient(33, 12);
  WriteImage((dir / "a.EXR").string(), image);  // the extension is case-insensitive
  const Image back = ReadImage((dir / "a.EXR").string());
  ASSERT_EQ(back.pixels.size(), image.pixels.size());
  for (size_t i = 0; i < image.pixels.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      const float want = image.pixels[i][c];
      // half has an 11-bit significand: relative error <= 2^-11 for normal numbers.
      EXPECT_NEAR(back.pixels[i][c], want, std::abs(want) * 0x1p-11f + 1e-7f);
    }
}

TEST(RenderImage, PngIsExposedSrgbEncoded) {
  const fs::path dir = test::ScratchFolder();
  Image image(4, 2);
  const float values[4] = {0.0f, 0.002f, 0.18f, 0.5f};
  for (int x = 0; x < 4; ++x) image.At(x, 0) = Rgb{values[x]};
  image.At(0, 1) = Rgb{2.0f};            // clamped to white
  image.At(1, 1) = Rgb{-1.0f};           // clamped to black
  image.At(2, 1) = Rgb{0.25f, 0, 1.0f};  // 0.5 after one stop of exposure
  image.At(3, 1) = Rgb{std::nanf("")};   // NaN is black
  ImageWriteOptions o;
  o.exposure = 1;  // x2
  const std::string path = (dir / "a.png").string();
  WriteImage(path, image, o);
  ASSERT_TRUE(fs::exists(path));
  const Image back = ReadImage(path);
  ASSERT_EQ(back.width, 4);
  ASSERT_EQ(back.height, 2);
  // sRGB OETF of the exposed value, computed here from IEC 61966-2-1.
  auto encode = [](double v) {
    v = std::clamp(v, 0.0, 1.0);
    return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055;
  };
  for (int x = 0; x < 4; ++x) {
    const double want = std::round(encode(values[x] * 2) * 255) / 255;
    EXPECT_NEAR(LinearToSrgb(back.At(x, 0).r), want, 1e-5) << x;
  }
  EXPECT_EQ(back.At(0, 1), Rgb{1.0f});
  EXPECT_EQ(back.At(1, 1), Rgb{0.0f});
  EXPECT_NEAR(LinearToSrgb(back.At(2, 1).r), std::round(encode(0.5) * 255) / 255, 1e-5);
  EXPECT_EQ(back.At(2, 1).b, 1.0f);
  EXPECT_EQ(back.At(3, 1), Rgb{0.0f});
  EXPECT_EQ(Entries(dir), 1);
}

TEST(RenderImage, SrgbCurveInvertsItself) {
  for (int i = 0; i <= 100; ++i) {
    const float v = i / 100.0f;
    EXPECT_NEAR(SrgbToLinear(LinearToSrgb(v)), v, 1e-6f);
  }
}

TEST(RenderImage, UnknownExtensionNamesTheFileAndWritesNothing) {
  const fs::path dir = test::ScratchFolder();
  const std::string path = (dir / "a.jpg").string();
  try {
    WriteImage(path, Gradient(2, 2));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("a.jpg"), std::string::npos) << e.what();
  }
  EXPECT_EQ(Entries(dir), 0);
  EXPECT_THROW((void)ReadImage((dir / "none.exr").string()), Error);
  EXPECT_THROW((void)ReadImage((dir / "x").string()), Error);
}

TEST(RenderImage, FailedWriteKeepsTheOldFile) {
  const fs::path dir = test::ScratchFolder();
  const std::string path = (dir / "a.png").string();
  { std::ofstream(path) << "old"; }
  EXPECT_THROW(WriteImage(path, Image{}), Error);  // empty image
  EXPECT_THROW(WriteImage((dir / "missing" / "b.png").string(), Gradient(2, 2)), Error);
  std::ifstream in(path);
  std::string text;
  in >> text;
  EXPECT_EQ(text, "old");
  EXPECT_EQ(Entries(dir), 1);
}

TEST(RenderImage, CorruptFileIsAnError) {
  const fs::path dir = test::ScratchFolder();
  for (const char* name : {"bad.png", "bad.exr"}) {
    const std::string path = (dir / name).string();
    { std::ofstream(path) << "not an image"; }
    try {
      (void)ReadImage(path);
      FAIL() << "no error for " << name;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
}

// sum |a - b| / sum |b| by hand for two 2x1 images; black references.
TEST(RenderImage, RelativeL1) {
  Image a(2, 1), b(2, 1);
  b.pixels[0] = Rgb(1, 2, 3), b.pixels[1] = Rgb(0, 0, 4);
  a.pixels[0] = Rgb(1, 1, 3), a.pixels[1] = Rgb(0, 1, 2);
  EXPECT_DOUBLE_EQ(RelativeL1(a, b), (1.0 + 1.0 + 2.0) / 10.0);
  EXPECT_EQ(RelativeL1(b, b), 0.0);
  const Image black(2, 1);
  EXPECT_EQ(RelativeL1(black, black), 0.0);
  EXPECT_TRUE(std::isinf(RelativeL1(a, black)));
}

}  // namespace
}  // namespace lcgi
