// `lcgi animate <scene> --frames N [--fps F] -o out.mp4|folder/`: renders the scene's light
// animation (thesis §5.1) frame by frame with indirect light, into PNG frames or a video piped
// through ffmpeg, with a CSV of where each frame's time went (the data of the thesis' Figure 5.3:
// VPL update, tree refresh, cuts and render per frame).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <string>

#include <unistd.h>

#include "lcgi/app/command.h"
#include "lcgi/app/gioptions.h"
#include "lcgi/app/sceneargs.h"
#include "lcgi/app/viewanimation.h"
#include "lcgi/app/viewframe.h"
#include "lcgi/app/viewvideo.h"
#include "lcgi/render/renderer.h"
#include "lcgi/rt/raytracer.h"
#include "lcgi/util/error.h"
#include "lcgi/util/files.h"

namespace lcgi::app {
namespace {

namespace fs = std::filesystem;

struct AnimateArgs {
  SceneArgs scene;
  GiArgs gi;           ///< always on: the pre-process / cache and run-time options
  std::string output;  ///< -o: a video file (.mp4, ...) or a folder (PNG frames)
  std::string csv;     ///< --csv; default <folder>/frames.csv or <video without extension>.csv
  int frames = 0;      ///< --frames, required
  double fps = 30;     ///< frames per second of animation time
  std::optional<double> start;  ///< --start: animation time of frame 0, s (else --light-time or 0)
  int width = 1280;             ///< pixels
  int height = 720;             ///< pixels
  float exposure = 0;           ///< stops
};

/// True when the output names a folder: it ends with '/', exists as one, or has no extension.
bool IsFolder(const std::string& output) {
  return output.back() == '/' || fs::is_directory(output) || fs::path(output).extension().empty();
}

int Run(const AnimateArgs& a) {
  if (a.output.empty()) throw Error("-o: an output video or folder is required");
  RenderOptions options;
  options.width = a.width;
  options.height = a.height;
  try {
    ValidateRenderOptions(options);
  } catch (const Error& e) {
    throw Error(std::string("--") + e.what());
  }
  if (!(a.fps > 0 && a.fps <= 1000)) throw Error("--fps: must be in (0, 1000]");
  const double start = a.start.value_or(PathStart(a.scene));
  if (!std::isfinite(start))
    throw Error(std::string(a.start ? "--start" : "--light-time") +
                ": must be a finite time in seconds");
  if (!std::isfinite(a.exposure) || std::abs(a.exposure) > 64)
    throw Error("--exposure: must be in [-64, 64] stops");
  const bool folder = IsFolder(a.output);
  if (folder) {
    std::error_code ec;
    fs::create_directories(a.output, ec);
    if (!fs::is_directory(a.output))
      throw Error(a.output + ": cannot create the folder" + (ec ? ": " + ec.message() : ""));
  } else {
    CheckVideoPath(a.output);
  }
  const std::string csvPath = !a.csv.empty() ? a.csv
                              : folder       ? (fs::path(a.output) / "frames.csv").string()
                                       : fs::path(a.output).replace_extension(".csv").string();
  {
    const fs::path parent = fs::path(csvPath).parent_path();
    if (!parent.empty() && !fs::is_directory(parent))
      throw Error(csvPath + ": the folder " + parent.string() + " does not exist");
  }

  const Scene scene = LoadSceneFromArgs(a.scene);
  if (!HasOwnAnimation(scene))
    std::fprintf(stderr,
                 "lcgi animate: %s has no light animation; the first light swings along x\n",
                 scene.name.c_str());
  const RayTracer tracer(scene);
  const Renderer renderer(tracer);
  GiSession gi(scene, tracer, a.gi);
  const Precomputed& pre = gi.precomputed();
  std::printf("animate: %s, %d frames of %dx%d at %g fps, %zu points, %zu VPLs (%s)\n",
              scene.name.c_str(), a.frames, a.width, a.height, a.fps, pre.points.size(),
              pre.vpls.size(), gi.origin().c_str());
  std::fflush(stdout);

  std::unique_ptr<VideoPipe> video;
  if (!folder) video = std::make_unique<VideoPipe>(a.output, a.width, a.height, a.fps);
  const std::string csvTemp = TemporaryPath(csvPath);
  std::ofstream csv(csvTemp);
  if (!csv) throw Error(csvPath + ": cannot write the CSV file");
  csv << "frame,time_s,vpl_update_ms,tree_ms,cuts_ms,render_ms,mean_cut\n";
  const bool bar = ::isatty(STDERR_FILENO) == 1;
  Image image;
  PrimaryHits hits;  // the camera stays: its rays are traced once
  Frame8 frame;
  ImageWriteOptions write;
  write.exposure = a.exposure;
  try {
    for (int f = 0; f < a.frames; ++f) {
      const double t = start + f / a.fps;
      const std::vector<Light> lights = MovingLights(scene, static_cast<float>(t));
      GiFrameStats s;
      gi.Update(lights, &s);
      RenderStats r;
      renderer.RenderInto(image, scene.camera, lights, options, &gi.indirect(), &r, &hits);
      if (video) {
        ToneMap(image, a.exposure, a.width, a.height, frame);
        video->Write(frame);
      } else {
        char name[32];
        std::snprintf(name, sizeof(name), "frame_%05d.png", f);
        WriteImage((fs::path(a.output) / name).string(), image, write);
      }
      char row[256];
      std::snprintf(row, sizeof(row), "%d,%.6f,%.3f,%.3f,%.3f,%.3f,%.3f\n", f, t, s.vplMs, s.treeMs,
                    s.cutsMs, r.totalSeconds * 1e3, s.meanCut);
      csv << row;
      if (bar) std::fprintf(stderr, "\ranimate: frame %d/%d", f + 1, a.frames);
    }
    if (bar) std::fputc('\n', stderr);
    if (video) video->Finish();
    csv.close();
    if (!csv) throw Error(csvPath + ": cannot write the CSV file");
    fs::rename(csvTemp, csvPath);
  } catch (...) {
    std::error_code ec;
    fs::remove(csvTemp, ec);
    throw;
  }
  std::printf("animate: wrote %d frames to %s, timings to %s\n", a.frames, a.output.c_str(),
              csvPath.c_str());
  return 0;
}

const Registrar kRegistrar{
    {"animate", "render the light animation with indirect light to PNG frames or a video",
     [](CLI::App& app) -> std::function<int()> {
       auto a = std::make_shared<AnimateArgs>();
       AddSceneOptions(app, a->scene);
       // Off by default: every frame is then the image `render --light-time` makes (stored
       // terms are half floats: a frame that reads them differs in the last bits).
       a->gi.termCacheMb = 0;
       // --bound auto keeps the thresholds' method for every frame, for the same reason (timing
       // both methods would switch between them).
       a->gi.gi.autoCalibrate = false;
       AddGiOptions(app, a->gi, /*withSwitch=*/false);
       // Off by default for the same reason (each frame's cuts would start from the last's).
       AddTemporalCutsOption(app, a->gi.gi.temporalCuts);
       app.add_option("-o,--output", a->output,
                      "a video (.mp4, .mkv, .mov, .avi; needs ffmpeg) or a folder for PNG frames")
           ->required();
       app.add_option("--frames", a->frames, "number of frames")
           ->required()
           ->check(CLI::Range(1, 1000000));
       app.add_option("--fps", a->fps, "frames per second of animation time")
           ->capture_default_str();
       app.add_option("--start", a->start,
                      "animation time of the first frame, s (default: --light-time, else 0)")
           ->excludes("--light-time");
       app.add_option("--csv", a->csv,
                      "per-frame timings (default: <folder>/frames.csv or <video>.csv)");
       app.add_option("--width", a->width, "image width, pixels")->capture_default_str();
       app.add_option("--height", a->height, "image height, pixels")->capture_default_str();
       app.add_option("--exposure", a->exposure, "exposure in stops")->capture_default_str();
       return [a] { return Run(*a); };
     }}};

}  // namespace
}  // namespace lcgi::app
