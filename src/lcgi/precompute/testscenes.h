// Small scenes built in code for the pre-process tests: a room with a closed box standing on its
// floor, the inside of a sphere, and two closed rooms side by side. Header-only; tests only.
#pragma once

#include <string>

#include "lcgi/scene/scene.h"
#include "lcgi/scene/shapes.h"

namespace lcgi::testscenes {

/// Appends a mesh with its own material of the given albedo.
inline void AddMesh(Scene& scene, const TriMesh& mesh, Rgb albedo, const std::string& name) {
  const auto base = static_cast<uint32_t>(scene.positions.size());
  const auto material = static_cast<uint32_t>(scene.materials.size());
  Material m;
  m.albedo = albedo;
  m.name = name;
  scene.materials.push_back(m);
  scene.positions.insert(scene.positions.end(), mesh.positions.begin(), mesh.positions.end());
  scene.normals.insert(scene.normals.end(), mesh.normals.begin(), mesh.normals.end());
  for (const auto& t : mesh.triangles) {
    Triangle tri;
    for (int k = 0; k < 3; ++k) tri.v[k] = base + t[k];
    tri.material = material;
    scene.triangles.push_back(tri);
  }
}

inline Light PointLight(Vec3 p) {
  Light l;
  l.type = LightType::kPoint;
  l.position = p;
  l.intensity = Rgb(10.0f);
  return l;
}

/// The room [0, 4] x [0, 3] x [0, 4] seen from inside (albedo 0.5) with the closed box
/// kBoxLower..kBoxUpper (albedo 0.8, 0.2, 0.2) standing on its floor, lit by a point light.
inline constexpr Vec3 kRoomSize{4, 3, 4};
inline constexpr Vec3 kBoxLower{1.5f, 0, 1.5f}, kBoxUpper{2.5f, 1, 2.5f};
inline Scene RoomWithBox(bool withBox = true) {
  Scene s;
  s.name = withBox ? "room-with-box" : "room";
  AddMesh(s, MakeBox(Vec3{0, 0, 0}, kRoomSize, /*inward=*/true), Rgb(0.5f), "walls");
  if (withBox) AddMesh(s, MakeBox(kBoxLower, kBoxUpper), Rgb(0.8f, 0.2f, 0.2f), "box");
  s.lights.push_back(PointLight({1, 2.5f, 1}));
  s.camera.position = {2, 1.5f, 3.9f};
  s.camera.target = {2, 1, 0};
  return s;
}

/// The inside of a sphere of radius R (icosphere, flat triangles, smooth inward normals).
inline Scene SphereInterior(float radius = 1, int subdivisions = 3) {
  Scene s;
  s.name = "sphere-interior";
  AddMesh(s, MakeSphere(Vec3{0, 0, 0}, radius, subdivisions, /*inward=*/true), Rgb(0.5f), "sphere");
  s.lights.push_back(PointLight({0.2f * radius, 0.1f * radius, 0}));
  s.camera.position = {0, 0, 0.5f * radius};
  return s;
}

/// Two closed rooms [0, 2]^3 and [2.2, 4.2] x [0, 2] x [0, 2], each seen from inside and lit by
/// its own light: nothing in one can see anything in the other.
inline constexpr float kSecondRoomX = 2.2f;
inline Scene TwoRooms() {
  Scene s;
  s.name = "two-rooms";
  AddMesh(s, MakeBox(Vec3{0, 0, 0}, Vec3{2, 2, 2}, true), Rgb(0.5f), "a");
  AddMesh(s, MakeBox(Vec3{kSecondRoomX, 0, 0}, Vec3{kSecondRoomX + 2, 2, 2}, true), Rgb(0.6f), "b");
  s.lights.push_back(PointLight({1, 1.5f, 1}));
  s.lights.push_back(PointLight({kSecondRoomX + 1, 1.5f, 1}));
  s.camera.position = {1, 1, 1};
  return s;
}

}  // namespace lcgi::testscenes
