// A catalogue of bad inputs to the `lcgi` command (LCGI_BINARY): scene JSON, mesh files, cache
// files and command lines. Each must be refused with exactly one line on stderr ("lcgi: ...")
// that names what is wrong (the file, the field or the option), a non-zero exit code (not a
// signal: no crash), nothing on stdout, and nothing overwritten: the -o output file exists
// beforehand with known bytes and must keep them, the input files must keep theirs, and no
// temporary file may be left behind.
#include <sys/stat.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "cli_harness.h"
#include "lcgi/precompute/cache.h"

namespace lcgi {
namespace {

namespace fs = std::filesystem;
using test::CliResult;
using test::Describe;
using test::ReadBytes;
using test::WriteBytes;

/// Bytes the -o output file holds before each run; they must still be there after it.
const std::string kKnownBytes = "KNOWN BYTES: must survive a refused command\n";

/// A valid cache file (a tiny pre-process of cornell), made once for the cache cases.
const std::string& ValidCache() {
  static const std::string bytes = [] {
    // One folder per process: ctest -j runs the cases as concurrent processes.
    const fs::path dir =
        fs::temp_directory_path() / ("lcgi_harden_catalogue_cache." + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    const CliResult r = test::RunCli(
        dir, {"precompute", "cornell", "--points", "60", "--vpls", "20", "-q", "-o", "c.lcgi"});
    EXPECT_TRUE(r.exited && r.code == 0) << r.err;
    std::string cache = ReadBytes(dir / "c.lcgi");
    fs::remove_all(dir);
    return cache;
  }();
  return bytes;
}

template <class T>
void Poke(std::string& bytes, size_t at, T value) {
  if (at + sizeof(T) <= bytes.size()) std::memcpy(bytes.data() + at, &value, sizeof(T));
}

/// Flips the bits `mask` of byte `at`.
std::string Flip(std::string bytes, size_t at, uint8_t mask) {
  if (at < bytes.size()) bytes[at] = static_cast<char>(bytes[at] ^ mask);
  return bytes;
}

/// Recomputes both checksums (XXH64 of the payload, then of the header's first 48 bytes), so
/// a forged structure is what the loader must catch, not a checksum.
std::string Reseal(std::string bytes) {
  const auto* p = reinterpret_cast<const uint8_t*>(bytes.data());
  Poke(bytes, 40, Hash64({p + 64, bytes.size() - 64}));
  Poke(bytes, 48, Hash64({p, 48}));
  return bytes;
}

// Offsets in a cache file (docs/cache-format.md): a 64-byte header, then sections of a 16-byte
// header (tag, reserved, length) and an 8-aligned body. PARM's body is 80 bytes, so PNTS starts
// at 160: its point count at 176 and its first point (position first) at 184.
constexpr size_t kPntsTag = 160, kPntsCount = 176, kFirstPoint = 184;

/// A room with a light: loads, so that a case adds exactly one fault to it.
std::string Room(const std::string& extra = "") {
  return R"({"shapes": [{"type": "box", "min": [0, 0, 0], "max": [2, 2, 2], "inward": true}],
    "lights": [{"type": "point", "position": [1, 1, 1], "intensity": [1, 1, 1]}])" +
         extra + "}";
}

/// A room holding one mesh file.
std::string RoomWithMesh(const std::string& file) {
  return Room(R"(, "meshes": [{"file": ")" + file + R"("}])");
}

const std::string kPly =
    "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
    "property float y\nproperty float z\nelement face 1\nproperty list uchar int "
    "vertex_indices\nend_header\n";

struct Case {
  std::string name;                                 ///< gtest name
  std::map<std::string, std::string> files;         ///< written into the folder first
  std::vector<std::string> args;                    ///< the command line after `lcgi`
  std::vector<std::string> needles;                 ///< each must appear in the one stderr line
  std::function<void(const fs::path&)> setup = {};  ///< more set-up (folders, a cache file)
};

/// A precompute of scene file bad.json (small counts, in case it gets as far as running).
std::vector<std::string> Precompute(const std::string& scene = "bad.json") {
  return {"precompute", scene, "--points", "50", "--vpls", "20", "-q", "-o", "out.lcgi"};
}
std::vector<std::string> Render(std::vector<std::string> more) {
  std::vector<std::string> a = {"render",   "cornell", "--width", "16",
                                "--height", "16",      "-o",      "out.png"};
  a.insert(a.end(), more.begin(), more.end());
  return a;
}
std::vector<std::string> With(std::vector<std::string> a, const std::vector<std::string>& more) {
  a.insert(a.end(), more.begin(), more.end());
  return a;
}
Case SceneCase(std::string name, std::string json, std::vector<std::string> needles) {
  return {std::move(name), {{"bad.json", std::move(json)}}, Precompute(), std::move(needles)};
}
Case MeshCase(std::string name, std::string file, std::string bytes,
              std::vector<std::string> needles) {
  needles.insert(needles.begin(), {"bad.json", "meshes[0].file", file});
  return {std::move(name),
          {{"bad.json", RoomWithMesh(file)}, {file, std::move(bytes)}},
          Precompute(),
          std::move(needles)};
}
/// `lcgi inspect bad.lcgi` of the valid cache changed by edit.
Case CacheCase(std::string name, std::function<std::string(std::string)> edit,
               std::vector<std::string> needles) {
  needles.insert(needles.begin(), "bad.lcgi");
  return {std::move(name),
          {},
          {"inspect", "bad.lcgi"},
          std::move(needles),
          [edit](const fs::path& dir) { WriteBytes(dir / "bad.lcgi", edit(ValidCache())); }};
}

/// Set-up that makes a FIFO (a named pipe) in the case's folder: reading one blocks for ever.
std::function<void(const fs::path&)> Fifo(const std::string& name) {
  return [name](const fs::path& dir) { ASSERT_EQ(::mkfifo((dir / name).c_str(), 0600), 0); };
}

// Albedo textures: a missing one, one that is not an image (the mesh, material and texture
// named).
void AddTextureCases(std::vector<Case>& c) {
  for (const auto& [name, file] : {std::pair{"MeshTextureMissing", "gone.png"},
                                   std::pair{"MeshTextureNotAnImage", "junk.png"}})
    c.push_back({name,
                 {{"bad.json", RoomWithMesh("tex.obj")},
                  {"tex.obj",
                   "mtllib tex.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\n"
                   "vt 0 1\nf 1/1 2/2 3/3\n"},
                  {"tex.mtl", std::string("newmtl m\nKd 1 1 1\nmap_Kd ") + file + "\n"},
                  {"junk.png", "not a PNG"}},
                 Precompute(),
                 {"bad.json", "meshes[0].file", "tex.obj", "material 'm'", file}});
}

std::vector<Case> Catalogue() {
  std::vector<Case> c;
  // ---- files that are not regular files: a FIFO blocked, a device never ended ---------------
  c.push_back({"MeshIsADevice",
               {{"bad.json", RoomWithMesh("/dev/zero")}},
               Precompute(),
               {"bad.json", "meshes[0].file", "/dev/zero", "device"}});
  c.push_back({"MeshIsAFifo",
               {{"bad.json", RoomWithMesh("pipe.obj")}},
               Precompute(),
               {"bad.json", "meshes[0].file", "pipe.obj", "FIFO"},
               Fifo("pipe.obj")});
  c.push_back({"MeshMaterialLibraryIsAFifo",
               {{"bad.json", RoomWithMesh("t.obj")},
                {"t.obj", "mtllib pipe.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"}},
               Precompute(),
               {"bad.json", "meshes[0].file", "pipe.mtl", "FIFO"},
               Fifo("pipe.mtl")});
  c.push_back(SceneCase("SceneExtendsADevice", R"({"extends": "/dev/zero"})",
                        {"bad.json", "extends", "/dev/zero", "device"}));
  c.push_back(
      {"CacheIsAFifo", {}, {"inspect", "pipe.lcgi"}, {"pipe.lcgi", "FIFO"}, Fifo("pipe.lcgi")});
  c.push_back({"CliScriptIsAFolder",
               {},
               {"view", "cornell", "--points", "300", "--vpls", "60", "--width", "32", "--height",
                "32", "--script", "scripts", "--frames", "1"},
               {"scripts", "folder"},
               [](const fs::path& dir) { fs::create_directories(dir / "scripts"); }});
  // A GLB whose JSON chunk claims 4 GB: assimp allocated it before reading.
  {
    std::string glb = std::string("glTF\x02\0\0\0\x1c\0\0\0\xff\xff\xff\xffJSON", 20) + "{}      ";
    c.push_back(
        MeshCase("MeshGlbChunkPastTheEnd", "m.glb", glb, {"not a valid GLB file", "4294967295"}));
  }
  // ---- scene JSON ---------------------------------------------------------------------------
  c.push_back(
      SceneCase("JsonMalformed", R"({"shapes": [)", {"bad.json", "malformed JSON", "line"}));
  c.push_back(SceneCase("JsonEmptyFile", "", {"bad.json", "malformed JSON"}));
  c.push_back(SceneCase("JsonBinaryGarbage", std::string("\x89PNG\r\n\x1a\n\0\0\xff\xfe", 12),
                        {"bad.json", "malformed JSON"}));
  c.push_back(SceneCase("JsonTopLevelList", "[1, 2, 3]", {"bad.json", "object"}));
  c.push_back(SceneCase("JsonNumberOverflow", Room(R"(, "camera": {"position": [1e999, 0, 0]})"),
                        {"bad.json", "1e999"}));
  c.push_back(SceneCase("JsonUnknownTopLevelKey", Room(R"(, "shape": [])"), {"bad.json", "shape"}));
  c.push_back(SceneCase("JsonMisspeltCameraKey", Room(R"(, "camera": {"fov_y_dg": 40})"),
                        {"bad.json", "camera.fov_y_dg", "fov_y_deg"}));
  c.push_back(SceneCase("JsonFovOutOfRange", Room(R"(, "camera": {"fov_y_deg": 0})"),
                        {"bad.json", "camera.fov_y_deg"}));
  c.push_back(SceneCase(
      "JsonCameraUpAlongView",
      Room(R"(, "camera": {"position": [0, 0, 5], "target": [0, 0, 0], "up": [0, 0, 1]})"),
      {"bad.json", "camera"}));
  c.push_back(SceneCase("JsonVectorOfTwo",
                        R"({"shapes": [{"type": "box", "min": [0, 0, 0], "max": [1, 1, 1]}],
          "lights": [{"type": "point", "position": [1, 1], "intensity": 1}]})",
                        {"bad.json", "lights[0].position", "3"}));
  c.push_back(SceneCase("JsonStringForNumber",
                        R"({"shapes": [{"type": "box", "min": [0, 0, 0], "max": [1, 1, 1]}],
          "lights": [{"type": "point", "position": [1, 1, 1], "intensity": "bright"}]})",
                        {"bad.json", "lights[0].intensity"}));
  c.push_back(SceneCase("JsonNegativeIntensity",
                        R"({"shapes": [{"type": "box", "min": [0, 0, 0], "max": [1, 1, 1]}],
          "lights": [{"type": "point", "position": [1, 1, 1], "intensity": -1}]})",
                        {"bad.json", "lights[0].intensity"}));
  c.push_back(SceneCase("JsonSpotWithoutDirection",
                        R"({"shapes": [{"type": "box", "min": [0, 0, 0], "max": [1, 1, 1]}],
          "lights": [{"type": "spot", "position": [1, 1, 1], "intensity": 1}]})",
                        {"bad.json", "lights[0].direction"}));
  c.push_back(SceneCase("JsonSpotCutoffOutOfRange",
                        R"({"shapes": [{"type": "box", "min": [0, 0, 0], "max": [1, 1, 1]}],
          "lights": [{"type": "spot", "position": [1, 1, 1], "direction": [0, -1, 0],
                      "intensity": 1, "cutoff_deg": 120}]})",
                        {"bad.json", "lights[0].cutoff_deg"}));
  // Beyond Embree's reach (ray origins past about 1.8e18 abort in an assertion) or float's.
  c.push_back(SceneCase("JsonLightFarAway",
                        R"({"shapes": [{"type": "box", "min": [0, 0, 0], "max": [1, 1, 1]}],
          "lights": [{"type": "point", "position": [1e30, 1, 1], "intensity": 1}]})",
                        {"bad.json", "lights[0].position", "1e15"}));
  c.push_back(SceneCase("JsonLightTooIntense",
                        R"({"shapes": [{"type": "box", "min": [0, 0, 0], "max": [1, 1, 1]}],
          "lights": [{"type": "point", "position": [1, 1, 1], "intensity": 1e38}]})",
                        {"bad.json", "lights[0].intensity"}));
  c.push_back(SceneCase("JsonScaledBeyondReach", Room(R"(, "transform": {"scale": 1e30})"),
                        {"bad.json", "vertex", "1e15"}));
  // A 100k-character key: its message was as long, after 16 s of edit distances for 10 MB.
  c.push_back(SceneCase("JsonHugeUnknownKey", Room(", \"" + std::string(100000, 'k') + "\": 1"),
                        {"bad.json", "unknown key", "kkk...'"}));
  c.push_back(SceneCase("JsonLightWithoutType",
                        R"({"shapes": [{"type": "box", "min": [0, 0, 0], "max": [1, 1, 1]}],
                            "lights": [{"position": [1, 1, 1], "intensity": 1}]})",
                        {"bad.json", "lights[0].type"}));
  c.push_back(SceneCase("JsonAlbedoAboveOne", Room(R"(, "materials": {"m": {"albedo": 1.5}})"),
                        {"bad.json", "materials.m.albedo"}));
  c.push_back(SceneCase("JsonUnknownMaterial",
                        R"({"shapes": [{"type": "box", "min": [0, 0, 0], "max": [1, 1, 1],
                            "material": "chrome"}]})",
                        {"bad.json", "shapes[0].material", "chrome"}));
  c.push_back(SceneCase("JsonUnknownShapeType", R"({"shapes": [{"type": "cone"}]})",
                        {"bad.json", "shapes[0].type", "cone"}));
  c.push_back(SceneCase("JsonTooManySubdivisions",
                        R"({"shapes": [{"type": "sphere", "subdivisions": 20}]})",
                        {"bad.json", "shapes[0].subdivisions"}));
  c.push_back(SceneCase("JsonZeroScale",
                        R"({"shapes": [{"type": "box", "min": [0, 0, 0], "max": [1, 1, 1],
                            "transform": {"scale": 0}}]})",
                        {"bad.json", "shapes[0].transform.scale"}));
  c.push_back(SceneCase("JsonNoGeometry", "{}", {"bad.json", "geometry"}));
  c.push_back(SceneCase("JsonAnimationOfAMissingLight", Room(R"(, "animation": {"light": 3})"),
                        {"bad.json", "animation.light"}));
  c.push_back({"JsonExtendsCycle",
               {{"bad.json", R"({"extends": "b.json"})"}, {"b.json", R"({"extends": "bad.json"})"}},
               Precompute(),
               {"extends"}});
  c.push_back({"SceneFileMissing", {}, Precompute("missing.json"), {"missing.json", "not found"}});
  c.push_back({"SceneNameMisspelt", {}, Precompute("cornel"), {"cornel", "'cornell'"}});

  // ---- mesh files ---------------------------------------------------------------------------
  c.push_back({"MeshFileMissing",
               {{"bad.json", RoomWithMesh("none.obj")}},
               Precompute(),
               {"bad.json", "meshes[0].file", "none.obj", "not found"}});
  c.push_back(MeshCase("MeshGarbageObj", "garbage.obj",
                       std::string("this is not an obj\0\x01\x02 garbage\n", 30), {}));
  c.push_back(
      MeshCase("MeshObjWithoutFaces", "novf.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n", {"no triangles"}));
  c.push_back(MeshCase("MeshObjNanVertex", "nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n",
                       {"finite"}));
  c.push_back(MeshCase("MeshObjFaceIndexOutOfRange", "badidx.obj",
                       "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", {"range"}));
  c.push_back({"MeshMtlColourAboveOne",
               {{"bad.json", RoomWithMesh("mtl.obj")},
                {"mtl.obj", "mtllib bad.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"},
                {"bad.mtl", "newmtl m\nKd 2 0 0\n"}},
               Precompute(),
               {"bad.json", "meshes[0].file", "mtl.obj", "Kd"}});
  AddTextureCases(c);
  c.push_back(MeshCase("MeshEmptyPly", "empty.ply", "", {}));
  c.push_back(MeshCase("MeshTruncatedAsciiPly", "trunc.ply",
                       "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float "
                       "y\nproperty float z\nelement face 1\nproperty list uchar int "
                       "vertex_indices\nend_header\n0 0 0\n1 0 0\n",
                       {}));
  // Crashed assimp's post-processing (SIGSEGV) before the loader validated the data structure.
  c.push_back(MeshCase("MeshTruncatedBinaryPly", "truncb.ply", kPly + std::string(20, '\0'), {}));
  c.push_back(MeshCase("MeshBinaryPlyFaceIndexOutOfRange", "idx.ply",
                       kPly + std::string(36, '\0') +
                           std::string("\x03\x00\x00\x00\x00\x01\x00\x00\x00\xff\xff\x00\x00", 13),
                       {}));
  c.push_back({"MeshIsAFolder",
               {{"bad.json", RoomWithMesh("dir.obj")}},
               Precompute(),
               {"bad.json", "meshes[0].file", "dir.obj", "folder"},
               [](const fs::path& dir) { fs::create_directories(dir / "dir.obj"); }});
  c.push_back({"MeshNotInMeshFolder",
               {{"bad.json", RoomWithMesh("$MESH_DIR/nope.ply")}},
               With(Precompute(), {"--mesh-dir", "/nonexistent"}),
               {"bad.json", "meshes[0].file", "nope.ply", "/nonexistent", "--mesh-dir"}});

  // ---- cache files (lcgi inspect) -----------------------------------------------------------
  c.push_back({"CacheMissing", {}, {"inspect", "bad.lcgi"}, {"bad.lcgi", "not found"}});
  c.push_back({"CacheIsAFolder",
               {},
               {"inspect", "bad.lcgi"},
               {"bad.lcgi", "folder"},
               [](const fs::path& dir) { fs::create_directories(dir / "bad.lcgi"); }});
  c.push_back(CacheCase("CacheEmpty", [](std::string) { return std::string(); }, {"truncated"}));
  c.push_back(CacheCase("CacheShorterThanHeader", [](std::string b) { return b.substr(0, 10); },
                        {"truncated"}));
  c.push_back(CacheCase("CacheWrongMagic",
                        [](std::string b) { return "not a cache" + b.substr(11); }, {"magic"}));
  c.push_back(CacheCase("CacheOtherVersion",
                        [](std::string b) {
                          Poke<uint32_t>(b, 8, 99);
                          return b;
                        },
                        {"version 99"}));
  c.push_back(CacheCase("CacheHeaderChecksum", [](std::string b) { return Flip(b, 20, 1); },
                        {"header checksum"}));
  c.push_back(CacheCase("CacheTruncatedPayload",
                        [](std::string b) { return b.substr(0, b.size() - 100); }, {"truncated"}));
  c.push_back(
      CacheCase("CacheTrailingBytes", [](std::string b) { return b + "extra"; }, {"5 bytes"}));
  c.push_back(CacheCase("CachePayloadBitFlip",
                        [](std::string b) { return Flip(b, b.size() / 2, 0x10); },
                        {"payload checksum"}));
  c.push_back(CacheCase("CacheForgedSectionTag",
                        [](std::string b) {
                          if (b.size() > kPntsTag + 4) std::memcpy(b.data() + kPntsTag, "XXXX", 4);
                          return Reseal(b);
                        },
                        {"section PNTS", "XXXX"}));
  c.push_back(CacheCase("CacheForgedHugePointCount",
                        [](std::string b) {
                          Poke<uint64_t>(b, kPntsCount, uint64_t{1} << 60);
                          return Reseal(b);
                        },
                        {"section PNTS", "do not fit"}));
  c.push_back(CacheCase("CacheForgedNanPoint",
                        [](std::string b) {
                          Poke(b, kFirstPoint, std::numeric_limits<float>::quiet_NaN());
                          return Reseal(b);
                        },
                        {"section PNTS", "point 0"}));

  // ---- command lines ------------------------------------------------------------------------
  c.push_back({"CliNoSubcommand", {}, {}, {"sub-command", "render"}});
  c.push_back({"CliUnknownSubcommand", {}, {"frobnicate"}, {"frobnicate"}});
  c.push_back({"CliUnknownOption", {}, With(Precompute("cornell"), {"--bogus"}), {"--bogus"}});
  c.push_back({"CliMissingOutput", {}, {"precompute", "cornell"}, {"--output"}});
  c.push_back({"CliPointsZero", {}, With(Precompute("cornell"), {"--points", "0"}), {"--points"}});
  c.push_back(
      {"CliPointsNotANumber", {}, With(Precompute("cornell"), {"--vpls", "many"}), {"--vpls"}});
  c.push_back({"CliNegativeSpacing",
               {},
               With(Precompute("cornell"), {"--point-spacing", "-1"}),
               {"--point-spacing"}});
  c.push_back({"CliThreadsZero", {}, With({"--threads", "0"}, Render({})), {"--threads"}});
  c.push_back({"CliLightPosOfTwo", {}, Render({"--light-pos", "1,2"}), {"--light-pos"}});
  c.push_back({"CliLightPosNotNumbers", {}, Render({"--light-pos", "a,b,c"}), {"--light-pos"}});
  c.push_back({"CliLightDirZero", {}, Render({"--light-dir", "0,0,0"}), {"--light-dir"}});
  c.push_back({"CliLightIntensityNegative",
               {},
               Render({"--light-intensity", "-1,0,0"}),
               {"--light-intensity"}});
  c.push_back({"CliLightTypeUnknown", {}, Render({"--light-type", "laser"}), {"--light-type"}});
  c.push_back({"CliLightTimeNan", {}, Render({"--light-time", "nan"}), {"--light-time"}});
  c.push_back({"CliFovOutOfRange", {}, Render({"--fov", "200"}), {"--fov"}});
  c.push_back({"CliCameraAtTarget",
               {},
               Render({"--camera-pos", "1,1,1", "--camera-target", "1,1,1"}),
               {"--camera-target"}});
  c.push_back({"CliWidthZero", {}, Render({"--width", "0"}), {"--width"}});
  c.push_back({"CliSppZero", {}, Render({"--spp", "0"}), {"--spp"}});
  c.push_back({"CliExposureNan", {}, Render({"--exposure", "nan"}), {"--exposure"}});
  c.push_back({"CliExclusiveFlags",
               {},
               Render({"--direct-only", "--indirect-only"}),
               {"--direct-only", "--indirect-only"}});
  c.push_back({"CliCompareMissing", {}, Render({"--compare", "missing.exr"}), {"missing.exr"}});
  c.push_back({"CliImageFormatUnknown",
               {},
               {"render", "cornell", "--width", "16", "--height", "16", "-o", "out.bmp"},
               {"out.bmp", ".bmp"}});
  c.push_back({"CliImageFolderMissing",
               {},
               {"render", "cornell", "--width", "16", "--height", "16", "-o", "nodir/x.png"},
               {"nodir"}});
  c.push_back(
      {"CliCacheFolderMissing",
       {},
       {"precompute", "cornell", "--points", "50", "--vpls", "20", "-q", "-o", "nodir/x.lcgi"},
       {"nodir/x.lcgi"}});
  c.push_back({"CliCacheOutputIsAFolder",
               {},
               {"precompute", "cornell", "--points", "50", "--vpls", "20", "-q", "-o", "outdir"},
               {"outdir"},
               [](const fs::path& dir) { fs::create_directories(dir / "outdir"); }});
  c.push_back({"CliInspectExtraOption", {}, {"inspect", "x.lcgi", "--bogus"}, {"--bogus"}});
  // NaN passed CLI::Range and CLI::PositiveNumber (every comparison with NaN is false): --fov nan
  // aborted in Embree, --tau nan and the spacings were refused by the library without the option.
  c.push_back({"CliFovNan", {}, Render({"--fov", "nan"}), {"--fov", "nan"}});
  // CLI11 read "-1" into the unsigned seeds as 2^64 - 1.
  c.push_back({"CliSeedNegative", {}, Render({"--seed", "-1"}), {"--seed", "-1"}});
  c.push_back(
      {"CliPreSeedNegative", {}, Render({"--gi", "--pre-seed", "-1"}), {"--pre-seed", "-1"}});
  c.push_back({"CliBenchUnknown", {}, {"bench", "foo"}, {"foo"}});
  c.push_back({"CliBenchMissing", {}, {"bench"}, {"bench", "gi", "rays"}});
  // An empty entry of a list was dropped (the benchmark measured less than asked, or nothing).
  c.push_back({"CliBenchListTrailingComma",
               {},
               {"bench", "gi", "cornell", "--points", "300", "--frames", "1", "--vpls", "60,"},
               {"--vpls", "60,"}});
  c.push_back({"CliBenchBoundEmpty",
               {},
               {"bench", "gi", "cornell", "--points", "300", "--frames", "1", "--bound", ""},
               {"--bound"}});
  c.push_back({"CliLightPosEmpty", {}, Render({"--light-pos", ""}), {"--light-pos", "empty"}});
  c.push_back({"CliLightPosFarAway", {}, Render({"--light-pos", "1e30,0,0"}), {"--light-pos"}});
  c.push_back({"CliTauNan", {}, Render({"--gi", "--tau", "nan"}), {"--tau", "nan"}});
  c.push_back({"CliPointSpacingNan",
               {},
               Render({"--gi", "--point-spacing", "nan"}),
               {"--point-spacing", "nan"}});
  c.push_back(
      {"CliVplSpacingInf", {}, Render({"--gi", "--vpl-spacing", "inf"}), {"--vpl-spacing", "inf"}});
  // A tiny spacing asked for some 1e60 points: the dart thrower ran until the test's timeout.
  c.push_back({"CliPointSpacingTiny",
               {},
               Render({"--gi", "--point-spacing", "1e-30"}),
               {"point spacing", "1e-30"}});
  c.push_back({"CliAnimateLightTimeNan",
               {},
               {"animate", "cornell", "--frames", "1", "--light-time", "nan", "-o", "frames/"},
               {"--light-time"}});
  c.push_back({"CliAnimateStartAndLightTime",
               {},
               {"animate", "cornell", "--frames", "1", "--start", "1", "--light-time", "2", "-o",
                "frames/"},
               {"--start", "--light-time"}});
  return c;
}

class BadInput : public ::testing::TestWithParam<Case> {};

/// Every file under dir with its bytes (folders as "<dir>").
std::map<std::string, std::string> Snapshot(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string name = fs::relative(e.path(), dir).string();
    if (name.ends_with(".out") || name.ends_with(".err")) continue;  // the run's own output
    files[name] = e.is_directory() ? std::string("<dir>")
                  : e.is_fifo()    ? std::string("<fifo>")  // reading it would block
                                   : ReadBytes(e.path());
  }
  return files;
}

TEST_P(BadInput, RefusedInOneLineWithoutCrashOrOverwrite) {
  const Case& c = GetParam();
  const fs::path dir = test::ScratchFolder();
  for (const auto& [name, bytes] : c.files) WriteBytes(dir / name, bytes);
  if (c.setup) c.setup(dir);
  for (const char* out : {"out.lcgi", "out.png"})
    if (!fs::exists(dir / out)) WriteBytes(dir / out, kKnownBytes);
  const std::map<std::string, std::string> before = Snapshot(dir);

  const CliResult r = test::RunCli(dir, c.args);

  EXPECT_TRUE(r.exited) << "ended by " << Describe(r) << "; stderr: " << r.err;
  EXPECT_NE(r.code, 0) << "stderr: " << r.err;
  const std::vector<std::string> lines = test::Lines(r.err);
  ASSERT_EQ(lines.size(), 1u) << "stderr:\n" << r.err;
  EXPECT_TRUE(lines[0].starts_with("lcgi: ")) << lines[0];
  EXPECT_LT(lines[0].size(), 1000u) << "a message of " << lines[0].size() << " characters";
  for (const std::string& needle : c.needles)
    EXPECT_NE(lines[0].find(needle), std::string::npos)
        << "'" << needle << "' not in: " << lines[0];
  EXPECT_EQ(r.out, "") << "stdout of a refused command";
  EXPECT_EQ(Snapshot(dir), before) << "a file was written, changed or left behind";
}

INSTANTIATE_TEST_SUITE_P(Catalogue, BadInput, ::testing::ValuesIn(Catalogue()),
                         [](const ::testing::TestParamInfo<Case>& info) {
                           return info.param.name;
                         });

TEST(BadInputCatalogue, CoversEveryKindOfInput) {
  // At least 30 kinds in all, and several of each input: scene JSON, meshes, caches, commands.
  std::map<std::string, int> kinds;
  for (const Case& c : Catalogue())
    for (const char* prefix : {"Json", "Scene", "Mesh", "Cache", "Cli"})
      if (c.name.starts_with(prefix)) ++kinds[prefix];
  EXPECT_GE(Catalogue().size(), 30u);
  EXPECT_GE(kinds["Json"] + kinds["Scene"], 10);
  EXPECT_GE(kinds["Mesh"], 5);
  EXPECT_GE(kinds["Cache"], 5);
  EXPECT_GE(kinds["Cli"], 10);
}

}  // namespace
}  // namespace lcgi
