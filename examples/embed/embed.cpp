// examples/embed: a tiny ray tracer of its own (brute-force ray-triangle tests, Lambertian
// shading, hard shadows) that adds one diffuse bounce of indirect light with the lcgi library:
//
//   1. once per scene: the pre-process, lcgi::Precompute (or lcgi::LoadCache of a saved one);
//   2. per frame, when the lights moved: lcgi::GiPipeline::Update (VPL energies, light tree,
//      Lightcuts) computes the irradiance of the pre-process' points;
//   3. per shading point: lcgi::PointSet::Interpolate over GiPipeline::irradiance().
//
// usage: embed [scene] [--cache FILE] [--frames N] [--points N] [--vpls N] [--pixel SX,SY]
//              [--image out.ppm]
// For each frame (light animation time 0, 0.5, 1, ... s) it prints the surface point seen through
// image point (SX, SY) (default 0.3,0.8), its normal and the indirect irradiance there, W/m^2:
//   frame 0 time 0 hit X,Y,Z normal X,Y,Z irradiance R G B
// `lcgi probe <scene> --points N --vpls N --light-time T --at X,Y,Z --normal X,Y,Z` prints the
// same.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "lcgi/precompute/cache.h"
#include "lcgi/precompute/precompute.h"
#include "lcgi/rt/raytracer.h"
#include "lcgi/runtime/gipipeline.h"
#include "lcgi/runtime/pointset.h"
#include "lcgi/scene/sceneloader.h"
#include "lcgi/util/error.h"

namespace {

using lcgi::Vec3;

// ---- The host ray tracer: its own intersection code, shading and camera. -------------------

struct Hit {
  float t = INFINITY;
  uint32_t triangle = ~0u;
  float u = 0, v = 0;  ///< barycentrics: p = (1 - u - v) p0 + u p1 + v p2
};

class TinyTracer {
 public:
  explicit TinyTracer(const lcgi::Scene& scene) : scene_(scene) {}

  /// Closest hit of o + t d, t in (eps, tmax) (Moeller and Trumbore 1997, both sides).
  bool Trace(Vec3 o, Vec3 d, float tmax, Hit& hit) const {
    hit = Hit{};
    hit.t = tmax;
    for (uint32_t i = 0; i < scene_.triangles.size(); ++i) {
      const lcgi::Triangle& tri = scene_.triangles[i];
      const Vec3 p0 = scene_.positions[tri.v[0]];
      const Vec3 e1 = scene_.positions[tri.v[1]] - p0, e2 = scene_.positions[tri.v[2]] - p0;
      const Vec3 q = lcgi::Cross(d, e2);
      const float det = lcgi::Dot(e1, q);
      if (std::abs(det) < 1e-12f) continue;
      const float inv = 1 / det;
      const Vec3 s = o - p0;
      const float u = lcgi::Dot(s, q) * inv;
      if (u < 0 || u > 1) continue;
      const Vec3 r = lcgi::Cross(s, e1);
      const float v = lcgi::Dot(d, r) * inv;
      if (v < 0 || u + v > 1) continue;
      const float t = lcgi::Dot(e2, r) * inv;
      if (t > 1e-4f && t < hit.t) hit = Hit{t, i, u, v};
    }
    return hit.triangle != ~0u;
  }

  /// The primary ray through image point (sx, sy) in [0, 1]^2 (y down) of the scene's camera.
  void CameraRay(float sx, float sy, float aspect, Vec3& o, Vec3& d) const {
    const lcgi::Camera& c = scene_.camera;
    const Vec3 f = lcgi::Normalize(c.target - c.position);
    const Vec3 r = lcgi::Normalize(lcgi::Cross(f, c.up));
    const Vec3 u = lcgi::Cross(r, f);
    const float h = std::tan(0.5f * c.fovYDeg * lcgi::kPi / 180);
    o = c.position;
    d = lcgi::Normalize(f + r * ((2 * sx - 1) * h * aspect) + u * ((1 - 2 * sy) * h));
  }

  /// The shading normal at a hit, turned towards the ray's origin.
  Vec3 Normal(const Hit& hit, Vec3 d) const {
    Vec3 n = scene_.ShadingNormal(hit.triangle, hit.u, hit.v);
    if (lcgi::Dot(scene_.GeometricNormal(hit.triangle), d) > 0) n = -n;
    return n;
  }

  /// Direct irradiance at p (normal n) from the lights, with shadow rays, W/m^2.
  lcgi::Rgb Direct(Vec3 p, Vec3 n, const std::vector<lcgi::Light>& lights) const {
    lcgi::Rgb e;
    for (const lcgi::Light& l : lights) {
      const Vec3 toLight = l.position - p;
      const float d2 = lcgi::LengthSquared(toLight), dist = std::sqrt(d2);
      const Vec3 w = toLight / dist;
      const float cosine = lcgi::Dot(n, w);
      Hit blocker;
      if (cosine <= 0 || Trace(p + n * 1e-4f, w, dist - 2e-4f, blocker)) continue;
      e += l.IntensityTowards(-w) * (cosine / d2);
    }
    return e;
  }

 private:
  const lcgi::Scene& scene_;
};

// ---- Command line. ---------------------------------------------------------------------------

struct Args {
  std::string scene = "cornell";
  std::string cache;
  std::string image;
  int frames = 3;
  uint32_t points = 2000, vpls = 300;
  float sx = 0.3f, sy = 0.8f;
};

Args Parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw lcgi::Error(arg + ": needs a value");
      return argv[++i];
    };
    if (arg == "--cache")
      a.cache = value();
    else if (arg == "--image")
      a.image = value();
    else if (arg == "--frames")
      a.frames = std::atoi(value().c_str());
    else if (arg == "--points")
      a.points = static_cast<uint32_t>(std::atol(value().c_str()));
    else if (arg == "--vpls")
      a.vpls = static_cast<uint32_t>(std::atol(value().c_str()));
    else if (arg == "--pixel") {
      if (std::sscanf(value().c_str(), "%f,%f", &a.sx, &a.sy) != 2)
        throw lcgi::Error("--pixel: expected SX,SY in [0, 1]");
    } else if (!arg.empty() && arg[0] != '-')
      a.scene = arg;
    else
      throw lcgi::Error(arg + ": unknown option");
  }
  if (a.frames < 1 || a.points < 1 || a.vpls < 1)
    throw lcgi::Error("--frames, --points and --vpls must be positive");
  return a;
}

/// A small PPM of the host tracer's image: direct + indirect, gamma 2.2.
void WritePpm(const std::string& path, const TinyTracer& tracer, const lcgi::Scene& scene,
              const std::vector<lcgi::Light>& lights, const lcgi::PointSet& points,
              const std::vector<lcgi::Rgb>& irradiance) {
  const int w = 160, h = 90;
  std::ofstream out(path, std::ios::binary);
  out << "P6\n" << w << " " << h << "\n255\n";
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      Vec3 o, d;
      tracer.CameraRay((x + 0.5f) / w, (y + 0.5f) / h, static_cast<float>(w) / h, o, d);
      lcgi::Rgb l;
      Hit hit;
      if (tracer.Trace(o, d, INFINITY, hit)) {
        const Vec3 p = o + d * hit.t, n = tracer.Normal(hit, d);
        const lcgi::Rgb e = tracer.Direct(p, n, lights) + points.Interpolate(p, n, irradiance);
        l = scene.materials[scene.triangles[hit.triangle].material].albedo * e * (1 / lcgi::kPi);
      }
      for (int c = 0; c < 3; ++c)
        out.put(
            static_cast<char>(std::lround(255 * std::pow(std::clamp(l[c], 0.0f, 1.0f), 1 / 2.2f))));
    }
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Args args = Parse(argc, argv);
    const lcgi::Scene scene = lcgi::LoadScene(args.scene);
    const TinyTracer host(scene);

    // 1. The pre-process (lcgi needs its own Embree tracer for it and for the VPL update).
    const lcgi::RayTracer tracer(scene);
    lcgi::PrecomputeOptions options;
    options.points = args.points;
    options.vpls = args.vpls;
    lcgi::Precomputed pre;
    if (!args.cache.empty() && std::filesystem::exists(args.cache)) {
      lcgi::CacheLoadOptions load;
      load.sceneHash = scene.GeometryHash();
      load.parameterHash = lcgi::PrecomputeParameters::From(options).Hash();
      pre = lcgi::LoadCache(args.cache, load);
      std::printf("pre-process read from %s\n", args.cache.c_str());
    } else {
      pre = lcgi::Precompute(scene, tracer, options);
      if (!args.cache.empty()) lcgi::SaveCache(args.cache, pre);
      std::printf("pre-process built\n");
    }
    std::printf("%zu points, %zu VPLs\n", pre.points.size(), pre.vpls.size());

    // 2. The run-time stage and the point lookup (Lightcuts, sphere bounds, tau 0.02, Shepard
    //    interpolation), with the clamp `lcgi` uses by default (--clamp auto): a VPL's M * G is
    //    at most 1 / s^2, s the VPL spacing, against bright speckles along edges and corners.
    lcgi::GiOptions giOptions;
    const float spacing = pre.parameters.vplSpacing;
    giOptions.cuts.clamp = spacing > 0 ? 1 / (spacing * spacing) : 0;
    lcgi::GiPipeline gi(tracer, pre, giOptions);
    const lcgi::PointSet points(pre.points);

    Vec3 o, d;
    host.CameraRay(args.sx, args.sy, 16.0f / 9.0f, o, d);
    Hit hit;
    if (!host.Trace(o, d, INFINITY, hit)) throw lcgi::Error("the probe ray hits nothing");
    const Vec3 p = o + d * hit.t, n = host.Normal(hit, d);
    for (int f = 0; f < args.frames; ++f) {
      const float t = 0.5f * f;
      const std::vector<lcgi::Light> lights = lcgi::LightsAt(scene, t);
      gi.Update(lights);  // the lights moved: new VPL energies, tree, cuts
      // 3. Indirect irradiance at the host's hit point, W/m^2.
      const lcgi::Rgb e = points.Interpolate(p, n, gi.irradiance());
      std::printf(
          "frame %d time %.9g hit %.9g,%.9g,%.9g normal %.9g,%.9g,%.9g irradiance %.6e "
          "%.6e %.6e\n",
          f, t, p.x, p.y, p.z, n.x, n.y, n.z, e.r, e.g, e.b);
      if (!args.image.empty() && f == 0)
        WritePpm(args.image, host, scene, lights, points, gi.irradiance());
    }
    return 0;
  } catch (const lcgi::Error& e) {
    std::fprintf(stderr, "embed: %s\n", e.what());
    return 1;
  }
}
