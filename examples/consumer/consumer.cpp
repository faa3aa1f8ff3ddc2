// The smallest program on the installed lcgi: load the default scene and trace one ray.
#include <cstdio>

#include "lcgi/rt/raytracer.h"
#include "lcgi/scene/sceneloader.h"

int main() {
  const lcgi::Scene scene = lcgi::LoadScene("cornell");
  const lcgi::RayTracer tracer(scene);
  lcgi::RayHit rh;
  rh.ray.org = scene.camera.position;
  rh.ray.dir = lcgi::Normalize(scene.camera.target - scene.camera.position);
  tracer.Intersect(rh);
  std::printf("%zu triangles, centre ray hits triangle %u at t = %g\n", scene.triangles.size(),
              rh.hit.triangle, rh.ray.tfar);
  return rh.hit.triangle == lcgi::kNoHit ? 1 : 0;
}
