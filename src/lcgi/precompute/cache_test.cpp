#include "lcgi/precompute/cache.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>

#include "lcgi/precompute/cachedprecompute.h"
#include "lcgi/precompute/testscenes.h"
#include "lcgi/util/error.h"
#include "scratch.h"

namespace lcgi {
namespace {

namespace fs = std::filesystem;

std::vector<uint8_t> ReadBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

void WriteBytes(const fs::path& p, const std::vector<uint8_t>& bytes) {
  std::ofstream out(p, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
}

const Precomputed& Small() {
  static const Precomputed pre = [] {
    const Scene scene = testscenes::RoomWithBox();
    const RayTracer tracer(scene);
    PrecomputeOptions o;
    o.points = 400;
    o.vpls = 80;
    return Precompute(scene, tracer, o);
  }();
  return pre;
}

template <class T>
bool SameBytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

/// The message LoadCache refuses path with (or "" when it loads).
std::string Refusal(const fs::path& path, const CacheLoadOptions& options = {}) {
  try {
    (void)LoadCache(path.string(), options);
    return "";
  } catch (const Error& e) {
    return e.what();
  }
}

TEST(Cache, Hash64IsXxh64) {
  // Reference values from libxxhash 0.8.1 (XXH64 with seed 0 unless given).
  auto h = [](std::string_view s, uint64_t seed = 0) {
    return Hash64({reinterpret_cast<const uint8_t*>(s.data()), s.size()}, seed);
  };
  EXPECT_EQ(h(""), 0xef46db3751d8e999ull);
  // An empty vector's span has a null data() (the payload of a forged file): no arithmetic on it.
  EXPECT_EQ(Hash64(std::vector<uint8_t>()), 0xef46db3751d8e999ull);
  EXPECT_EQ(h("a"), 0xd24ec4f1a98c6e5bull);
  EXPECT_EQ(h("abc"), 0x44bc2cf5ad770999ull);
  EXPECT_EQ(h(std::string(37, 'x')), 0x1e580c475bdc5381ull);
  std::vector<uint8_t> bytes(100);
  for (int i = 0; i < 100; ++i) bytes[i] = static_cast<uint8_t>(i);
  EXPECT_EQ(Hash64(bytes), 0x6ac1e58032166597ull);
  EXPECT_EQ(Hash64(bytes, 12345), 0x28ba1ae2de4de27ull);
}

TEST(Cache, RoundTrips) {
  const fs::path path = test::ScratchFolder() / "scene.lcgi";
  const Precomputed& pre = Small();
  SaveCache(path.string(), pre);
  for (const auto& e : fs::directory_iterator(path.parent_path()))
    EXPECT_FALSE(e.path().filename().string().starts_with("scene.lcgi.tmp")) << e.path();
  CacheLoadOptions options;
  options.sceneHash = pre.sceneHash;
  options.parameterHash = pre.parameters.Hash();
  CacheInfo info;
  const Precomputed back = LoadCache(path.string(), options, &info);
  EXPECT_EQ(back.sceneHash, pre.sceneHash);
  EXPECT_EQ(back.parameters, pre.parameters);
  EXPECT_TRUE(SameBytes(back.points, pre.points));
  EXPECT_TRUE(SameBytes(back.vpls, pre.vpls));
  for (const auto& [a, b] :
       {std::pair{&back.sphereTree, &pre.sphereTree}, std::pair{&back.boxTree, &pre.boxTree}}) {
    EXPECT_EQ(a->metric, b->metric);
    EXPECT_TRUE(SameBytes(a->nodes, b->nodes));
    EXPECT_EQ(a->order, b->order);
    EXPECT_EQ(a->leafNode, b->leafNode);
  }
  EXPECT_TRUE(back.visibility == pre.visibility);
  EXPECT_EQ(info.version, kCacheVersion);
  EXPECT_EQ(info.fileBytes, fs::file_size(path));
  ASSERT_EQ(info.sections.size(), 6u);
  EXPECT_EQ(info.sections[1].tag, "PNTS");
  EXPECT_EQ(info.sections[1].bytes, 8 + pre.points.size() * sizeof(SurfacePoint));
  EXPECT_EQ(info.visibilityRawBytes, uint64_t{pre.visibility.rows()} * pre.visibility.stride() * 8);
  // Saving again over the file replaces it.
  SaveCache(path.string(), pre);
  EXPECT_EQ(Refusal(path, options), "");
}

TEST(Cache, AProgressThatThrowsStopsTheSaveAtEachReportLeavingTheOldFile) {
  const fs::path dir = test::ScratchFolder(), path = dir / "scene.lcgi";
  WriteBytes(path, {'o', 'l', 'd'});
  std::vector<double> reports;
  CacheSaveOptions all;
  all.progress = [&](std::string_view stage, double f) {
    EXPECT_EQ(stage, "saving");
    reports.push_back(f);
  };
  SaveCache((dir / "other.lcgi").string(), Small(), all);
  ASSERT_EQ(reports, (std::vector<double>{0.1, 0.8, 1}));
  for (const double stopAt : reports) {
    CacheSaveOptions o;
    o.progress = [stopAt](std::string_view, double f) {
      if (f == stopAt) throw Error("stop");
    };
    EXPECT_THROW(SaveCache(path.string(), Small(), o), Error);
    std::ifstream in(path, std::ios::binary);
    EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), "old") << stopAt;
    for (const auto& e : fs::directory_iterator(dir))
      EXPECT_FALSE(e.path().filename().string().starts_with("scene.lcgi.tmp")) << stopAt;
  }
}

TEST(Cache, RefusesBadFilesEachWithItsOwnMessage) {
  const fs::path dir = test::ScratchFolder();
  const fs::path good = dir / "good.lcgi";
  const Precomputed& pre = Small();
  SaveCache(good.string(), pre);
  const std::vector<uint8_t> bytes = ReadBytes(good);
  ASSERT_GT(bytes.size(), 1000u);
  std::vector<std::string> messages;
  auto refused = [&](const fs::path& p, const char* expected, const CacheLoadOptions& o = {}) {
    const std::string m = Refusal(p, o);
    EXPECT_NE(m.find(p.string()), std::string::npos) << m;  // names the file
    EXPECT_NE(m.find(expected), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;  // one line
    messages.push_back(m.substr(p.string().size()));
  };

  // A flipped byte in the payload.
  std::vector<uint8_t> b = bytes;
  b[b.size() / 2] ^= 0x10;
  WriteBytes(dir / "flipped.lcgi", b);
  refused(dir / "flipped.lcgi", "payload checksum");
  // A flipped byte of the scene hash in the header: corrupt, not stale.
  b = bytes;
  b[17] ^= 0x01;
  WriteBytes(dir / "header.lcgi", b);
  refused(dir / "header.lcgi", "header checksum");
  // Truncated in the payload and in the header.
  b.assign(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(bytes.size() - 100));
  WriteBytes(dir / "truncated.lcgi", b);
  refused(dir / "truncated.lcgi", "truncated");
  b.assign(bytes.begin(), bytes.begin() + 20);
  WriteBytes(dir / "stub.lcgi", b);
  refused(dir / "stub.lcgi", "shorter than its 64-byte header");
  // Another version.
  b = bytes;
  b[8] = static_cast<uint8_t>(kCacheVersion + 1);
  WriteBytes(dir / "version.lcgi", b);
  refused(dir / "version.lcgi", ("version " + std::to_string(kCacheVersion + 1)).c_str());
  // Not a cache file at all.
  WriteBytes(dir / "text.lcgi", std::vector<uint8_t>(200, 'x'));
  refused(dir / "text.lcgi", "not an lcgi cache file");
  // Made for another scene (one vertex moved).
  Scene changed = testscenes::RoomWithBox();
  changed.positions[3].y += 0.01f;
  CacheLoadOptions stale;
  stale.sceneHash = changed.GeometryHash();
  refused(good, "made for other scene geometry", stale);
  // Made with other parameters.
  CacheLoadOptions params;
  params.parameterHash = pre.parameters.Hash() + 1;
  refused(good, "other pre-process parameters", params);
  // Missing.
  refused(dir / "missing.lcgi", "not found");
  // Trailing bytes.
  b = bytes;
  b.push_back(0);
  WriteBytes(dir / "long.lcgi", b);
  refused(dir / "long.lcgi", "after the end of the payload");

  const std::set<std::string> distinct(messages.begin(), messages.end());
  EXPECT_EQ(distinct.size(), messages.size());
}

TEST(Cache, EveryTruncationAndManyFlipsAreRefusedNeverCrash) {
  const fs::path dir = test::ScratchFolder();
  const fs::path good = dir / "good.lcgi";
  SaveCache(good.string(), Small());
  const std::vector<uint8_t> bytes = ReadBytes(good);
  const fs::path bad = dir / "bad.lcgi";
  for (size_t n = 0; n < bytes.size(); n += bytes.size() / 50 + 1) {
    WriteBytes(bad,
               std::vector<uint8_t>(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(n)));
    EXPECT_NE(Refusal(bad), "") << n;
  }
  for (size_t i = 0; i < bytes.size(); i += bytes.size() / 50 + 1) {
    std::vector<uint8_t> b = bytes;
    b[i] ^= 0x5a;
    WriteBytes(bad, b);
    EXPECT_NE(Refusal(bad), "") << i;
  }
}

TEST(Cache, CacheFileNamesOfACacheFolder) {
  // lcgi experiments' names (seed 1) and bench gi --cache-dir's, from a name or a scene file.
  EXPECT_EQ(CacheFileName("colourful", 20000, 6506, 1), "colourful_p20000_v6506.lcgi");
  EXPECT_EQ(CacheFileName("scenes/maze-rotated.json", 600, 300, 7),
            "maze-rotated_p600_v300_s7.lcgi");
}

TEST(Cache, UnwritablePathIsAnError) {
  EXPECT_THROW(SaveCache("/nonexistent-dir/x.lcgi", Small()), Error);
}

}  // namespace
}  // namespace lcgi
