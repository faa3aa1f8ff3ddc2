// The pre-process cache file: a versioned binary file holding a Precomputed (byte layout in
// docs/cache-format.md). Written to a temporary file, synced and renamed; loading checks the
// magic, the version, both checksums, every length and index, and the scene and parameter hashes,
// and refuses a bad file with a one-line Error naming it.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "lcgi/precompute/precompute.h"
#include "lcgi/precompute/visibilitycompression.h"

namespace lcgi {

/// The cache format version this build writes and reads.
inline constexpr uint32_t kCacheVersion = 5;

/// XXH64 (Collet) of bytes with seed 0: the checksums of the cache file.
[[nodiscard]] uint64_t Hash64(std::span<const uint8_t> bytes, uint64_t seed = 0);

struct CacheSaveOptions {
  CompressionOptions compression;  ///< how the visibility is compressed
  /// Called as ("saving", fraction) after each section and once more before the new file
  /// replaces the old one; it may throw to stop the save, which then leaves no file behind and
  /// the old one as it was (`lcgi precompute` stops on SIGINT so: the compression of a large
  /// visibility matrix takes a while).
  ProgressFn progress;
};

/// What LoadCache checks besides the file's integrity.
struct CacheLoadOptions {
  /// Refuse the file unless it was made for this Scene::GeometryHash() (stale cache).
  std::optional<uint64_t> sceneHash;
  /// Refuse the file unless it was made with these parameters (PrecomputeParameters::Hash()).
  std::optional<uint64_t> parameterHash;
};

/// Facts about a cache file, for `lcgi inspect`.
struct CacheInfo {
  uint32_t version = 0;
  uint64_t fileBytes = 0;
  uint64_t sceneHash = 0, parameterHash = 0;
  struct Section {
    std::string tag;     ///< four characters: PARM, PNTS, VPLS, STRE, BTRE, VISC
    uint64_t bytes = 0;  ///< payload bytes of the section (without its 16-byte header)
  };
  std::vector<Section> sections;
  uint64_t visibilityRawBytes = 0;         ///< rows x stride x 8
  uint64_t visibilityCompressedBytes = 0;  ///< CompressedVisibility::SizeInBytes()
  uint32_t visibilityBases = 0, visibilityMaxDistance = 0, visibilityBlockBits = 0;
};

/// Writes pre to path (via path.tmp.<pid>.<n>, fsync, rename). Throws Error naming the file.
void SaveCache(const std::string& path, const Precomputed& pre,
               const CacheSaveOptions& options = {});

/// Reads a cache file. Throws Error("<path>: ...") on an unreadable, truncated, corrupt,
/// foreign-version or stale file, each with its own message. Precomputed::stats stays empty.
[[nodiscard]] Precomputed LoadCache(const std::string& path, const CacheLoadOptions& options = {},
                                    CacheInfo* info = nullptr);

}  // namespace lcgi
