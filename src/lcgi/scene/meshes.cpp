#include "lcgi/scene/meshes.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <string>

#include "lcgi/scene/glbcheck.h"
#include "lcgi/scene/objcheck.h"
#include "lcgi/scene/plycheck.h"
#include "lcgi/util/error.h"
#include "lcgi/util/files.h"

namespace lcgi {

namespace {

/// Reads the colour `key` of material `m` into `out` if present; false if absent.
bool GetColour(const aiMaterial& m, const char* key, unsigned type, unsigned index, Rgb& out) {
  aiColor4D c;
  if (m.Get(key, type, index, c) != AI_SUCCESS) return false;
  out = Rgb{c.r, c.g, c.b};
  return true;
}

/// The file's textures by name ("*0" for the first embedded one), each decoded once.
using TextureCache = std::map<std::string, std::shared_ptr<const Texture>>;

/// The diffuse texture of material m (MTL map_Kd, glTF baseColorTexture), or none: an embedded
/// image, or a file beside the mesh file (a Windows path's backslashes read as slashes when the
/// file is not there as named). Throws Error naming the mesh file and the material.
std::shared_ptr<const Texture> DiffuseTexture(const aiScene& scene, const aiMaterial& m,
                                              const std::string& path, const std::string& where,
                                              TextureCache& cache) {
  aiString file;
  if (m.GetTexture(aiTextureType_DIFFUSE, 0, &file) != AI_SUCCESS &&
      m.GetTexture(aiTextureType_BASE_COLOR, 0, &file) != AI_SUCCESS)
    return nullptr;
  const std::string name = file.C_Str();
  if (name.empty()) return nullptr;
  if (const auto it = cache.find(name); it != cache.end()) return it->second;
  std::shared_ptr<const Texture> texture;
  try {
    if (const aiTexture* embedded = scene.GetEmbeddedTexture(name.c_str())) {
      const std::string label = path + " (embedded texture " + name + ")";
      if (!embedded->pcData) throw Error(label + ": the texture has no data");
      // An image file's bytes (glTF, GLB, FBX); raw texels (mHeight > 0) come only from formats
      // lcgi is not meant for.
      if (embedded->mHeight != 0) throw Error(label + ": raw embedded texels are not read");
      texture = DecodeTexture(
          {reinterpret_cast<const uint8_t*>(embedded->pcData), embedded->mWidth}, label);
    } else {
      namespace fs = std::filesystem;
      const fs::path folder = fs::path(path).parent_path();
      fs::path file = folder / name;
      if (!fs::exists(file) && name.find('\\') != std::string::npos) {
        std::string slashed = name;
        std::replace(slashed.begin(), slashed.end(), '\\', '/');
        if (fs::exists(folder / slashed)) file = folder / slashed;
      }
      texture = LoadTexture(file.string());
    }
  } catch (const Error& e) {
    throw Error(where + e.what());
  }
  uint64_t texels = 0;
  for (const auto& [key, t] : cache) texels += uint64_t(t->width) * t->height;
  if (texels + uint64_t(texture->width) * texture->height > kMaxFileTexels)
    throw Error(where + name + ": the file's textures hold more than " +
                std::to_string(kMaxFileTexels) + " texels together");
  cache.emplace(name, texture);
  return texture;
}

Material ConvertMaterial(const aiScene& scene, const aiMaterial& m, const std::string& path,
                         unsigned index, TextureCache* textures) {
  Material out;
  aiString name;
  out.name = m.Get(AI_MATKEY_NAME, name) == AI_SUCCESS && name.length > 0
                 ? std::string(name.C_Str())
                 : "material" + std::to_string(index);
  // Diffuse colour: MTL Kd; glTF's base colour factor where there is no diffuse colour.
  if (!GetColour(m, AI_MATKEY_COLOR_DIFFUSE, out.albedo))
    GetColour(m, AI_MATKEY_BASE_COLOR, out.albedo);
  GetColour(m, AI_MATKEY_COLOR_SPECULAR, out.specular);
  GetColour(m, AI_MATKEY_COLOR_EMISSIVE, out.emission);
  float shininess = 0;
  if (m.Get(AI_MATKEY_SHININESS, shininess) == AI_SUCCESS) out.shininess = shininess;
  const std::string where = path + ": material '" + out.name + "': ";
  for (int c = 0; c < 3; ++c) {
    if (!(out.albedo[c] >= 0 && out.albedo[c] <= 1))
      throw Error(where + "diffuse colour (Kd) must be in [0, 1], got " +
                  std::to_string(out.albedo[c]));
    if (!(out.specular[c] >= 0 && out.specular[c] <= 1))
      throw Error(where + "specular colour (Ks) must be in [0, 1], got " +
                  std::to_string(out.specular[c]));
    if (!(out.emission[c] >= 0) || !std::isfinite(out.emission[c]))
      throw Error(where + "emission (Ke) must be finite and non-negative");
  }
  if (!(out.shininess >= 0) || !std::isfinite(out.shininess))
    throw Error(where + "shininess (Ns) must be finite and non-negative");
  // Specular without an exponent means nothing; treat as no specular.
  if (out.shininess == 0) out.specular = Rgb{};
  if (textures) out.albedoTexture = DiffuseTexture(scene, m, path, where, *textures);
  return out;
}

void AppendNode(const aiScene& scene, const aiNode& node, const aiMatrix4x4& parent,
                const std::string& path, float smoothingAngleDeg, MeshFile& out) {
  const aiMatrix4x4 world = parent * node.mTransformation;
  aiMatrix3x3 normalMatrix(world);
  normalMatrix.Inverse().Transpose();
  const bool mirrors = aiMatrix3x3(world).Determinant() < 0;
  for (unsigned k = 0; k < node.mNumMeshes; ++k) {
    const aiMesh& mesh = *scene.mMeshes[node.mMeshes[k]];
    if (!(mesh.mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;  // points, lines
    const auto base = static_cast<uint32_t>(out.mesh.positions.size());
    const size_t firstTriangle = out.mesh.triangles.size();
    for (unsigned i = 0; i < mesh.mNumVertices; ++i) {
      const aiVector3D p = world * mesh.mVertices[i];
      const Vec3 v{p.x, p.y, p.z};
      if (!IsFinite(v) ||
          !IsFinite(Vec3{mesh.mVertices[i].x, mesh.mVertices[i].y, mesh.mVertices[i].z}))
        throw Error(path + ": a vertex of mesh '" + std::string(mesh.mName.C_Str()) +
                    "' is not a finite number (NaN or infinity)");
      out.mesh.positions.push_back(v);
      Vec3 n{0, 0, 0};
      if (mesh.mNormals) {
        const aiVector3D t = normalMatrix * mesh.mNormals[i];
        n = Normalize(Vec3{t.x, t.y, t.z});
        if (!IsFinite(n)) n = Vec3{0, 0, 0};  // the scene falls back to the face normal
      }
      out.mesh.normals.push_back(n);
    }
    // Texture coordinates (channel 0) once any mesh of the file has them.
    if (mesh.HasTextureCoords(0) || !out.mesh.uvs.empty()) {
      out.mesh.uvs.resize(base);
      for (unsigned i = 0; i < mesh.mNumVertices; ++i) {
        const aiVector3D c = mesh.HasTextureCoords(0) ? mesh.mTextureCoords[0][i] : aiVector3D();
        if (!std::isfinite(c.x) || !std::isfinite(c.y))
          throw Error(path + ": a texture coordinate of mesh '" + std::string(mesh.mName.C_Str()) +
                      "' is not a finite number (NaN or infinity)");
        out.mesh.uvs.push_back({c.x, c.y});
      }
    }
    for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
      const aiFace& face = mesh.mFaces[f];
      if (face.mNumIndices != 3) continue;
      std::array<uint32_t, 3> t = {base + face.mIndices[0], base + face.mIndices[1],
                                   base + face.mIndices[2]};
      if (mirrors) std::swap(t[1], t[2]);
      out.mesh.triangles.push_back(t);
      out.mesh.slots.push_back(mesh.mMaterialIndex);
    }
    if (!mesh.mNormals) out.mesh.GenerateSmoothNormals(firstTriangle, smoothingAngleDeg);
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c)
    AppendNode(scene, *node.mChildren[c], world, path, smoothingAngleDeg, out);
}

/// Throws unless every face of every mesh indexes vertices the mesh has.
void CheckFaceIndices(const aiScene& scene, const std::string& path) {
  for (unsigned m = 0; m < scene.mNumMeshes; ++m) {
    const aiMesh* mesh = scene.mMeshes ? scene.mMeshes[m] : nullptr;
    if (!mesh || (mesh->mNumVertices && !mesh->mVertices) || (mesh->mNumFaces && !mesh->mFaces))
      throw Error(path + ": cannot read the mesh file: mesh " + std::to_string(m) + " is broken");
    // assimp's triangulation aborts (ai_assert) on a mesh that claims polygons when none of its
    // faces has more than 3 corners, as its PLY reader leaves one whose face it dropped.
    bool polygon = false, notTriangle = false;
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      polygon |= mesh->mFaces[f].mNumIndices > 3;
      notTriangle |= mesh->mFaces[f].mNumIndices != 3;
    }
    const bool claimsPolygons = mesh->mPrimitiveTypes
                                    ? (mesh->mPrimitiveTypes & aiPrimitiveType_POLYGON) != 0
                                    : notTriangle;
    if (claimsPolygons && !polygon)
      throw Error(path + ": cannot read the mesh file: mesh " + std::to_string(m) +
                  (mesh->mNumFaces ? " has broken faces" : " has no faces"));
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices && !face.mIndices)
        throw Error(path + ": cannot read the mesh file: face " + std::to_string(f) + " is broken");
      for (unsigned k = 0; k < face.mNumIndices; ++k)
        if (face.mIndices[k] >= mesh->mNumVertices)
          throw Error(path + ": cannot read the mesh file: face " + std::to_string(f) +
                      " refers to vertex " + std::to_string(face.mIndices[k]) + " of " +
                      std::to_string(mesh->mNumVertices));
    }
  }
}

}  // namespace

MeshFile LoadMeshFile(const std::string& path, const MeshLoadOptions& options) {
  RequireRegularFile(path, "mesh file");
  // assimp's PLY reader runs off its buffer on a broken header or a short body, its MTL reader
  // on a texture before the first material (SIGSEGV), its GLB reader allocates what a chunk
  // header claims: GLB and PLY files, by name or by content, and the material libraries of
  // any other file that names one (assimp picks its OBJ reader by content too) are checked
  // first. Only a PLY file is read whole for it (of a GLB file, the chunk headers).
  {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(path + ": cannot open the mesh file");
    char head[8] = {};
    in.read(head, sizeof(head));
    const std::string_view start(head, static_cast<size_t>(in.gcount()));
    in.clear();
    in.seekg(0);
    if (LowerCaseExtension(path) == ".glb" || LooksLikeGlb(start)) {
      std::error_code size;
      CheckGlbStructure(in, std::filesystem::file_size(path, size), path);
    } else if (LowerCaseExtension(path) == ".ply" || LooksLikePly(start)) {
      const std::string bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
      CheckPlyStructure(bytes, path);
    } else if (const std::string libraries = MaterialLibraryLines(in); !libraries.empty()) {
      CheckObjMaterialLibraries(libraries, path);
    }
  }
  Assimp::Importer importer;
  // Keep every triangle (no degenerate or duplicate removal) so counts match the file.
  // Missing normals are generated here (TriMesh::GenerateSmoothNormals), not by assimp, whose
  // generator mishandles meshes that share vertices between faces (as its PLY reader makes).
  const unsigned flags =
      aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_SortByPType;
  const auto unreadable = [&importer, &path] {
    std::string why = importer.GetErrorString();
    while (!why.empty() && (why.back() == '\n' || why.back() == '\r')) why.pop_back();
    for (char& c : why)
      if (c == '\n' || c == '\r') c = ' ';
    return Error(path + ": cannot read the mesh file" + (why.empty() ? "" : ": " + why));
  };
  const auto incomplete = [](const aiScene* s) {
    return !s || !s->mRootNode || (s->mFlags & AI_SCENE_FLAGS_INCOMPLETE);
  };
  // Read, check every face index, then post-process: a reader can leave indices past the
  // vertices of a broken file (a truncated binary PLY), which the steps would follow (SIGSEGV).
  const aiScene* scene = importer.ReadFile(path, 0);
  if (incomplete(scene)) throw unreadable();
  CheckFaceIndices(*scene, path);
  scene = importer.ApplyPostProcessing(flags);
  if (incomplete(scene)) throw unreadable();
  MeshFile out;
  TextureCache textures;
  for (unsigned i = 0; i < scene->mNumMaterials; ++i) {
    const aiMaterial& m = *scene->mMaterials[i];
    aiString name;
    // assimp's stand-in where the file has no material: "DefaultMaterial" or no name (PLY).
    const bool placeholder = m.Get(AI_MATKEY_NAME, name) != AI_SUCCESS || name.length == 0 ||
                             std::string(name.C_Str()) == AI_DEFAULT_MATERIAL_NAME;
    out.materials.push_back(
        ConvertMaterial(*scene, m, path, i, options.textures ? &textures : nullptr));
    out.isDefault.push_back(placeholder);
  }
  AppendNode(*scene, *scene->mRootNode, aiMatrix4x4(), path, options.smoothingAngleDeg, out);
  if (out.mesh.triangles.empty()) throw Error(path + ": the mesh file holds no triangles");
  if (out.materials.empty()) {
    out.materials.push_back(Material{});
    out.isDefault.push_back(true);
  }
  return out;
}

}  // namespace lcgi
