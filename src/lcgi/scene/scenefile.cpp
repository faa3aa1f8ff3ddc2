#include "lcgi/scene/scenefile.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "lcgi/scene/builtinscenes.h"
#include "lcgi/scene/meshes.h"
#include "lcgi/scene/shapes.h"
#include "lcgi/scene/transform.h"
#include "lcgi/util/error.h"
#include "lcgi/util/files.h"

#ifndef LCGI_DEFAULT_MESH_DIR
#define LCGI_DEFAULT_MESH_DIR "../shared/meshes"
#endif

namespace lcgi {

namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

constexpr int kMaxExtendsDepth = 8;
constexpr std::string_view kMeshDirPrefix = "$MESH_DIR/";

}  // namespace

size_t EditDistance(std::string_view a, std::string_view b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      const bool same = std::tolower(static_cast<unsigned char>(a[i - 1])) ==
                        std::tolower(static_cast<unsigned char>(b[j - 1]));
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (same ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

namespace {

std::string Join(const std::string& field, std::string_view key) {
  return field.empty() ? std::string(key) : field + "." + std::string(key);
}

std::string Index(const std::string& field, size_t i) {
  return field + "[" + std::to_string(i) + "]";
}

std::string TypeName(const Json& j) {
  if (j.is_number()) return "a number";
  if (j.is_string()) return "a string";
  if (j.is_boolean()) return "a boolean";
  if (j.is_array()) return "a list";
  if (j.is_object()) return "an object";
  return "null";
}

std::string ListNames(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

/// Value readers that throw Error "file: field: what is wrong".
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[nodiscard]] const std::string& File() const { return file_; }

  [[noreturn]] void Fail(const std::string& field, const std::string& what) const {
    throw Error(file_ + ": " + (field.empty() ? std::string() : field + ": ") + what);
  }

  /// Checks `j` is an object whose keys are all in `allowed`; suggests the closest for others.
  void Keys(const Json& j, const std::string& field, std::vector<std::string> allowed) const {
    if (!j.is_object())
      Fail(field.empty() ? "(top level)" : field, "expected an object {...}, got " + TypeName(j));
    for (const auto& item : j.items()) {
      const std::string& key = item.key();
      if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
      std::string best;
      size_t bestDistance = std::string::npos;
      for (const std::string& a : allowed) {
        if (key.size() > 2 * a.size() + 8) continue;  // no near miss (a 10 MB key took 16 s)
        const size_t d = EditDistance(key, a);
        if (d < bestDistance) bestDistance = d, best = a;
      }
      std::string what = "unknown key '" + Shown(key) + "'";
      if (!best.empty() && bestDistance <= std::max<size_t>(2, best.size() / 3))
        what += " (did you mean '" + best + "'?)";
      else
        what += " (valid keys: " + ListNames(allowed) + ")";
      Fail(Join(field, Shown(key)), what);
    }
  }

  /// `obj[key]` or nullptr.
  [[nodiscard]] static const Json* Find(const Json& obj, const char* key) {
    const auto it = obj.find(key);
    return it == obj.end() ? nullptr : &*it;
  }

  [[nodiscard]] const Json& Require(const Json& obj, const std::string& field,
                                    const char* key) const {
    const Json* v = Find(obj, key);
    if (!v) Fail(Join(field, key), "missing (required)");
    return *v;
  }

  [[nodiscard]] float Number(const Json& j, const std::string& field) const {
    if (!j.is_number()) Fail(field, "expected a number, got " + TypeName(j));
    const double v = j.get<double>();
    if (!std::isfinite(v) || std::abs(v) > 3.0e38) Fail(field, "the number is not finite");
    return static_cast<float>(v);
  }

  /// A number in [lo, hi].
  [[nodiscard]] float Number(const Json& j, const std::string& field, float lo, float hi,
                             const char* range) const {
    const float v = Number(j, field);
    if (!(v >= lo && v <= hi)) Fail(field, "must be " + std::string(range) + ", got " + Str(v));
    return v;
  }

  [[nodiscard]] int Integer(const Json& j, const std::string& field, int lo, int hi) const {
    if (!j.is_number_integer())
      Fail(field, "expected a whole number, got " + (j.is_number() ? j.dump() : TypeName(j)));
    const auto v = j.get<long long>();
    if (v < lo || v > hi)
      Fail(field, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
                      std::to_string(v));
    return static_cast<int>(v);
  }

  [[nodiscard]] bool Bool(const Json& j, const std::string& field) const {
    if (!j.is_boolean()) Fail(field, "expected true or false, got " + TypeName(j));
    return j.get<bool>();
  }

  [[nodiscard]] std::string String(const Json& j, const std::string& field) const {
    if (!j.is_string()) Fail(field, "expected a string, got " + TypeName(j));
    return j.get<std::string>();
  }

  [[nodiscard]] const Json& Array(const Json& j, const std::string& field) const {
    if (!j.is_array()) Fail(field, "expected a list [...], got " + TypeName(j));
    return j;
  }

  /// [x, y, z].
  [[nodiscard]] Vec3 Vector(const Json& j, const std::string& field) const {
    if (!j.is_array()) Fail(field, "expected a list of 3 numbers [x, y, z], got " + TypeName(j));
    if (j.size() != 3) Fail(field, "expected 3 numbers [x, y, z], got " + std::to_string(j.size()));
    return {Number(j[0], Index(field, 0)), Number(j[1], Index(field, 1)),
            Number(j[2], Index(field, 2))};
  }

  /// A non-zero [x, y, z], normalised.
  [[nodiscard]] Vec3 Direction(const Json& j, const std::string& field) const {
    const Vec3 d = Vector(j, field);
    if (!(LengthSquared(d) > 1e-20f)) Fail(field, "the direction must not be zero");
    return Normalize(d);
  }

  /// [r, g, b] or one number for grey; each in [0, 1] when `unit`, else >= 0.
  [[nodiscard]] Rgb Colour(const Json& j, const std::string& field, bool unit) const {
    Rgb c;
    if (j.is_number()) {
      c = Rgb(Number(j, field));
    } else {
      if (!j.is_array()) Fail(field, "expected [r, g, b] or one number, got " + TypeName(j));
      if (j.size() != 3)
        Fail(field, "expected 3 numbers [r, g, b], got " + std::to_string(j.size()));
      c = Rgb{Number(j[0], Index(field, 0)), Number(j[1], Index(field, 1)),
              Number(j[2], Index(field, 2))};
    }
    for (int k = 0; k < 3; ++k) {
      if (c[k] < 0) Fail(field, "must not be negative, got " + Str(c[k]));
      if (unit && c[k] > 1) Fail(field, "must be in [0, 1], got " + Str(c[k]));
    }
    return c;
  }

  static std::string Str(float v) {
    std::ostringstream s;
    s << v;
    return s.str();
  }

 private:
  std::string file_;
};

/// Builds one Scene from one JSON document.
class SceneBuilder {
 public:
  SceneBuilder(const Reader& reader, std::string baseDir, const SceneLoadOptions& options,
               int depth)
      : r_(reader), baseDir_(std::move(baseDir)), options_(options), depth_(depth) {}

  Scene Build(const Json& root) {
    r_.Keys(root, "",
            {"description", "extends", "transform", "camera", "materials", "meshes", "shapes",
             "lights", "animation"});
    if (const Json* d = Reader::Find(root, "description")) (void)r_.String(*d, "description");
    if (const Json* e = Reader::Find(root, "extends")) scene_ = LoadBase(*e);
    scene_.name = r_.File();
    if (const Json* m = Reader::Find(root, "materials")) ReadPalette(*m);
    if (const Json* c = Reader::Find(root, "camera")) ReadCamera(*c);
    if (const Json* m = Reader::Find(root, "meshes")) {
      const Json& list = r_.Array(*m, "meshes");
      for (size_t i = 0; i < list.size(); ++i) ReadMesh(list[i], Index("meshes", i));
    }
    if (const Json* s = Reader::Find(root, "shapes")) {
      const Json& list = r_.Array(*s, "shapes");
      for (size_t i = 0; i < list.size(); ++i) ReadShape(list[i], Index("shapes", i));
    }
    if (const Json* l = Reader::Find(root, "lights")) {
      const Json& list = r_.Array(*l, "lights");
      for (size_t i = 0; i < list.size(); ++i) ReadLight(list[i], Index("lights", i));
    }
    if (const Json* a = Reader::Find(root, "animation")) ReadAnimation(*a);
    if (const Json* t = Reader::Find(root, "transform"))
      TransformScene(ReadTransform(*t, "transform"));
    if (scene_.triangles.empty()) r_.Fail("", "the scene has no geometry (no meshes or shapes)");
    if (scene_.normals.size() != scene_.positions.size()) scene_.normals.clear();
    scene_.Validate();
    return std::move(scene_);
  }

 private:
  Scene LoadBase(const Json& j) {
    const std::string base = r_.String(j, "extends");
    if (depth_ >= kMaxExtendsDepth)
      r_.Fail("extends", "scenes extend each other more than " + std::to_string(kMaxExtendsDepth) +
                             " deep (a cycle?)");
    if (FindBuiltinScene(base)) return LoadBuiltinScene(base, options_, depth_ + 1);
    fs::path p(base);
    if (p.is_relative() && !baseDir_.empty()) p = fs::path(baseDir_) / p;
    std::error_code ec;
    if (!fs::exists(p, ec))
      r_.Fail("extends", "'" + base + "' is neither a built-in scene nor a file (looked for " +
                             p.string() + ")");
    try {
      RequireRegularFile(p.string(), "scene file");  // a FIFO or a device would never end
    } catch (const Error& e) {
      r_.Fail("extends", e.what());
    }
    return LoadSceneFile(p.string(), options_, depth_ + 1);
  }

  Material ReadMaterial(const Json& j, const std::string& field, const std::string& name) {
    r_.Keys(j, field, {"albedo", "specular", "shininess", "emission"});
    Material m;
    m.name = name;
    if (const Json* v = Reader::Find(j, "albedo"))
      m.albedo = r_.Colour(*v, Join(field, "albedo"), true);
    if (const Json* v = Reader::Find(j, "specular"))
      m.specular = r_.Colour(*v, Join(field, "specular"), true);
    if (const Json* v = Reader::Find(j, "shininess"))
      m.shininess = r_.Number(*v, Join(field, "shininess"), 0, 1e6f, "in [0, 1e6]");
    if (const Json* v = Reader::Find(j, "emission"))
      m.emission = r_.Colour(*v, Join(field, "emission"), false);
    return m;
  }

  void ReadPalette(const Json& j) {
    if (!j.is_object())
      r_.Fail("materials", "expected an object {\"name\": {...}}, got " + TypeName(j));
    for (const auto& item : j.items())
      palette_[item.key()] = ReadMaterial(item.value(), Join("materials", item.key()), item.key());
  }

  uint32_t AddMaterial(Material m) {
    scene_.materials.push_back(std::move(m));
    return static_cast<uint32_t>(scene_.materials.size() - 1);
  }

  /// A material reference: a palette name or an inline material object.
  uint32_t ReadMaterialRef(const Json& j, const std::string& field) {
    if (j.is_string()) {
      const std::string name = j.get<std::string>();
      if (auto it = paletteIndex_.find(name); it != paletteIndex_.end()) return it->second;
      if (auto it = palette_.find(name); it != palette_.end())
        return paletteIndex_[name] = AddMaterial(it->second);
      for (size_t i = 0; i < scene_.materials.size(); ++i)  // from the extended scene
        if (scene_.materials[i].name == name) return paletteIndex_[name] = static_cast<uint32_t>(i);
      std::vector<std::string> names;
      for (const auto& [n, m] : palette_) names.push_back(n);
      r_.Fail(field, "unknown material '" + name + "' (the palette \"materials\" has: " +
                         (names.empty() ? std::string("nothing") : ListNames(names)) + ")");
    }
    if (!j.is_object())
      r_.Fail(field, "expected a material name or a material object {...}, got " + TypeName(j));
    return AddMaterial(ReadMaterial(j, field, field));
  }

  uint32_t DefaultMaterial() {
    if (auto it = palette_.find("default"); it != palette_.end())
      return ReadMaterialRef(Json("default"), "materials.default");
    if (!defaultMaterial_) {
      Material m;
      m.name = "default";
      defaultMaterial_ = AddMaterial(m);
    }
    return *defaultMaterial_;
  }

  uint32_t ObjectMaterial(const Json& j, const std::string& field) {
    const Json* m = Reader::Find(j, "material");
    return m ? ReadMaterialRef(*m, Join(field, "material")) : DefaultMaterial();
  }

  Transform ReadTransform(const Json& j, const std::string& field) {
    r_.Keys(j, field, {"translate", "rotate_deg", "scale"});
    Transform t;
    if (const Json* v = Reader::Find(j, "translate"))
      t.translation = r_.Vector(*v, Join(field, "translate"));
    if (const Json* v = Reader::Find(j, "rotate_deg"))
      t.rotation = Mat3::EulerXyzDeg(r_.Vector(*v, Join(field, "rotate_deg")));
    if (const Json* v = Reader::Find(j, "scale")) {
      const std::string f = Join(field, "scale");
      t.scale = v->is_number() ? Vec3(r_.Number(*v, f)) : r_.Vector(*v, f);
      if (t.scale.x == 0 || t.scale.y == 0 || t.scale.z == 0) r_.Fail(f, "a scale must not be 0");
    }
    return t;
  }

  Transform ObjectTransform(const Json& j, const std::string& field) {
    const Json* t = Reader::Find(j, "transform");
    return t ? ReadTransform(*t, Join(field, "transform")) : Transform{};
  }

  /// Appends `mesh` (already transformed); slot s of the mesh gets material slotMaterial[s].
  void Append(const TriMesh& mesh, const std::vector<uint32_t>& slotMaterial) {
    const auto base = static_cast<uint32_t>(scene_.positions.size());
    if (scene_.normals.size() != scene_.positions.size()) scene_.normals.resize(base);
    scene_.positions.insert(scene_.positions.end(), mesh.positions.begin(), mesh.positions.end());
    scene_.normals.insert(scene_.normals.end(), mesh.normals.begin(), mesh.normals.end());
    scene_.normals.resize(scene_.positions.size());
    // Texture coordinates once any mesh has them (0 for the vertices of those without).
    if (!mesh.uvs.empty() || !scene_.uvs.empty()) {
      scene_.uvs.resize(base);
      scene_.uvs.insert(scene_.uvs.end(), mesh.uvs.begin(), mesh.uvs.end());
      scene_.uvs.resize(scene_.positions.size());
    }
    for (size_t i = 0; i < mesh.triangles.size(); ++i) {
      Triangle t;
      for (int k = 0; k < 3; ++k) t.v[k] = base + mesh.triangles[i][k];
      const uint32_t slot = mesh.slots.empty() ? 0 : mesh.slots[i];
      t.material = slotMaterial[std::min<size_t>(slot, slotMaterial.size() - 1)];
      scene_.triangles.push_back(t);
    }
  }

  std::string ResolveMeshPath(const std::string& file, const std::string& field, bool& inMeshDir) {
    inMeshDir = file.rfind(kMeshDirPrefix, 0) == 0;
    if (inMeshDir) {
      std::string source;
      const std::string dir = MeshFolder(options_, &source);
      const std::string rest = file.substr(kMeshDirPrefix.size());
      const fs::path p = fs::path(dir) / rest;
      std::error_code ec;
      if (!fs::exists(p, ec))
        r_.Fail(field, "mesh '" + rest + "' not found in the mesh folder " + dir + " (" + source +
                           "); pass --mesh-dir DIR or set LCGI_MESH_DIR to the folder holding " +
                           rest);
      return p.string();
    }
    fs::path p(file);
    if (p.is_relative() && !baseDir_.empty()) p = fs::path(baseDir_) / p;
    return p.string();
  }

  void ReadMesh(const Json& j, const std::string& field) {
    r_.Keys(j, field, {"file", "transform", "material", "smoothing_angle_deg"});
    const std::string fileField = Join(field, "file");
    const std::string file = r_.String(r_.Require(j, field, "file"), fileField);
    MeshLoadOptions meshOptions;
    // A mesh given its material does not use the file's: their textures are not read (a way
    // past a model whose texture files are missing).
    meshOptions.textures = Reader::Find(j, "material") == nullptr;
    if (const Json* a = Reader::Find(j, "smoothing_angle_deg"))
      meshOptions.smoothingAngleDeg =
          r_.Number(*a, Join(field, "smoothing_angle_deg"), 0, 180, "in [0, 180]");
    bool inMeshDir = false;
    const std::string path = ResolveMeshPath(file, fileField, inMeshDir);
    MeshFile mesh;
    try {
      mesh = LoadMeshFile(path, meshOptions);
    } catch (const Error& e) {
      r_.Fail(fileField, e.what());
    }
    const Transform t = ObjectTransform(j, field);
    mesh.mesh.ApplyTransform(t);
    std::vector<uint32_t> slotMaterial;
    if (const Json* m = Reader::Find(j, "material")) {
      slotMaterial.push_back(ReadMaterialRef(*m, Join(field, "material")));
    } else {
      const std::string stem = fs::path(file).filename().string();
      for (size_t i = 0; i < mesh.materials.size(); ++i) {
        if (mesh.isDefault[i]) {
          slotMaterial.push_back(DefaultMaterial());
        } else {
          Material m = mesh.materials[i];
          m.name = stem + ":" + m.name;
          slotMaterial.push_back(AddMaterial(std::move(m)));
        }
      }
    }
    Append(mesh.mesh, slotMaterial);
  }

  Vec3 Centre(const Json& j, const std::string& field) {
    const Json* c = Reader::Find(j, "centre");
    return c ? r_.Vector(*c, Join(field, "centre")) : Vec3{0, 0, 0};
  }

  float Positive(const Json& j, const std::string& field, const char* key, float fallback) {
    const Json* v = Reader::Find(j, key);
    if (!v) return fallback;
    const float x = r_.Number(*v, Join(field, key));
    if (!(x > 0)) r_.Fail(Join(field, key), "must be positive, got " + Reader::Str(x));
    return x;
  }

  void ReadShape(const Json& j, const std::string& field) {
    if (!j.is_object())
      r_.Fail(field, "expected a shape object {\"type\": ...}, got " + TypeName(j));
    const std::string type = r_.String(r_.Require(j, field, "type"), Join(field, "type"));
    const std::vector<std::string> common = {"type", "transform", "material"};
    auto keys = [&](std::vector<std::string> more) {
      more.insert(more.end(), common.begin(), common.end());
      r_.Keys(j, field, more);
    };
    TriMesh mesh;
    if (type == "box") {
      keys({"min", "max", "centre", "size", "rotate_deg", "inward", "omit"});
      const Json *lo = Reader::Find(j, "min"), *hi = Reader::Find(j, "max");
      const Json *c = Reader::Find(j, "centre"), *s = Reader::Find(j, "size");
      Vec3 lower, upper;
      if (lo || hi) {
        if (c || s) r_.Fail(field, "give either min/max or centre/size, not both");
        if (!lo || !hi) r_.Fail(Join(field, lo ? "max" : "min"), "missing (min needs max)");
        lower = r_.Vector(*lo, Join(field, "min"));
        upper = r_.Vector(*hi, Join(field, "max"));
        for (int k = 0; k < 3; ++k)
          if (!(upper[k] > lower[k])) r_.Fail(Join(field, "max"), "must exceed min in x, y and z");
      } else {
        if (!s) r_.Fail(Join(field, "size"), "missing (a box needs min/max or centre/size)");
        const Vec3 size = r_.Vector(*s, Join(field, "size"));
        if (!(MinComponent(size) > 0))
          r_.Fail(Join(field, "size"), "must be positive in x, y and z");
        const Vec3 centre = c ? r_.Vector(*c, Join(field, "centre")) : Vec3{0, 0, 0};
        lower = centre - size * 0.5f;
        upper = centre + size * 0.5f;
      }
      uint8_t omit = 0;
      if (const Json* o = Reader::Find(j, "omit")) {
        const std::string f = Join(field, "omit");
        const Json& list = r_.Array(*o, f);
        const char* names[6] = {"-x", "+x", "-y", "+y", "-z", "+z"};
        for (size_t i = 0; i < list.size(); ++i) {
          const std::string face = r_.String(list[i], Index(f, i));
          const auto* it = std::find(std::begin(names), std::end(names), face);
          if (it == std::end(names))
            r_.Fail(Index(f, i), "unknown face '" + face + "' (faces: -x, +x, -y, +y, -z, +z)");
          omit |= static_cast<uint8_t>(1u << (it - std::begin(names)));
        }
      }
      const bool inward = Reader::Find(j, "inward") && r_.Bool(j["inward"], Join(field, "inward"));
      mesh = MakeBox(lower, upper, inward, omit);
      if (const Json* rot = Reader::Find(j, "rotate_deg")) {
        // Rotation about the box's own centre, before the transform.
        const Vec3 centre = (lower + upper) * 0.5f;
        Transform toOrigin, back;
        toOrigin.translation = -centre;
        back.rotation = Mat3::EulerXyzDeg(r_.Vector(*rot, Join(field, "rotate_deg")));
        back.translation = centre;
        mesh.ApplyTransform(toOrigin);
        mesh.ApplyTransform(back);
      }
    } else if (type == "quad") {
      keys({"corners"});
      const std::string f = Join(field, "corners");
      const Json& list = r_.Array(r_.Require(j, field, "corners"), f);
      if (list.size() != 4)
        r_.Fail(f, "expected 4 corners [[x, y, z], ...], got " + std::to_string(list.size()));
      std::array<Vec3, 4> corners;
      for (size_t i = 0; i < 4; ++i) corners[i] = r_.Vector(list[i], Index(f, i));
      if (!(LengthSquared(Cross(corners[2] - corners[0], corners[3] - corners[1])) > 0))
        r_.Fail(f, "the quad has no area");
      mesh = MakeQuad(corners);
    } else if (type == "sphere") {
      keys({"centre", "radius", "subdivisions", "inward"});
      const Json* sub = Reader::Find(j, "subdivisions");
      const int level = sub ? r_.Integer(*sub, Join(field, "subdivisions"), 0, 8) : 4;
      const bool inward = Reader::Find(j, "inward") && r_.Bool(j["inward"], Join(field, "inward"));
      mesh = MakeSphere(Centre(j, field), Positive(j, field, "radius", 1), level, inward);
    } else if (type == "dodecahedron") {
      keys({"centre", "radius"});
      mesh = MakeDodecahedron(Centre(j, field), Positive(j, field, "radius", 1));
    } else if (type == "spiral") {
      keys({"centre", "inner_radius", "outer_radius", "height", "turns", "thickness",
            "segments_per_turn"});
      SpiralOptions o;
      o.centre = Centre(j, field);
      o.innerRadius = Positive(j, field, "inner_radius", o.innerRadius);
      o.outerRadius = Positive(j, field, "outer_radius", o.outerRadius);
      if (!(o.outerRadius > o.innerRadius))
        r_.Fail(Join(field, "outer_radius"), "must exceed inner_radius");
      o.height = Positive(j, field, "height", o.height);
      o.turns = Positive(j, field, "turns", o.turns);
      o.thickness = Positive(j, field, "thickness", o.thickness);
      if (const Json* s = Reader::Find(j, "segments_per_turn"))
        o.segmentsPerTurn = r_.Integer(*s, Join(field, "segments_per_turn"), 3, 100000);
      if (!(o.turns * static_cast<float>(o.segmentsPerTurn) <= 1e7f))
        r_.Fail(Join(field, "turns"), "turns x segments_per_turn must not exceed 10 million");
      mesh = MakeSpiral(o);
    } else {
      r_.Fail(Join(field, "type"),
              "unknown shape '" + type + "' (shapes: box, quad, sphere, dodecahedron, spiral)");
    }
    mesh.ApplyTransform(ObjectTransform(j, field));
    Append(mesh, {ObjectMaterial(j, field)});
  }

  void ReadLight(const Json& j, const std::string& field) {
    if (!j.is_object())
      r_.Fail(field, "expected a light object {\"type\": ...}, got " + TypeName(j));
    const std::string type = r_.String(r_.Require(j, field, "type"), Join(field, "type"));
    Light l;
    if (type == "point") {
      r_.Keys(j, field, {"type", "position", "intensity", "direction"});
      l.type = LightType::kPoint;
    } else if (type == "spot") {
      r_.Keys(j, field, {"type", "position", "intensity", "direction", "cutoff_deg"});
      l.type = LightType::kSpot;
      (void)r_.Require(j, field, "direction");
    } else {
      r_.Fail(Join(field, "type"), "unknown light type '" + type + "' (types: point, spot)");
    }
    l.position = r_.Vector(r_.Require(j, field, "position"), Join(field, "position"));
    l.intensity = r_.Colour(r_.Require(j, field, "intensity"), Join(field, "intensity"), false);
    if (const Json* d = Reader::Find(j, "direction"))
      l.direction = r_.Direction(*d, Join(field, "direction"));
    if (const Json* c = Reader::Find(j, "cutoff_deg")) {
      const float deg = r_.Number(*c, Join(field, "cutoff_deg"), 0, 90, "in (0, 90]");
      if (!(deg > 0)) r_.Fail(Join(field, "cutoff_deg"), "must be in (0, 90], got 0");
      l.cosCutoff = deg >= 90 ? -1.0f : std::cos(deg * kPi / 180);
    }
    scene_.lights.push_back(l);
  }

  void ReadAnimation(const Json& j) {
    const std::string field = "animation";
    r_.Keys(j, field, {"light", "from", "to", "period", "turn_axis", "turn_period", "direction"});
    LightAnimation& a = scene_.animation;
    a.enabled = true;
    if (scene_.lights.empty()) r_.Fail(field, "there is no light to animate");
    const int last = static_cast<int>(scene_.lights.size()) - 1;
    a.light = 0;
    if (const Json* v = Reader::Find(j, "light"))
      a.light = r_.Integer(*v, Join(field, "light"), 0, last);
    const Light& l = scene_.lights[a.light];
    a.from = Reader::Find(j, "from") ? r_.Vector(j["from"], Join(field, "from")) : l.position;
    a.to = Reader::Find(j, "to") ? r_.Vector(j["to"], Join(field, "to")) : l.position;
    a.period = Positive(j, field, "period", a.period);
    a.turnAxis = Reader::Find(j, "turn_axis")
                     ? r_.Direction(j["turn_axis"], Join(field, "turn_axis"))
                     : Vec3{0, 1, 0};
    a.turnPeriod = 0;
    if (const Json* v = Reader::Find(j, "turn_period"))
      a.turnPeriod = r_.Number(*v, Join(field, "turn_period"));
    a.baseDirection = Reader::Find(j, "direction")
                          ? r_.Direction(j["direction"], Join(field, "direction"))
                          : l.direction;
  }

  void ReadCamera(const Json& j) {
    const std::string field = "camera";
    r_.Keys(j, field, {"position", "target", "up", "fov_y_deg"});
    Camera& c = scene_.camera;
    if (const Json* v = Reader::Find(j, "position"))
      c.position = r_.Vector(*v, Join(field, "position"));
    if (const Json* v = Reader::Find(j, "target")) c.target = r_.Vector(*v, Join(field, "target"));
    if (const Json* v = Reader::Find(j, "up")) c.up = r_.Direction(*v, Join(field, "up"));
    if (const Json* v = Reader::Find(j, "fov_y_deg"))
      c.fovYDeg = r_.Number(*v, Join(field, "fov_y_deg"), 1, 179, "in [1, 179] degrees");
    const Vec3 view = c.target - c.position;
    if (!(LengthSquared(view) > 0)) r_.Fail(Join(field, "target"), "equals the camera position");
    if (!(LengthSquared(Cross(Normalize(view), c.up)) > 1e-8f))
      r_.Fail(Join(field, "up"), "is parallel to the viewing direction");
  }

  /// The top-level transform: geometry, lights, camera and animation move together.
  void TransformScene(const Transform& t) {
    for (Vec3& p : scene_.positions) p = t.Point(p);
    for (Vec3& n : scene_.normals) n = t.Normal(n);
    if (t.Mirrors())
      for (Triangle& tri : scene_.triangles) std::swap(tri.v[1], tri.v[2]);
    for (Light& l : scene_.lights) {
      l.position = t.Point(l.position);
      l.direction = Normalize(t.Vector(l.direction));
    }
    Camera& c = scene_.camera;
    c.position = t.Point(c.position);
    c.target = t.Point(c.target);
    c.up = Normalize(t.Vector(c.up));
    LightAnimation& a = scene_.animation;
    a.from = t.Point(a.from);
    a.to = t.Point(a.to);
    a.turnAxis = Normalize(t.Vector(a.turnAxis));
    a.baseDirection = Normalize(t.Vector(a.baseDirection));
  }

  const Reader& r_;
  std::string baseDir_;
  const SceneLoadOptions& options_;
  int depth_;
  Scene scene_;
  std::map<std::string, Material> palette_;
  std::map<std::string, uint32_t> paletteIndex_;
  std::optional<uint32_t> defaultMaterial_;
};

}  // namespace

std::string MeshFolder(const SceneLoadOptions& options, std::string* source) {
  if (!options.meshDir.empty()) {
    if (source) *source = "from --mesh-dir";
    return options.meshDir;
  }
  if (const char* env = std::getenv("LCGI_MESH_DIR"); env && *env) {
    if (source) *source = "from LCGI_MESH_DIR";
    return env;
  }
  if (source) *source = "the default";
  return fs::path(LCGI_DEFAULT_MESH_DIR).lexically_normal().string();
}

Scene ParseSceneJson(std::string_view text, const std::string& label, const std::string& baseDir,
                     const SceneLoadOptions& options, int depth) {
  const Reader reader(label);
  Json root;
  try {
    root = Json::parse(text.begin(), text.end());
  } catch (const Json::exception& e) {  // parse_error, or out_of_range for a number like 1e999
    std::string what = e.what();
    if (const size_t k = what.find("] ");
        what.rfind("[json.exception", 0) == 0 && k != std::string::npos)
      what = what.substr(k + 2);
    for (char& c : what)
      if (c == '\n' || c == '\r') c = ' ';
    reader.Fail("", "malformed JSON: " + what);
  }
  SceneBuilder builder(reader, baseDir, options, depth);
  return builder.Build(root);
}

Scene LoadSceneFile(const std::string& path, const SceneLoadOptions& options, int depth) {
  RequireRegularFile(path, "scene file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open the scene file");
  std::ostringstream text;
  text << in.rdbuf();
  const std::string dir = fs::path(path).parent_path().string();
  return ParseSceneJson(text.str(), path, dir, options, depth);
}

Scene LoadBuiltinScene(const std::string& name, const SceneLoadOptions& options, int depth) {
  const BuiltinSceneText* s = FindBuiltinScene(name);
  if (!s) throw Error(name + ": no built-in scene of that name");
  return ParseSceneJson(s->json, "scenes/" + name + ".json", "", options, depth);
}

}  // namespace lcgi
