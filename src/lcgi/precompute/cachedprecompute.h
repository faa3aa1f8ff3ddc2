// A pre-process kept in a cache file: read when the file is valid for the scene and the
// parameters, else built and written there. For cache folders, which rebuild a stale file.
#pragma once

#include <cstdint>
#include <string>

#include "lcgi/precompute/cache.h"
#include "lcgi/precompute/precompute.h"

namespace lcgi {

/// A pre-process read from a cache file or built.
struct CachedPrecompute {
  Precomputed pre;
  bool read = false;  ///< true: read from the file; false: built and written there
  std::string stale;  ///< when an existing file was not used: LoadCache's reason (names the file)
};

/// What a cache file must have been made for to be the pre-process of scene with these options:
/// the scene's geometry hash and the options' parameter hash.
[[nodiscard]] CacheLoadOptions CacheValidFor(const Scene& scene, const PrecomputeOptions& options);

/// The pre-process of scene with these options: read from path when the file there is a valid
/// cache for this scene and these parameters; otherwise (no file, or a stale, foreign or corrupt
/// one: see `stale`) built with Precompute and written to path by SaveCache, which replaces the
/// old file only once the new one is complete. For cache folders (`lcgi bench gi --cache-dir`,
/// `lcgi experiments`); `--cache` of the GI commands refuses a stale file instead.
[[nodiscard]] CachedPrecompute LoadOrPrecompute(const std::string& path, const Scene& scene,
                                                const RayTracer& tracer,
                                                const PrecomputeOptions& options,
                                                const ProgressFn& progress = {});

/// The file name a cache folder keeps a pre-process under:
/// `<scene>_p<points>_v<vpls>.lcgi` for seed 1 (the default),
/// `<scene>_p<points>_v<vpls>_s<seed>.lcgi` otherwise; points and vpls are the requested counts.
/// scene: the scene's name (a file path's stem is used); the file's scene hash tells scenes of the
/// same name apart.
[[nodiscard]] std::string CacheFileName(const std::string& scene, uint32_t points, uint32_t vpls,
                                        uint64_t seed);

}  // namespace lcgi
