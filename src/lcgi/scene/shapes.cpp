#include "lcgi/scene/shapes.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <tuple>
#include <unordered_map>
#include <utility>

#include "lcgi/util/rng.h"

namespace lcgi {

void TriMesh::AddFlatTriangle(Vec3 a, Vec3 b, Vec3 c, Vec3 outward) {
  Vec3 n = Normalize(Cross(b - a, c - a));
  if (Dot(n, outward) < 0) {
    std::swap(b, c);
    n = -n;
  }
  const auto base = static_cast<uint32_t>(positions.size());
  positions.insert(positions.end(), {a, b, c});
  normals.insert(normals.end(), {n, n, n});
  triangles.push_back({base, base + 1, base + 2});
}

void TriMesh::AddFlatQuad(Vec3 a, Vec3 b, Vec3 c, Vec3 d, Vec3 outward) {
  Vec3 n = Normalize(Cross(c - a, d - b));
  if (Dot(n, outward) < 0) {
    std::swap(b, d);
    n = -n;
  }
  const auto base = static_cast<uint32_t>(positions.size());
  positions.insert(positions.end(), {a, b, c, d});
  normals.insert(normals.end(), {n, n, n, n});
  triangles.push_back({base, base + 1, base + 2});
  triangles.push_back({base, base + 2, base + 3});
}

void TriMesh::ApplyTransform(const Transform& t) {
  if (t.IsIdentity()) return;
  for (Vec3& p : positions) p = t.Point(p);
  for (Vec3& n : normals) n = t.Normal(n);
  if (t.Mirrors())
    for (auto& tri : triangles) std::swap(tri[1], tri[2]);
}

void TriMesh::GenerateSmoothNormals(size_t firstTriangle, float maxAngleDeg) {
  if (firstTriangle >= triangles.size()) return;
  const float cosMax = std::cos(std::clamp(maxAngleDeg, 0.0f, 180.0f) * kPi / 180) - 1e-6f;
  const size_t count = triangles.size() - firstTriangle;
  uint32_t firstVertex = std::numeric_limits<uint32_t>::max();
  for (size_t t = firstTriangle; t < triangles.size(); ++t)
    for (uint32_t v : triangles[t]) firstVertex = std::min(firstVertex, v);
  // Faces around each distinct position.
  std::vector<Vec3> area(count), unit(count);
  std::unordered_map<uint64_t, std::vector<uint32_t>> around;
  auto key = [](Vec3 p) {
    uint32_t b[3];
    std::memcpy(b, &p, sizeof(b));
    return Mix64(Mix64(b[0] + (uint64_t{b[1]} << 32)) ^ b[2]);
  };
  std::vector<uint64_t> vertexKey(positions.size() - firstVertex);
  for (size_t v = firstVertex; v < positions.size(); ++v)
    vertexKey[v - firstVertex] = key(positions[v]);
  for (size_t i = 0; i < count; ++i) {
    const auto& t = triangles[firstTriangle + i];
    area[i] = Cross(positions[t[1]] - positions[t[0]], positions[t[2]] - positions[t[0]]);
    unit[i] = Normalize(area[i]);
    for (uint32_t v : t) {
      auto& faces = around[vertexKey[v - firstVertex]];
      if (faces.empty() || faces.back() != i) faces.push_back(static_cast<uint32_t>(i));
    }
  }
  // Per corner: the sum over the faces within the angle; equal sums share a vertex.
  std::vector<Vec3> newPositions(positions.begin(), positions.begin() + firstVertex);
  std::vector<Vec3> newNormals(normals.begin(), normals.begin() + firstVertex);
  const bool withUvs = !uvs.empty();
  std::vector<TexCoord> newUvs(uvs.begin(), uvs.begin() + (withUvs ? firstVertex : 0));
  std::map<std::tuple<uint32_t, float, float, float>, uint32_t> made;
  for (size_t i = 0; i < count; ++i) {
    auto& t = triangles[firstTriangle + i];
    for (uint32_t& v : t) {
      Vec3 sum{0, 0, 0};
      for (uint32_t f : around[vertexKey[v - firstVertex]])
        if (f == i || Dot(unit[f], unit[i]) >= cosMax) sum += area[f];
      Vec3 n = Normalize(sum);
      if (!(LengthSquared(n) > 0)) n = unit[i];
      auto [it, inserted] =
          made.try_emplace({v, n.x, n.y, n.z}, static_cast<uint32_t>(newPositions.size()));
      if (inserted) {
        newPositions.push_back(positions[v]);
        newNormals.push_back(n);
        if (withUvs) newUvs.push_back(uvs[v]);
      }
      v = it->second;
    }
  }
  positions = std::move(newPositions);
  normals = std::move(newNormals);
  uvs = std::move(newUvs);
}

TriMesh MakeBox(Vec3 lower, Vec3 upper, bool inward, uint8_t omitFaces) {
  TriMesh mesh;
  const Vec3 l = Min(lower, upper), u = Max(lower, upper);
  const float s = inward ? -1.0f : 1.0f;
  for (int axis = 0; axis < 3; ++axis) {
    for (int side = 0; side < 2; ++side) {
      if (omitFaces & (1u << (2 * axis + side))) continue;
      const int a = (axis + 1) % 3, b = (axis + 2) % 3;
      Vec3 corner[4];
      for (int k = 0; k < 4; ++k) {
        corner[k][axis] = side ? u[axis] : l[axis];
        corner[k][a] = (k == 1 || k == 2) ? u[a] : l[a];
        corner[k][b] = (k >= 2) ? u[b] : l[b];
      }
      Vec3 outward{0, 0, 0};
      outward[axis] = (side ? 1.0f : -1.0f) * s;
      mesh.AddFlatQuad(corner[0], corner[1], corner[2], corner[3], outward);
    }
  }
  return mesh;
}

TriMesh MakeQuad(const std::array<Vec3, 4>& c) {
  TriMesh mesh;
  const Vec3 n = Cross(c[2] - c[0], c[3] - c[1]);
  mesh.AddFlatQuad(c[0], c[1], c[2], c[3], n);
  return mesh;
}

TriMesh MakeSphere(Vec3 centre, float radius, int subdivisions, bool inward) {
  // Icosahedron (12 vertices, 20 faces), then midpoint subdivision projected onto the sphere.
  const float phi = (1 + std::sqrt(5.0f)) / 2;
  std::vector<Vec3> v = {{-1, phi, 0}, {1, phi, 0}, {-1, -phi, 0}, {1, -phi, 0},
                         {0, -1, phi}, {0, 1, phi}, {0, -1, -phi}, {0, 1, -phi},
                         {phi, 0, -1}, {phi, 0, 1}, {-phi, 0, -1}, {-phi, 0, 1}};
  for (Vec3& p : v) p = Normalize(p);
  std::vector<std::array<uint32_t, 3>> f = {
      {0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
      {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
      {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int level = 0; level < subdivisions; ++level) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> midpoints;
    auto midpoint = [&](uint32_t a, uint32_t b) {
      const auto key = std::minmax(a, b);
      auto [it, inserted] = midpoints.try_emplace(key, static_cast<uint32_t>(v.size()));
      if (inserted) v.push_back(Normalize(v[a] + v[b]));
      return it->second;
    };
    std::vector<std::array<uint32_t, 3>> next;
    next.reserve(f.size() * 4);
    for (const auto& t : f) {
      const uint32_t ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]),
                     ca = midpoint(t[2], t[0]);
      next.push_back({t[0], ab, ca});
      next.push_back({t[1], bc, ab});
      next.push_back({t[2], ca, bc});
      next.push_back({ab, bc, ca});
    }
    f = std::move(next);
  }
  TriMesh mesh;
  mesh.positions.reserve(v.size());
  mesh.normals.reserve(v.size());
  for (const Vec3& d : v) {
    mesh.positions.push_back(centre + d * radius);
    mesh.normals.push_back(inward ? -d : d);
  }
  if (inward)
    for (auto& t : f) std::swap(t[1], t[2]);
  mesh.triangles = std::move(f);
  return mesh;
}

TriMesh MakeDodecahedron(Vec3 centre, float radius) {
  // Vertices (+-1, +-1, +-1), (0, +-1/phi, +-phi), (+-1/phi, +-phi, 0), (+-phi, 0, +-1/phi);
  // face normals point to the vertices of the dual icosahedron (+-1, 0, +-phi) and cyclic.
  const float phi = (1 + std::sqrt(5.0f)) / 2, iphi = 1 / phi;
  std::vector<Vec3> v;
  for (int i = 0; i < 8; ++i)
    v.push_back({(i & 1) ? 1.0f : -1.0f, (i & 2) ? 1.0f : -1.0f, (i & 4) ? 1.0f : -1.0f});
  for (int i = 0; i < 4; ++i) {
    const float a = (i & 1) ? iphi : -iphi, b = (i & 2) ? phi : -phi;
    v.push_back({0, a, b});
    v.push_back({a, b, 0});
    v.push_back({b, 0, a});
  }
  const float scale = radius / std::sqrt(3.0f);
  TriMesh mesh;
  for (int i = 0; i < 4; ++i) {
    const float a = (i & 1) ? 1.0f : -1.0f, b = (i & 2) ? phi : -phi;
    for (const Vec3 n : {Vec3{a, 0, b}, Vec3{b, a, 0}, Vec3{0, b, a}}) {
      const Vec3 axis = Normalize(n);
      float best = -kInfinity;
      for (const Vec3& p : v) best = std::max(best, Dot(p, axis));
      std::vector<Vec3> face;
      for (const Vec3& p : v)
        if (Dot(p, axis) > best - 1e-4f) face.push_back(p);
      // Order the 5 vertices around the axis, then fan from the first.
      const Frame frame = Frame::FromZ(axis);
      std::sort(face.begin(), face.end(), [&](Vec3 p, Vec3 q) {
        return std::atan2(Dot(p, frame.y), Dot(p, frame.x)) <
               std::atan2(Dot(q, frame.y), Dot(q, frame.x));
      });
      for (size_t k = 1; k + 1 < face.size(); ++k)
        mesh.AddFlatTriangle(centre + face[0] * scale, centre + face[k] * scale,
                             centre + face[k + 1] * scale, axis);
    }
  }
  return mesh;
}

namespace {
/// Appends a strip of (count + 1) x 2 vertices as quads with area-weighted smooth normals;
/// each quad's winding faces `outward(i)`.
template <typename Row, typename Outward>
void AddSmoothStrip(TriMesh& mesh, int count, Row row, Outward outward) {
  const auto base = static_cast<uint32_t>(mesh.positions.size());
  for (int i = 0; i <= count; ++i) {
    const auto [a, b] = row(i);
    mesh.positions.push_back(a);
    mesh.positions.push_back(b);
    mesh.normals.push_back(Vec3{});
    mesh.normals.push_back(Vec3{});
  }
  for (int i = 0; i < count; ++i) {
    uint32_t q[4] = {base + 2 * i, base + 2 * i + 1, base + 2 * i + 3, base + 2 * i + 2};
    const Vec3* p = mesh.positions.data();
    const Vec3 n = Cross(p[q[2]] - p[q[0]], p[q[3]] - p[q[1]]);
    if (Dot(n, outward(i)) < 0) std::swap(q[1], q[3]);
    for (const auto& t : {std::array<uint32_t, 3>{q[0], q[1], q[2]}, {q[0], q[2], q[3]}}) {
      const Vec3 tn = Cross(p[t[1]] - p[t[0]], p[t[2]] - p[t[0]]);  // area-weighted
      for (uint32_t k : t) mesh.normals[k] += tn;
      mesh.triangles.push_back(t);
    }
  }
  for (size_t k = base; k < mesh.normals.size(); ++k) mesh.normals[k] = Normalize(mesh.normals[k]);
}
}  // namespace

TriMesh MakeSpiral(const SpiralOptions& o) {
  const int n = std::max(1, static_cast<int>(std::lround(o.turns * o.segmentsPerTurn)));
  const float r0 = std::min(o.innerRadius, o.outerRadius),
              r1 = std::max(o.innerRadius, o.outerRadius);
  auto angle = [&](int i) { return 2 * kPi * o.turns * static_cast<float>(i) / n; };
  auto at = [&](int i, float r, bool top) {
    const float a = angle(i);
    const float y = o.height * static_cast<float>(i) / n + (top ? o.thickness : 0.0f);
    return o.centre + Vec3{r * std::cos(a), y, r * std::sin(a)};
  };
  auto radial = [&](int i) {
    const float a = angle(i) + kPi * o.turns / n;  // the middle of segment i
    return Vec3{std::cos(a), 0, std::sin(a)};
  };
  TriMesh mesh;
  AddSmoothStrip(
      mesh, n,
      [&](int i) {
        return std::pair{at(i, r0, true), at(i, r1, true)};
      },
      [](int) {
        return Vec3{0, 1, 0};
      });
  AddSmoothStrip(
      mesh, n,
      [&](int i) {
        return std::pair{at(i, r0, false), at(i, r1, false)};
      },
      [](int) {
        return Vec3{0, -1, 0};
      });
  AddSmoothStrip(
      mesh, n,
      [&](int i) {
        return std::pair{at(i, r1, false), at(i, r1, true)};
      },
      radial);
  AddSmoothStrip(
      mesh, n,
      [&](int i) {
        return std::pair{at(i, r0, false), at(i, r0, true)};
      },
      [&](int i) { return -radial(i); });
  // End caps face backwards along the helix at the start, forwards at the end.
  const Vec3 t0 = at(0, r1, false) - at(1, r1, false);
  const Vec3 t1 = at(n, r1, false) - at(n - 1, r1, false);
  mesh.AddFlatQuad(at(0, r0, false), at(0, r1, false), at(0, r1, true), at(0, r0, true), t0);
  mesh.AddFlatQuad(at(n, r0, false), at(n, r1, false), at(n, r1, true), at(n, r0, true), t1);
  return mesh;
}

}  // namespace lcgi
