// `lcgi probe <scene> --at X,Y,Z --normal X,Y,Z`: the indirect irradiance the renderer would add
// at one surface point (point-set lookup over the Lightcuts or brute-force irradiance of the
// points, thesis §3.3), for scripts and for checking an embedding (examples/embed) against lcgi.
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "lcgi/app/command.h"
#include "lcgi/app/gioptions.h"
#include "lcgi/app/sceneargs.h"
#include "lcgi/rt/raytracer.h"
#include "lcgi/util/error.h"

namespace lcgi::app {
namespace {

struct ProbeArgs {
  SceneArgs scene;
  GiArgs gi;
  std::string at;      ///< --at X,Y,Z, m
  std::string normal;  ///< --normal X,Y,Z (normalised unless already of unit length)
};

int Run(const ProbeArgs& a) {
  const Vec3 p = ParseVec3(a.at, "--at");
  Vec3 n = ParseVec3(a.normal, "--normal");
  const float len = Length(n);
  if (!(len > 0)) throw Error("--normal: the normal must not be zero");
  // A normal printed from a unit vector is kept as it is, so the lookup sees the same floats.
  if (std::abs(len - 1) > 1e-6f) n = n / len;
  const Scene scene = LoadSceneFromArgs(a.scene);
  const RayTracer tracer(scene);
  GiSession gi(scene, tracer, a.gi);
  GiFrameStats s;
  gi.Update(scene.lights, &s);
  const Rgb e = gi.indirect().Irradiance(p, n);
  const Precomputed& pre = gi.precomputed();
  std::printf(
      "irradiance %.6e %.6e %.6e W/m^2 at %.9g,%.9g,%.9g normal %.9g,%.9g,%.9g (%s, %zu "
      "points, %zu VPLs, %s)\n",
      e.r, e.g, e.b, p.x, p.y, p.z, n.x, n.y, n.z, a.gi.nearest ? "nearest point" : "interpolated",
      pre.points.size(), pre.vpls.size(), gi.origin().c_str());
  return 0;
}

const Registrar kRegistrar{{"probe", "print the indirect irradiance at one surface point",
                            [](CLI::App& app) -> std::function<int()> {
                              auto a = std::make_shared<ProbeArgs>();
                              AddSceneOptions(app, a->scene);
                              a->gi.termCacheMb = 0;  // one frame
                              AddGiOptions(app, a->gi, /*withSwitch=*/false);
                              app.add_option("--at", a->at, "surface point X,Y,Z, m")->required();
                              app.add_option("--normal", a->normal,
                                             "surface normal X,Y,Z (towards the viewer)")
                                  ->required();
                              return [a] { return Run(*a); };
                            }}};

}  // namespace
}  // namespace lcgi::app
