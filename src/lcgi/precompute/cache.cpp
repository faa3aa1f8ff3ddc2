// The cache file (docs/cache-format.md).
#include "lcgi/precompute/cache.h"

#include <fcntl.h>
#include <unistd.h>

#include <bit>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "lcgi/util/error.h"
#include "lcgi/util/files.h"

namespace lcgi {

static_assert(std::endian::native == std::endian::little, "the cache file is little-endian");
static_assert(sizeof(SurfacePoint) == 40 && sizeof(TreeNode) == 80);

namespace {

constexpr char kMagic[8] = {'L', 'C', 'G', 'I', 'C', 'A', 'C', 'H'};
constexpr size_t kHeaderBytes = 64;
constexpr size_t kParameterBytes = 80;

/// Section tags, in the order they are written (and required).
constexpr const char* kSectionTags[] = {"PARM", "PNTS", "VPLS", "STRE", "BTRE", "VISC"};

uint64_t Rotl(uint64_t x, int r) {
  return (x << r) | (x >> (64 - r));
}

template <class T>
T Load(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

std::string Hex(uint64_t v) {
  std::ostringstream s;
  s << std::hex << v;
  return s.str();
}

/// Appends little-endian fields.
class ByteWriter {
 public:
  explicit ByteWriter(std::vector<uint8_t>& out) : out_(out) {}
  template <class T>
  void Put(T v) {
    PutBytes(&v, sizeof(T));
  }
  // (resize and copy: GCC 12 at -O3 -march=native on an AVX-512 EPYC took the range insert of
  // a few bytes into the empty vector for an overflow, -Wstringop-overflow)
  void PutBytes(const void* data, size_t n) {
    if (n == 0) return;
    const size_t at = out_.size();
    out_.resize(at + n);
    std::memcpy(out_.data() + at, data, n);
  }

 private:
  std::vector<uint8_t>& out_;
};

/// Bounds-checked reads inside one section; errors name the file and the section.
class SectionReader {
 public:
  SectionReader(std::span<const uint8_t> bytes, std::string where)
      : bytes_(bytes), where_(std::move(where)) {}
  template <class T>
  T Get() {
    Need(sizeof(T));
    const T v = Load<T>(bytes_.data() + pos_);
    pos_ += sizeof(T);
    return v;
  }
  /// count elements of T; the length is checked before anything is allocated.
  template <class T>
  std::vector<T> GetArray(uint64_t count, const char* what) {
    if (count > (bytes_.size() - pos_) / sizeof(T))
      Fail(std::string(what) + ": " + std::to_string(count) + " entries do not fit in the " +
           std::to_string(bytes_.size() - pos_) + " bytes left");
    std::vector<T> v(count);
    if (count) std::memcpy(v.data(), bytes_.data() + pos_, count * sizeof(T));
    pos_ += count * sizeof(T);
    return v;
  }
  void ExpectEnd() {
    if (pos_ != bytes_.size())
      Fail(std::to_string(bytes_.size() - pos_) + " unexpected bytes at the end");
  }
  [[noreturn]] void Fail(const std::string& what) const { throw Error(where_ + ": " + what); }
  [[nodiscard]] const std::string& where() const { return where_; }

 private:
  void Need(size_t n) const {
    if (n > bytes_.size() - pos_) Fail("ends early");
  }
  std::span<const uint8_t> bytes_;
  std::string where_;
  size_t pos_ = 0;
};

void PutParameters(ByteWriter& w, const PrecomputeParameters& p) {
  w.Put(p.requestedPoints), w.Put(p.requestedVpls), w.Put(p.requestedPointSpacing);
  w.Put(p.requestedVplSpacing), w.Put(p.seed), w.Put(p.particlesPerLight), w.Put(p.bounces);
  w.Put(p.aoRays), w.Put(p.aoDistance), w.Put(p.minRadiusScale), w.Put(p.creaseCos);
  w.Put(p.maxFailures), w.Put(p.batchSize), w.Put(p.maxDarts), w.Put(p.countTolerance);
  w.Put(p.maxIterations), w.Put(p.pointSpacing), w.Put(p.vplSpacing);
}

PrecomputeParameters GetParameters(SectionReader& r) {
  PrecomputeParameters p;
  p.requestedPoints = r.Get<uint32_t>(), p.requestedVpls = r.Get<uint32_t>();
  p.requestedPointSpacing = r.Get<float>(), p.requestedVplSpacing = r.Get<float>();
  p.seed = r.Get<uint64_t>(), p.particlesPerLight = r.Get<uint32_t>();
  p.bounces = r.Get<int32_t>(), p.aoRays = r.Get<int32_t>(), p.aoDistance = r.Get<float>();
  p.minRadiusScale = r.Get<float>(), p.creaseCos = r.Get<float>();
  p.maxFailures = r.Get<uint32_t>(), p.batchSize = r.Get<uint32_t>();
  p.maxDarts = r.Get<uint64_t>(), p.countTolerance = r.Get<float>();
  p.maxIterations = r.Get<int32_t>(), p.pointSpacing = r.Get<float>();
  p.vplSpacing = r.Get<float>();
  r.ExpectEnd();
  return p;
}

void PutSurfacePoints(ByteWriter& w, std::span<const SurfacePoint> points) {
  w.Put(uint64_t{points.size()});
  w.PutBytes(points.data(), points.size() * sizeof(SurfacePoint));
}

std::vector<SurfacePoint> GetSurfacePoints(SectionReader& r) {
  const auto count = r.Get<uint64_t>();
  std::vector<SurfacePoint> points = r.GetArray<SurfacePoint>(count, "the surface points");
  r.ExpectEnd();
  for (size_t i = 0; i < points.size(); ++i) {
    const SurfacePoint& p = points[i];
    if (!IsFinite(p.position) || !IsFinite(p.normal) || !std::isfinite(p.radius) ||
        !IsFinite(Vec3(p.albedo.r, p.albedo.g, p.albedo.b)) ||
        !(std::abs(Length(p.normal) - 1) < 1e-3f))
      r.Fail("point " + std::to_string(i) + " has a non-finite field or a non-unit normal");
  }
  if (points.size() > 0xffffffffu) r.Fail("more than 2^32 points");
  return points;
}

void PutTree(ByteWriter& w, const LightTree& t) {
  w.Put(static_cast<uint32_t>(t.metric));
  w.Put(static_cast<uint32_t>(t.nodes.size()));
  w.Put(static_cast<uint32_t>(t.order.size()));
  w.Put(uint32_t{0});
  w.PutBytes(t.nodes.data(), t.nodes.size() * sizeof(TreeNode));
  w.PutBytes(t.order.data(), t.order.size() * 4);
  w.PutBytes(t.leafNode.data(), t.leafNode.size() * 4);
}

/// Reads a tree over `leaves` VPLs and checks every index, so the runtime can follow the links
/// without checks: a node's children and leaf range lie inside the tree, the order is a
/// permutation and leafNode[i] is the leaf holding leaf i.
LightTree GetTree(SectionReader& r, uint32_t leaves, TreeMetric expected) {
  LightTree t;
  const auto metric = r.Get<uint32_t>();
  const auto nodeCount = r.Get<uint32_t>();
  const auto leafCount = r.Get<uint32_t>();
  if (r.Get<uint32_t>() != 0) r.Fail("reserved field is not zero");
  if (metric != static_cast<uint32_t>(expected))
    r.Fail("wrong tree metric " + std::to_string(metric));
  t.metric = expected;
  if (leafCount != leaves)
    r.Fail(std::to_string(leafCount) + " leaves for " + std::to_string(leaves) + " VPLs");
  if (leaves == 0 || nodeCount != 2 * uint64_t{leaves} - 1)
    r.Fail(std::to_string(nodeCount) + " nodes for " + std::to_string(leaves) + " leaves");
  t.nodes = r.GetArray<TreeNode>(nodeCount, "the tree nodes");
  t.order = r.GetArray<uint32_t>(leafCount, "the leaf order");
  t.leafNode = r.GetArray<uint32_t>(leafCount, "the leaf nodes");
  r.ExpectEnd();
  for (uint32_t i = 0; i < nodeCount; ++i) {
    const TreeNode& n = t.nodes[i];
    const std::string node = "node " + std::to_string(i) + ": ";
    if (uint64_t{n.first} + n.count > leaves || n.count == 0) r.Fail(node + "bad leaf range");
    if (!IsFinite(n.centre) || !std::isfinite(n.radius) || !IsFinite(n.axis) ||
        !std::isfinite(n.cosHalfAngle))
      r.Fail(node + "non-finite bounds");
    if (n.IsLeaf()) {
      if (n.right != kNoChild || n.count != 1) r.Fail(node + "bad leaf");
      continue;
    }
    if (n.left <= i || n.right <= i || n.left >= nodeCount || n.right >= nodeCount)
      r.Fail(node + "child index out of range");
    const TreeNode& a = t.nodes[n.left];
    const TreeNode& b = t.nodes[n.right];
    if (a.first != n.first || b.first != n.first + a.count || a.count + b.count != n.count)
      r.Fail(node + "children's leaf ranges do not split the node's");
    if (n.left != i + 1 || n.right != i + 2 * uint64_t{a.count})
      r.Fail(node + "not in depth-first pre-order");
  }
  std::vector<uint8_t> seen(leaves, 0);
  for (uint32_t i = 0; i < leaves; ++i) {
    if (t.order[i] >= leaves || seen[t.order[i]]++) r.Fail("the leaf order is not a permutation");
    const uint32_t ln = t.leafNode[i];
    if (ln >= nodeCount || !t.nodes[ln].IsLeaf() || t.nodes[ln].first != i)
      r.Fail("leaf " + std::to_string(i) + " has a wrong node");
  }
  return t;
}

/// Writes all bytes to fd or throws.
void WriteAll(int fd, const uint8_t* data, size_t size, const std::string& path) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw Error(path + ": cannot write the cache file (" + std::strerror(errno) + ")");
    data += n;
    size -= static_cast<size_t>(n);
  }
}

}  // namespace

uint64_t Hash64(std::span<const uint8_t> bytes, uint64_t seed) {
  // XXH64, Yann Collet (github.com/Cyan4973/xxHash, doc/xxhash_spec.md).
  constexpr uint64_t P1 = 0x9E3779B185EBCA87ull, P2 = 0xC2B2AE3D27D4EB4Full;
  constexpr uint64_t P3 = 0x165667B19E3779F9ull, P4 = 0x85EBCA77C2B2AE63ull;
  constexpr uint64_t P5 = 0x27D4EB2F165667C5ull;
  auto round = [](uint64_t acc, uint64_t input) { return Rotl(acc + input * P2, 31) * P1; };
  auto merge = [&](uint64_t acc, uint64_t v) { return (acc ^ round(0, v)) * P1 + P4; };
  // `left` counts the bytes from p to the end: no pointer past the end is formed (p is null for
  // an empty vector's span, and null + 8 is undefined; found by lcgi_fuzz_cache under UBSan).
  const uint8_t* p = bytes.data();
  const size_t len = bytes.size();
  size_t left = len;
  uint64_t h;
  if (len >= 32) {
    uint64_t v1 = seed + P1 + P2, v2 = seed + P2, v3 = seed, v4 = seed - P1;
    for (; left >= 32; p += 32, left -= 32) {
      v1 = round(v1, Load<uint64_t>(p));
      v2 = round(v2, Load<uint64_t>(p + 8));
      v3 = round(v3, Load<uint64_t>(p + 16));
      v4 = round(v4, Load<uint64_t>(p + 24));
    }
    h = Rotl(v1, 1) + Rotl(v2, 7) + Rotl(v3, 12) + Rotl(v4, 18);
    h = merge(h, v1), h = merge(h, v2), h = merge(h, v3), h = merge(h, v4);
  } else {
    h = seed + P5;
  }
  h += len;
  for (; left >= 8; p += 8, left -= 8) h = Rotl(h ^ round(0, Load<uint64_t>(p)), 27) * P1 + P4;
  if (left >= 4) h = Rotl(h ^ (uint64_t{Load<uint32_t>(p)} * P1), 23) * P2 + P3, p += 4, left -= 4;
  for (; left > 0; ++p, --left) h = Rotl(h ^ (*p * P5), 11) * P1;
  h ^= h >> 33, h *= P2, h ^= h >> 29, h *= P3, h ^= h >> 32;
  return h;
}

void SaveCache(const std::string& path, const Precomputed& pre, const CacheSaveOptions& options) {
  if (pre.visibility.rows() != pre.points.size() || pre.visibility.cols() != pre.vpls.size())
    throw Error(path + ": cannot save: the visibility matrix does not match the points and VPLs");
  std::vector<uint8_t> payload;
  ByteWriter w(payload);
  auto section = [&](const char* tag, auto&& writeBody) {
    w.PutBytes(tag, 4);
    w.Put(uint32_t{0});
    const size_t lengthAt = payload.size();
    w.Put(uint64_t{0});
    const size_t start = payload.size();
    writeBody();
    const uint64_t length = payload.size() - start;
    std::memcpy(payload.data() + lengthAt, &length, 8);
    payload.resize((payload.size() + 7) & ~size_t{7}, 0);  // sections start 8-aligned
  };
  const auto report = [&options](double f) {
    if (options.progress) options.progress("saving", f);
  };
  section("PARM", [&] { PutParameters(w, pre.parameters); });
  section("PNTS", [&] { PutSurfacePoints(w, pre.points); });
  section("VPLS", [&] { PutSurfacePoints(w, pre.vpls); });
  section("STRE", [&] { PutTree(w, pre.sphereTree); });
  section("BTRE", [&] { PutTree(w, pre.boxTree); });
  report(0.1);
  section("VISC", [&] {
    CompressedVisibility::Compress(pre.visibility, options.compression).Serialize(payload);
  });
  report(0.8);

  uint8_t header[kHeaderBytes] = {};
  auto put = [&header](size_t at, auto v) { std::memcpy(header + at, &v, sizeof(v)); };
  std::memcpy(header, kMagic, 8);
  put(8, kCacheVersion);
  put(12, static_cast<uint32_t>(kHeaderBytes));
  put(16, pre.sceneHash);
  put(24, pre.parameters.Hash());
  put(32, uint64_t{payload.size()});
  put(40, Hash64(payload));
  put(48, Hash64({header, 48}));

  const std::string tmp = TemporaryPath(path);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw Error(path + ": cannot create the cache file (" + std::strerror(errno) + ")");
  try {
    WriteAll(fd, header, kHeaderBytes, path);
    WriteAll(fd, payload.data(), payload.size(), path);
    if (::fsync(fd) != 0)
      throw Error(path + ": cannot sync the cache file (" + std::strerror(errno) + ")");
    report(1);  // the last moment to stop with the old file in place
  } catch (...) {
    ::close(fd);
    ::unlink(tmp.c_str());
    throw;
  }
  if (::close(fd) != 0 || ::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string reason = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw Error(path + ": cannot write the cache file (" + reason + ")");
  }
  // Make the rename itself durable.
  std::filesystem::path dir = std::filesystem::path(path).parent_path();
  if (dir.empty()) dir = std::filesystem::path(".");
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

Precomputed LoadCache(const std::string& path, const CacheLoadOptions& options, CacheInfo* info) {
  RequireRegularFile(path, "cache file");
  std::ifstream file(path, std::ios::binary);
  if (!file) throw Error(path + ": cannot open the cache file (" + std::strerror(errno) + ")");
  std::error_code ec;
  const uint64_t fileBytes = std::filesystem::file_size(path, ec);
  if (ec) throw Error(path + ": cannot read the cache file (" + ec.message() + ")");
  if (fileBytes < kHeaderBytes)
    throw Error(path + ": truncated cache file: " + std::to_string(fileBytes) +
                " bytes, shorter than its " + std::to_string(kHeaderBytes) + "-byte header");
  uint8_t header[kHeaderBytes];
  if (!file.read(reinterpret_cast<char*>(header), kHeaderBytes))
    throw Error(path + ": cannot read the cache file header");
  if (std::memcmp(header, kMagic, 8) != 0)
    throw Error(path + ": not an lcgi cache file (wrong magic bytes)");
  const auto version = Load<uint32_t>(header + 8);
  if (version != kCacheVersion)
    throw Error(path + ": cache file version " + std::to_string(version) +
                ", this lcgi reads version " + std::to_string(kCacheVersion) +
                "; run `lcgi precompute` again");
  if (Hash64({header, 48}) != Load<uint64_t>(header + 48) ||
      Load<uint32_t>(header + 12) != kHeaderBytes || Load<uint64_t>(header + 56) != 0)
    throw Error(path + ": corrupt cache file: the header checksum does not match");
  const auto sceneHash = Load<uint64_t>(header + 16);
  const auto parameterHash = Load<uint64_t>(header + 24);
  const auto payloadBytes = Load<uint64_t>(header + 32);
  const auto payloadChecksum = Load<uint64_t>(header + 40);
  if (fileBytes - kHeaderBytes < payloadBytes)
    throw Error(path + ": truncated cache file: " + std::to_string(fileBytes) +
                " bytes, the header promises " + std::to_string(kHeaderBytes + payloadBytes));
  if (fileBytes - kHeaderBytes > payloadBytes)
    throw Error(path +
                ": corrupt cache file: " + std::to_string(fileBytes - kHeaderBytes - payloadBytes) +
                " bytes after the end of the payload");
  if (options.sceneHash && *options.sceneHash != sceneHash)
    throw Error(path + ": stale cache file: it was made for other scene geometry (hash " +
                Hex(sceneHash) + ", the scene's is " + Hex(*options.sceneHash) +
                "); run `lcgi precompute` again");
  if (options.parameterHash && *options.parameterHash != parameterHash)
    throw Error(path +
                ": stale cache file: it was made with other pre-process parameters; run "
                "`lcgi precompute` again");
  std::vector<uint8_t> payload(payloadBytes);
  if (!file.read(reinterpret_cast<char*>(payload.data()),
                 static_cast<std::streamsize>(payloadBytes)))
    throw Error(path + ": cannot read the cache file's payload");
  if (Hash64(payload) != payloadChecksum)
    throw Error(path + ": corrupt cache file: the payload checksum does not match");

  // Sections, in their fixed order.
  std::vector<std::span<const uint8_t>> bodies;
  CacheInfo found;
  size_t pos = 0;
  for (const char* tag : kSectionTags) {
    const std::string where = path + ": corrupt cache file: section " + tag;
    if (payload.size() - pos < 16) throw Error(where + " is missing");
    if (std::memcmp(payload.data() + pos, tag, 4) != 0)
      throw Error(where + " expected, found '" +
                  std::string(reinterpret_cast<const char*>(payload.data() + pos), 4) + "'");
    const auto length = Load<uint64_t>(payload.data() + pos + 8);
    pos += 16;
    if (length > payload.size() - pos) throw Error(where + " is longer than the payload");
    bodies.emplace_back(payload.data() + pos, length);
    found.sections.push_back({tag, length});
    pos += (length + 7) & ~uint64_t{7};
    if (pos > payload.size()) throw Error(where + ": padding missing");
  }
  if (pos != payload.size())
    throw Error(path + ": corrupt cache file: " + std::to_string(payload.size() - pos) +
                " bytes after the last section");
  const auto reader = [&](size_t i) {
    return SectionReader(bodies[i], path + ": corrupt cache file: section " + kSectionTags[i]);
  };

  Precomputed pre;
  pre.sceneHash = sceneHash;
  {
    SectionReader r = reader(0);
    if (bodies[0].size() != kParameterBytes) r.Fail("wrong length");
    pre.parameters = GetParameters(r);
    if (pre.parameters.Hash() != parameterHash) r.Fail("the parameters do not match their hash");
  }
  {
    SectionReader r = reader(1);
    pre.points = GetSurfacePoints(r);
  }
  {
    SectionReader r = reader(2);
    pre.vpls = GetSurfacePoints(r);
  }
  const auto leaves = static_cast<uint32_t>(pre.vpls.size());
  {
    SectionReader r = reader(3);
    pre.sphereTree = GetTree(r, leaves, TreeMetric::kSphere);
  }
  {
    SectionReader r = reader(4);
    pre.boxTree = GetTree(r, leaves, TreeMetric::kBox);
  }
  const CompressedVisibility visibility =
      CompressedVisibility::Deserialize(bodies[5], path + ": corrupt cache file: section VISC");
  if (visibility.rows() != pre.points.size() || visibility.cols() != pre.vpls.size())
    throw Error(path + ": corrupt cache file: section VISC: " + std::to_string(visibility.rows()) +
                " x " + std::to_string(visibility.cols()) + " bits for " +
                std::to_string(pre.points.size()) + " points and " + std::to_string(leaves) +
                " VPLs");
  pre.visibility = visibility.Decode();

  if (info) {
    found.version = version;
    found.fileBytes = fileBytes;
    found.sceneHash = sceneHash;
    found.parameterHash = parameterHash;
    found.visibilityRawBytes = visibility.RawBytes();
    found.visibilityCompressedBytes = visibility.SizeInBytes();
    found.visibilityBases = visibility.baseCount();
    found.visibilityMaxDistance = visibility.maxDistance();
    found.visibilityBlockBits = visibility.blockBits();
    *info = std::move(found);
  }
  return pre;
}

}  // namespace lcgi
