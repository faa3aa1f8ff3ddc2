#include "lcgi/app/viewvideo.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>

#include "lcgi/util/error.h"
#include "lcgi/util/files.h"

namespace lcgi::app {
namespace {

namespace fs = std::filesystem;

/// The ffmpeg muxer for the extension of path, or empty when unknown.
std::string MuxerOf(const std::string& path) {
  const std::string ext = LowerCaseExtension(path);
  if (ext == ".mp4") return "mp4";
  if (ext == ".mkv") return "matroska";
  if (ext == ".mov") return "mov";
  if (ext == ".avi") return "avi";
  return "";
}

std::string FfmpegProgram() {
  const char* env = std::getenv("LCGI_FFMPEG");
  return env && *env ? env : "ffmpeg";
}

/// True when program names an executable (a path, or a name found on PATH).
bool CanExecute(const std::string& program) {
  if (program.find('/') != std::string::npos) return ::access(program.c_str(), X_OK) == 0;
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "/usr/bin:/bin";
  size_t start = 0;
  while (start <= dirs.size()) {
    const size_t end = std::min(dirs.find(':', start), dirs.size());
    const std::string dir = end > start ? dirs.substr(start, end - start) : ".";
    if (::access((dir + "/" + program).c_str(), X_OK) == 0) return true;
    start = end + 1;
  }
  return false;
}

/// The last non-empty line of a text file (ffmpeg's error), or "".
std::string LastLine(const std::string& file) {
  std::ifstream in(file);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last;
}

}  // namespace

void CheckVideoPath(const std::string& path) {
  if (MuxerOf(path).empty())
    throw Error(path + ": unknown video format '" + fs::path(path).extension().string() +
                "' (use .mp4, .mkv, .mov or .avi)");
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty() && !fs::is_directory(parent))
    throw Error(path + ": the folder " + parent.string() + " does not exist");
  if (!CanExecute(FfmpegProgram()))
    throw Error(path + ": cannot write a video: '" + FfmpegProgram() +
                "' was not found (install ffmpeg, or write PNG frames into a folder)");
}

VideoPipe::VideoPipe(const std::string& path, int width, int height, double fps)
    : path_(path), width_(width), height_(height) {
  CheckVideoPath(path);
  temporary_ = TemporaryPath(path);
  log_ = temporary_ + ".log";
  char size[32], rate[32];
  std::snprintf(size, sizeof(size), "%dx%d", width, height);
  std::snprintf(rate, sizeof(rate), "%.6g", fps);
  std::vector<std::string> args = {FfmpegProgram(),
                                   "-hide_banner",
                                   "-loglevel",
                                   "error",
                                   "-y",
                                   "-f",
                                   "rawvideo",
                                   "-pix_fmt",
                                   "rgb24",
                                   "-s",
                                   size,
                                   "-r",
                                   rate,
                                   "-i",
                                   "-",
                                   "-vf",
                                   "pad=ceil(iw/2)*2:ceil(ih/2)*2",
                                   "-c:v",
                                   "libx264",
                                   "-preset",
                                   "veryfast",
                                   "-crf",
                                   "18",
                                   "-pix_fmt",
                                   "yuv420p",
                                   "-f",
                                   MuxerOf(path),
                                   temporary_};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  // A socket pair instead of a pipe: send(MSG_NOSIGNAL) reports a dead ffmpeg as EPIPE without
  // raising SIGPIPE in the whole process.
  int fds[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, fds) != 0)
    throw Error(path + ": cannot start ffmpeg: " + std::strerror(errno));
  const int logFd = ::open(log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  const int nullFd = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
  pid_ = ::fork();
  if (pid_ == 0) {
    ::dup2(fds[1], 0);
    ::dup2(nullFd >= 0 ? nullFd : 1, 1);
    if (logFd >= 0) ::dup2(logFd, 2);
    ::execvp(argv[0], argv.data());
    ::_exit(127);
  }
  const int forkErrno = errno;
  ::close(fds[1]);
  if (logFd >= 0) ::close(logFd);
  if (nullFd >= 0) ::close(nullFd);
  if (pid_ < 0) {
    ::close(fds[0]);
    std::remove(log_.c_str());
    throw Error(path + ": cannot start ffmpeg: " + std::strerror(forkErrno));
  }
  ::shutdown(fds[0], SHUT_RD);
  fd_ = fds[0];
}

VideoPipe::~VideoPipe() {
  Abort();
}

void VideoPipe::Abort() {
  if (fd_ >= 0) ::close(fd_), fd_ = -1;
  if (pid_ > 0) {
    ::kill(pid_, SIGTERM);
    ::waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }
  std::error_code ec;
  fs::remove(temporary_, ec);
  fs::remove(log_, ec);
}

void VideoPipe::Write(const Frame8& frame) {
  if (fd_ < 0) throw Error(path_ + ": the video is already finished");
  if (frame.width != width_ || frame.height != height_)
    throw Error(path_ + ": frame of " + std::to_string(frame.width) + "x" +
                std::to_string(frame.height) + " in a " + std::to_string(width_) + "x" +
                std::to_string(height_) + " video");
  const uint8_t* p = frame.rgb.data();
  size_t left = frame.rgb.size();
  while (left > 0) {
    const ssize_t n = ::send(fd_, p, left, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = std::strerror(errno);
      ::close(fd_), fd_ = -1;
      int status = 0;
      if (pid_ > 0) ::waitpid(pid_, &status, 0), pid_ = -1;
      const std::string message = LastLine(log_);
      Abort();
      throw Error(path_ + ": ffmpeg stopped (" + (message.empty() ? why : message) + ")");
    }
    p += n;
    left -= static_cast<size_t>(n);
  }
  ++frames_;
}

void VideoPipe::Finish() {
  if (fd_ >= 0) ::close(fd_), fd_ = -1;
  int status = 0;
  if (pid_ > 0) {
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    pid_ = -1;
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    const std::string message = LastLine(log_);
    Abort();
    throw Error(path_ + ": ffmpeg failed" +
                (WIFEXITED(status) && WEXITSTATUS(status) == 127
                     ? std::string(" to start")
                     : (message.empty() ? std::string() : ": " + message)));
  }
  std::error_code ec;
  fs::rename(temporary_, path_, ec);
  if (ec) {
    Abort();
    throw Error(path_ + ": cannot rename the video into place: " + ec.message());
  }
  fs::remove(log_, ec);
}

}  // namespace lcgi::app
