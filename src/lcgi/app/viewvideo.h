// Video output through ffmpeg (`view --record`, `animate -o out.mp4`): raw rgb24 frames are piped
// to an `ffmpeg -f rawvideo` child process that encodes H.264 into a temporary file beside the
// output; Finish() waits for ffmpeg and renames the file into place.
#pragma once

#include <sys/types.h>

#include <string>

#include "lcgi/app/viewframe.h"

namespace lcgi::app {

/// An ffmpeg process encoding the frames written to it.
class VideoPipe {
 public:
  /// Starts `ffmpeg` (found on PATH, or $LCGI_FFMPEG) for frames of width x height at fps
  /// frames per second into path (any container ffmpeg knows by the extension; odd sizes are
  /// padded to even for yuv420p). Throws Error naming the file when ffmpeg cannot be started or
  /// the folder does not exist.
  VideoPipe(const std::string& path, int width, int height, double fps);
  /// Stops ffmpeg and removes the temporary file when Finish() was not called.
  ~VideoPipe();
  VideoPipe(const VideoPipe&) = delete;
  VideoPipe& operator=(const VideoPipe&) = delete;

  /// Sends one frame (of the size given to the constructor). Throws Error when ffmpeg has
  /// stopped.
  void Write(const Frame8& frame);
  /// Closes the pipe, waits for ffmpeg and renames the result to the output path. Throws Error
  /// when ffmpeg failed (its last message on stderr is kept in the error).
  void Finish();

  [[nodiscard]] long frames() const { return frames_; }

 private:
  void Abort();

  std::string path_, temporary_, log_;
  int width_ = 0, height_ = 0;
  int fd_ = -1;
  pid_t pid_ = -1;
  long frames_ = 0;
};

/// Checks, before any work, that a video can be written to path: a known extension (.mp4,
/// .mkv, .mov, .webm, .avi), an existing folder and an ffmpeg on PATH. Throws Error naming the
/// file otherwise.
void CheckVideoPath(const std::string& path);

}  // namespace lcgi::app
