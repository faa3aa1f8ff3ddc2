// `lcgi inspect scene.lcgi`: what a cache file holds (counts, sizes, compression, parameters).
#include <cstdio>
#include <memory>
#include <string>

#include "lcgi/app/command.h"
#include "lcgi/precompute/cache.h"

namespace lcgi::app {

namespace {

std::string Bytes(uint64_t n) {
  char text[32];
  if (n >= (uint64_t{1} << 30))
    std::snprintf(text, sizeof(text), "%.2f GiB", static_cast<double>(n) / (1 << 30));
  else if (n >= (uint64_t{1} << 20))
    std::snprintf(text, sizeof(text), "%.2f MiB", static_cast<double>(n) / (1 << 20));
  else if (n >= 1024)
    std::snprintf(text, sizeof(text), "%.1f KiB", static_cast<double>(n) / 1024);
  else
    std::snprintf(text, sizeof(text), "%llu B", static_cast<unsigned long long>(n));
  return text;
}

int Run(const std::string& path) {
  CacheInfo info;
  const Precomputed pre = LoadCache(path, {}, &info);
  const PrecomputeParameters& p = pre.parameters;
  std::printf("%s: lcgi cache version %u, %s\n", path.c_str(), info.version,
              Bytes(info.fileBytes).c_str());
  std::printf("scene geometry hash %016llx, parameter hash %016llx\n",
              static_cast<unsigned long long>(info.sceneHash),
              static_cast<unsigned long long>(info.parameterHash));
  std::printf("points        %zu (base spacing %.4g m)\n", pre.points.size(), p.pointSpacing);
  std::printf("vpls          %zu (base spacing %.4g m)\n", pre.vpls.size(), p.vplSpacing);
  std::printf("sphere tree   %zu nodes\n", pre.sphereTree.nodes.size());
  std::printf("box tree      %zu nodes\n", pre.boxTree.nodes.size());
  uint64_t visible = 0;
  for (uint64_t w : pre.visibility.words()) visible += static_cast<uint64_t>(std::popcount(w));
  const double pairs =
      static_cast<double>(pre.points.size()) * static_cast<double>(pre.vpls.size());
  std::printf("visibility    %u x %u bits, %.1f%% set\n", pre.visibility.rows(),
              pre.visibility.cols(),
              pairs > 0 ? 100.0 * static_cast<double>(visible) / pairs : 0.0);
  std::printf("compression   %s raw -> %s (ratio %.2f; %u base vectors, h = %u, %u-bit blocks)\n",
              Bytes(info.visibilityRawBytes).c_str(), Bytes(info.visibilityCompressedBytes).c_str(),
              info.visibilityCompressedBytes
                  ? static_cast<double>(info.visibilityRawBytes) /
                        static_cast<double>(info.visibilityCompressedBytes)
                  : 0.0,
              info.visibilityBases, info.visibilityMaxDistance, info.visibilityBlockBits);
  std::printf("sections     ");
  for (const CacheInfo::Section& s : info.sections)
    std::printf(" %s %s;", s.tag.c_str(), Bytes(s.bytes).c_str());
  std::printf("\n");
  std::printf(
      "parameters    points %u, vpls %u, point spacing %g, vpl spacing %g (0 = from count), "
      "seed %llu\n",
      p.requestedPoints, p.requestedVpls, p.requestedPointSpacing, p.requestedVplSpacing,
      static_cast<unsigned long long>(p.seed));
  std::printf(
      "              particles/light %u, bounces %d, AO rays %d, AO distance %g, min radius "
      "scale %g, crease cos %g\n",
      p.particlesPerLight, p.bounces, p.aoRays, p.aoDistance, p.minRadiusScale, p.creaseCos);
  std::printf(
      "              max failures %u, max darts %llu, batch %u, count tolerance %g, max "
      "iterations %d\n",
      p.maxFailures, static_cast<unsigned long long>(p.maxDarts), p.batchSize, p.countTolerance,
      p.maxIterations);
  return 0;
}

const Registrar kRegistrar{
    {"inspect", "prints what a cache file holds", [](CLI::App& app) -> std::function<int()> {
       auto path = std::make_shared<std::string>();
       app.add_option("cache", *path, "cache file (from lcgi precompute)")->required();
       return [path] { return Run(*path); };
     }}};

}  // namespace

}  // namespace lcgi::app
