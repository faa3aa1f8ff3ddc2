// In a file of its own: inlined into one file with SaveCache, GCC 12 reports a false
// -Wstringop-overflow in the byte writer's vector insert.
#include "lcgi/precompute/cachedprecompute.h"

#include <filesystem>
#include <system_error>

#include "lcgi/precompute/cache.h"
#include "lcgi/util/error.h"

namespace lcgi {

CacheLoadOptions CacheValidFor(const Scene& scene, const PrecomputeOptions& options) {
  CacheLoadOptions load;
  load.sceneHash = scene.GeometryHash();
  load.parameterHash = PrecomputeParameters::From(options).Hash();
  return load;
}

CachedPrecompute LoadOrPrecompute(const std::string& path, const Scene& scene,
                                  const RayTracer& tracer, const PrecomputeOptions& options,
                                  const ProgressFn& progress) {
  CachedPrecompute out;
  std::error_code ec;
  if (std::filesystem::exists(path, ec)) {
    try {
      out.pre = LoadCache(path, CacheValidFor(scene, options));
      out.read = true;
      return out;
    } catch (const Error& e) {
      out.stale = e.what();
    }
  }
  out.pre = Precompute(scene, tracer, options, progress);
  SaveCache(path, out.pre);
  return out;
}

std::string CacheFileName(const std::string& scene, uint32_t points, uint32_t vpls, uint64_t seed) {
  return std::filesystem::path(scene).stem().string() + "_p" + std::to_string(points) + "_v" +
         std::to_string(vpls) + (seed == 1 ? "" : "_s" + std::to_string(seed)) + ".lcgi";
}

}  // namespace lcgi
