// VPL intensity updater: visibility from the light times the Voronoi cell of directions (thesis
// §3.4, Laine et al. 2007).
#include "lcgi/runtime/vplenergy.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <numbers>

#include "lcgi/runtime/pointgrid.h"

namespace lcgi {

namespace {

constexpr int kRayBlock = 256;  // rays per occlusion stream call

// Stage clock for the statistics: process CPU time, ms (all threads; the machine is shared).
double CpuMs() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}
double MsSince(double& t) {
  const double now = CpuMs();
  const double ms = now - t;
  t = now;
  return ms;
}

// Marks the VPLs that are sites of the light: facing it, in front of a spot (inside its cut-off
// cone), and unoccluded (shadow ray from the VPL, offset along its normal, to the light).
std::vector<uint8_t> SiteMask(const RayTracer& tracer, std::span<const Vpl> vpls,
                              const Light& light, const Frame& frame) {
  const float eps = RayEpsilon(tracer.scene());
  std::vector<uint8_t> site(vpls.size(), 0);
  const size_t n = vpls.size();
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, n, kRayBlock),
      [&](const auto& r) {
        Ray rays[kRayBlock];
        size_t index[kRayBlock];
        int count = 0;
        for (size_t i = r.begin(); i < r.end(); ++i) {
          const Vpl& v = vpls[i];
          const Vec3 toLight = light.position - v.position;
          if (!(Dot(v.normal, toLight) > 0)) continue;  // faces away (or degenerate)
          if (light.type == LightType::kSpot) {
            const float c = -Dot(toLight, frame.z);  // dot(axis, y - l)
            const float len = Length(toLight);
            if (!(c > 0) || c < light.cosCutoff * len) continue;
          }
          const Vec3 org = v.position + v.normal * eps;
          const Vec3 d = light.position - org;
          const float dist = Length(d);
          if (!(dist > eps)) {
            site[i] = 1;  // touching the light: nothing can be in between
            continue;
          }
          Ray& ray = rays[count];
          ray = Ray{};
          ray.org = org;
          ray.dir = d / dist;
          ray.tnear = 0;
          ray.tfar = dist - eps;
          index[count++] = i;
        }
        tracer.OccludedStream(std::span<Ray>(rays, count));
        for (int k = 0; k < count; ++k)
          if (rays[k].tfar >= 0) site[index[k]] = 1;
      },
      tbb::simple_partitioner());  // ranges of at most kRayBlock
  return site;
}

// Hit (1) or miss (0) of rays from the light along the given directions. The directions come
// in grid order, so consecutive ones are coherent: packets of 16 (Embree's coherent path).
std::vector<uint8_t> TraceFromLight(const RayTracer& tracer, Vec3 origin,
                                    std::span<const Vec3> dirs) {
  std::vector<uint8_t> hit(dirs.size(), 0);
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, dirs.size(), kRayBlock),
      [&](const auto& r) {
        RayHit16 packet;
        alignas(64) int32_t valid[16];
        for (size_t b = r.begin(); b < r.end(); b += 16) {
          const int count = static_cast<int>(std::min<size_t>(16, r.end() - b));
          for (int i = 0; i < 16; ++i) {
            valid[i] = i < count ? -1 : 0;
            const Vec3 d = dirs[b + std::min(i, count - 1)];
            packet.orgX[i] = origin.x, packet.orgY[i] = origin.y, packet.orgZ[i] = origin.z;
            packet.dirX[i] = d.x, packet.dirY[i] = d.y, packet.dirZ[i] = d.z;
            packet.tnear[i] = 0, packet.tfar[i] = kInfinity, packet.time[i] = 0;
            packet.mask[i] = 0xffffffffu, packet.id[i] = 0, packet.flags[i] = 0;
          }
          tracer.Occluded16(valid, packet);
          for (int i = 0; i < count; ++i) hit[b + i] = packet.tfar[i] < 0;
        }
      },
      tbb::simple_partitioner());  // ranges of at most kRayBlock
  return hit;
}

// The light's emission domain as a grid of cells: the six faces of a cube map (point light) or
// one square over the disc (spot; samples outside the disc are invalid).
struct Domain {
  bool spot = false;
  Frame frame;
  double discRadius = 1;
  int faces = 6;
  int n = 1;  // cells per face side

  // Direction at continuous grid coordinates (a, b) in [0, n]^2 of face f; false outside.
  bool Direction(int f, double a, double b, Vec3& dir) const {
    const double s = -1 + 2 * a / n, t = -1 + 2 * b / n;
    if (spot) {
      const double x = discRadius * s, y = discRadius * t;
      if (x * x + y * y > discRadius * discRadius) return false;
      const double z = std::sqrt(std::max(0.0, 1 - x * x - y * y));
      dir =
          frame.ToWorld(Vec3(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)));
      return true;
    }
    Vec3 v;
    const int k = f / 2;
    v[k] = (f & 1) ? -1.0f : 1.0f;
    v[(k + 1) % 3] = static_cast<float>(s);
    v[(k + 2) % 3] = static_cast<float>(t);
    dir = Normalize(v);
    return true;
  }

  // The cell (index f n^2 + j n + i) holding unit direction w, or -1 outside the domain.
  [[nodiscard]] int64_t CellOf(Vec3 w) const {
    double s, t;
    int f = 0;
    if (spot) {
      const Vec3 l = frame.ToLocal(w);
      s = l.x / discRadius, t = l.y / discRadius;
    } else {
      const Vec3 a(std::abs(w.x), std::abs(w.y), std::abs(w.z));
      const int k = a.x >= a.y && a.x >= a.z ? 0 : (a.y >= a.z ? 1 : 2);
      f = 2 * k + (w[k] < 0);
      s = w[(k + 1) % 3] / a[k], t = w[(k + 2) % 3] / a[k];
    }
    const int i = static_cast<int>(std::floor((s + 1) * 0.5 * n));
    const int j = static_cast<int>(std::floor((t + 1) * 0.5 * n));
    if (!(i >= 0 && i < n && j >= 0 && j < n)) return -1;
    return (static_cast<int64_t>(f) * n + j) * n + i;
  }
};

struct EscapeSamples {
  std::vector<Vec3> escape;      // directions that hit nothing: sites whose power is discarded
  std::vector<Vec3> hit;         // hitting directions next to escaping ones: their cells' power
                                 // goes back to the nearest VPL site
  std::vector<uint8_t> refined;  // per grid cell: sampled finely (the silhouette band)
  // Per sample of escape and hit: the same number for the same sample of the grid in every
  // frame (cell * refine^2 + sub-sample; a coarse site is its cell's sub-sample 0), for the
  // Voronoi cells' history.
  std::vector<uint32_t> escapeKey, hitKey;
};

// Escape sites (see the header): a coarse grid of samples over the domain; a cell whose centre
// and corners disagree (it straddles a silhouette) is refined into refine^2 sub-samples, and
// both its misses (escape sites) and hits (returned to the VPLs) become sites. The VPL/escape
// boundary then lies between hit and miss samples of the fine spacing, with no bias towards
// either side, while the interior of an escaping region needs only the coarse sites.
EscapeSamples FindEscapes(const RayTracer& tracer, const Light& light, const Domain& d,
                          int refine) {
  const int n = d.n, nc = n + 1;
  std::vector<Vec3> dirs;
  std::vector<int32_t> corner(static_cast<size_t>(d.faces) * nc * nc, -1);
  std::vector<int32_t> centre(static_cast<size_t>(d.faces) * n * n, -1);
  for (int f = 0; f < d.faces; ++f)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) {
        Vec3 dir;
        if (d.Direction(f, i, j, dir)) {
          corner[(static_cast<size_t>(f) * nc + j) * nc + i] = static_cast<int32_t>(dirs.size());
          dirs.push_back(dir);
        }
        if (i < n && j < n && d.Direction(f, i + 0.5, j + 0.5, dir)) {
          centre[(static_cast<size_t>(f) * n + j) * n + i] = static_cast<int32_t>(dirs.size());
          dirs.push_back(dir);
        }
      }
  const std::vector<uint8_t> hit = TraceFromLight(tracer, light.position, dirs);
  // Per cell: 0 all samples hit (or none is in the domain), 1 all miss, 2 mixed.
  std::vector<uint8_t> state(static_cast<size_t>(d.faces) * n * n, 0);
  auto cellIndex = [&](int f, int i, int j) { return (static_cast<size_t>(f) * n + j) * n + i; };
  for (int f = 0; f < d.faces; ++f)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const size_t c0 = (static_cast<size_t>(f) * nc + j) * nc + i;
        const int32_t samples[5] = {centre[cellIndex(f, i, j)], corner[c0], corner[c0 + 1],
                                    corner[c0 + nc], corner[c0 + nc + 1]};
        bool anyHit = false, anyMiss = false;
        for (int32_t s : samples)
          if (s >= 0) (hit[s] ? anyHit : anyMiss) = true;
        state[cellIndex(f, i, j)] = anyMiss ? (anyHit ? 2 : 1) : 0;
      }
  // Refined: the mixed cells and their neighbours (a silhouette that clips a cell without
  // flipping any of its five samples lies next to a mixed cell).
  EscapeSamples out;
  out.refined.assign(state.size(), 0);
  std::vector<Vec3> fine;
  std::vector<uint32_t> fineKey;
  for (int f = 0; f < d.faces; ++f)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        bool nearMixed = false;
        for (int dj = -1; dj <= 1; ++dj)
          for (int di = -1; di <= 1; ++di) {
            const int a = i + di, b = j + dj;
            if (a >= 0 && a < n && b >= 0 && b < n && state[cellIndex(f, a, b)] == 2)
              nearMixed = true;
          }
        const uint8_t st = state[cellIndex(f, i, j)];
        const int32_t c = centre[cellIndex(f, i, j)];
        if (!nearMixed && st == 0) continue;  // all hit: the VPLs' cells cover it
        const uint32_t key = static_cast<uint32_t>(cellIndex(f, i, j) * refine * refine);
        if (!nearMixed && st == 1 && c >= 0) {
          out.escape.push_back(dirs[c]);  // wholly escaping: one coarse site
          out.escapeKey.push_back(key);
          continue;
        }
        out.refined[cellIndex(f, i, j)] = 1;
        for (int t = 0; t < refine; ++t)
          for (int s = 0; s < refine; ++s) {
            Vec3 dir;
            if (d.Direction(f, i + (s + 0.5) / refine, j + (t + 0.5) / refine, dir)) {
              fine.push_back(dir);
              fineKey.push_back(key + static_cast<uint32_t>(t * refine + s));
            }
          }
      }
  const std::vector<uint8_t> fineHit = TraceFromLight(tracer, light.position, fine);
  for (size_t k = 0; k < fine.size(); ++k) {
    (fineHit[k] ? out.hit : out.escape).push_back(fine[k]);
    (fineHit[k] ? out.hitKey : out.escapeKey).push_back(fineKey[k]);
  }
  return out;
}

}  // namespace

std::vector<double> LightPowerFractions(const RayTracer& tracer, std::span<const Vpl> vpls,
                                        const Light& light, const VplEnergyOptions& options,
                                        double* escaped, VplEnergyStats* stats,
                                        CellHistory* history) {
  std::vector<double> fraction(vpls.size(), 0.0);
  if (escaped) *escaped = 0;
  if (!IsFinite(light.position)) return fraction;
  const bool spot = light.type == LightType::kSpot;
  Vec3 axis = Normalize(light.direction);
  if (spot && !(LengthSquared(axis) > 0)) return fraction;
  if (!spot) axis = Vec3(0, 0, 1);
  const Frame frame = Frame::FromZ(axis);
  // Disc radius of a spot's cut-off cone: sin of its half-angle (1 for the 180-degree spot).
  const double c = std::clamp(static_cast<double>(light.cosCutoff), 0.0, 1.0);
  const double discRadius = std::sqrt(1 - c * c);
  if (spot && !(discRadius > 0)) return fraction;

  VplEnergyStats local;
  double clock = CpuMs();
  const std::vector<uint8_t> isSite = SiteMask(tracer, vpls, light, frame);
  local.shadowMs = MsSince(clock);
  std::vector<uint32_t> siteIndex;
  for (size_t i = 0; i < vpls.size(); ++i)
    if (isSite[i]) siteIndex.push_back(static_cast<uint32_t>(i));
  EscapeSamples escapes;
  Domain domain;
  if (options.escapeSamples > 0) {
    domain.spot = spot;
    domain.frame = frame;
    domain.discRadius = discRadius;
    domain.faces = spot ? 1 : 6;
    const double perFace =
        spot ? 4 * options.escapeSamples / std::numbers::pi : options.escapeSamples / 6.0;
    domain.n = std::max(1, static_cast<int>(std::lround(std::sqrt(perFace))));
    escapes = FindEscapes(tracer, light, domain, std::max(1, options.escapeRefinement));
  }
  local.escapeMs = MsSince(clock);
  const size_t numSites = siteIndex.size(), numEscape = escapes.escape.size();

  // The VPL sites, as directions and as 3D points for the nearest-site search (disc: z = 0).
  // In the silhouette band the fine hit/miss samples alone draw the boundary (a VPL there,
  // closer to the silhouette than the samples, would push it outwards): the band's VPLs are
  // left out of the diagram and receive power through the hit samples nearest to them.
  // (The per-site maps here and below in parallel: tens of thousands of sites a frame.)
  std::vector<Vec3> vplDir(numSites), vplPoint(numSites);
  std::vector<uint8_t> inBand(numSites, 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, numSites, 4096), [&](const auto& r) {
    for (size_t k = r.begin(); k < r.end(); ++k) {
      vplDir[k] = Normalize(vpls[siteIndex[k]].position - light.position);
      const Vec3 w = frame.ToLocal(vplDir[k]);
      vplPoint[k] = spot ? Vec3(w.x, w.y, 0) : vplDir[k];
      const int64_t cell = escapes.refined.empty() ? -1 : domain.CellOf(vplDir[k]);
      inBand[k] = cell >= 0 && escapes.refined[cell];
    }
  });
  std::vector<uint32_t> inDiagram;  // numbers k of the VPL sites that are diagram sites
  for (size_t k = 0; k < numSites; ++k)
    if (!inBand[k]) inDiagram.push_back(static_cast<uint32_t>(k));
  const size_t numVplSites = inDiagram.size(), numHit = escapes.hit.size();
  const size_t numKept = numVplSites + numHit;  // sites whose cells' power is kept
  const size_t numAll = numKept + numEscape;

  // Sites in the domain: the VPLs, the hit samples, the escape sites. The escape sites' cells
  // are not needed (their power is what the others do not get): the clipping method only
  // uses them to bound the other cells.
  std::vector<Vec3> dirs(numAll);
  for (size_t m = 0; m < numVplSites; ++m) dirs[m] = vplDir[inDiagram[m]];
  std::copy(escapes.hit.begin(), escapes.hit.end(), dirs.begin() + numVplSites);
  std::copy(escapes.escape.begin(), escapes.escape.end(), dirs.begin() + numKept);
  VoronoiAreas cells;
  double domainArea = 0;
  VoronoiOptions voronoi = options.voronoi;
  voronoi.algorithm = options.method;
  voronoi.cellsNeeded = numKept;
  // Keys for the cells' history: a VPL's index, or the number of VPLs plus a sample's key.
  std::vector<uint32_t> keys;
  if (history) {
    keys.resize(numAll);
    const auto base = static_cast<uint32_t>(vpls.size());
    for (size_t m = 0; m < numVplSites; ++m) keys[m] = siteIndex[inDiagram[m]];
    for (size_t k = 0; k < numHit; ++k) keys[numVplSites + k] = base + escapes.hitKey[k];
    for (size_t k = 0; k < numEscape; ++k) keys[numKept + k] = base + escapes.escapeKey[k];
    voronoi.history = history;
    voronoi.keys = keys;
  }
  if (spot) {
    std::vector<Point2> points(numAll);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, numAll, 4096), [&](const auto& r) {
      for (size_t k = r.begin(); k < r.end(); ++k) {
        const Vec3 w = frame.ToLocal(dirs[k]);
        points[k] = {w.x, w.y};
      }
    });
    local.projectMs = MsSince(clock);
    cells = DiscVoronoiAreas(points, discRadius, voronoi);
    domainArea = std::numbers::pi * discRadius * discRadius;
  } else {
    local.projectMs = MsSince(clock);
    cells = SphereVoronoiAreas(dirs, voronoi);
    domainArea = 4 * std::numbers::pi;
  }
  local.cellsMs = MsSince(clock);
  local.qhullMs = cells.qhullMs;
  double kept = 0;
  for (size_t m = 0; m < numVplSites; ++m) {
    fraction[siteIndex[inDiagram[m]]] = cells.area[m] / domainArea;
    kept += cells.area[m] / domainArea;
  }
  double esc = 0;
  if (cells.method == VoronoiMethod::kClipping && numEscape > 0) {
    for (size_t k = numVplSites; k < numKept; ++k) kept += cells.area[k] / domainArea;
    esc = std::max(0.0, 1 - kept);
  } else {
    for (size_t k = numKept; k < numAll; ++k) esc += cells.area[k] / domainArea;
  }
  // The hit samples' cells go to the VPL site nearest to them (whose VPL-only cell holds them).
  if (!escapes.hit.empty()) {
    const PointGrid grid(vplPoint, 0);
    for (size_t k = numVplSites; k < numKept; ++k) {
      const Vec3 w = frame.ToLocal(dirs[k]);
      const int nearest = grid.Nearest(spot ? Vec3(w.x, w.y, 0) : dirs[k]);
      if (nearest >= 0) {
        fraction[siteIndex[nearest]] += cells.area[k] / domainArea;
      } else {
        esc += cells.area[k] / domainArea;  // no VPL site: nobody to give it to
      }
    }
  }
  if (escaped) *escaped = esc;
  local.assignMs = MsSince(clock);
  if (stats) {
    local.sites = static_cast<int>(numSites);
    local.escapeSites = static_cast<int>(numEscape);
    local.hitSamples = static_cast<int>(escapes.hit.size());
    if (!keys.empty()) {
      local.cellsKept = static_cast<int>(history->stats().clipped);
      local.cellOverlaps = history->stats().overlaps;
    }
    local.methods.push_back(cells.method);
    local.slabs.push_back(cells.slabs);
    stats->Add(local);
  }
  return fraction;
}

void VplEnergyStats::Add(const VplEnergyStats& o) {
  sites += o.sites;
  escapeSites += o.escapeSites;
  hitSamples += o.hitSamples;
  cellsKept += o.cellsKept;
  cellOverlaps += o.cellOverlaps;
  emitted += o.emitted;
  escaped += o.escaped;
  methods.insert(methods.end(), o.methods.begin(), o.methods.end());
  slabs.insert(slabs.end(), o.slabs.begin(), o.slabs.end());
  shadowMs += o.shadowMs;
  escapeMs += o.escapeMs;
  projectMs += o.projectMs;
  cellsMs += o.cellsMs;
  qhullMs += o.qhullMs;
  assignMs += o.assignMs;
}

std::vector<Rgb> ComputeVplPower(const RayTracer& tracer, std::span<const Vpl> vpls,
                                 std::span<const Light> lights, const VplEnergyOptions& options,
                                 VplEnergyStats* stats, VplEnergyHistory* history) {
  // The lights are independent: their updates run in parallel (each one parallel inside too).
  const size_t numLights = lights.size();
  std::vector<std::vector<double>> fraction(numLights);
  std::vector<double> escaped(numLights, 0.0);
  std::vector<VplEnergyStats> perLight(numLights);
  if (!options.keepCells) history = nullptr;
  if (history) history->lights.resize(numLights);
  tbb::parallel_for(size_t{0}, numLights, [&](size_t l) {
    if (lights[l].Power().IsBlack()) return;
    fraction[l] = LightPowerFractions(tracer, vpls, lights[l], options, &escaped[l], &perLight[l],
                                      history ? &history->lights[l] : nullptr);
  });
  std::vector<Rgb> power(vpls.size());
  for (size_t l = 0; l < numLights; ++l) {
    if (fraction[l].empty()) continue;
    const Rgb emitted = lights[l].Power();
    for (size_t i = 0; i < vpls.size(); ++i)
      if (fraction[l][i] > 0) power[i] += emitted * static_cast<float>(fraction[l][i]);
    if (stats) {
      stats->Add(perLight[l]);
      stats->emitted += emitted;
      stats->escaped += emitted * static_cast<float>(escaped[l]);
    }
  }
  return power;
}

std::vector<Rgb> VplIntensities(std::span<const Vpl> vpls, std::span<const Rgb> power) {
  std::vector<Rgb> intensity(vpls.size());
  const size_t n = std::min(vpls.size(), power.size());
  for (size_t i = 0; i < n; ++i) intensity[i] = vpls[i].albedo * power[i] * (1 / kPi);
  return intensity;
}

}  // namespace lcgi
