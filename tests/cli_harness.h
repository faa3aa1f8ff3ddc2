// Helpers of the end-to-end hardening tests: run the built `lcgi` command (LCGI_BINARY) without
// a shell, so that its exit status is seen as it is (a signal stays a signal), with its output
// captured in files; start it in the background to signal it.
#pragma once

#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "lcgi/precompute/cache.h"
#include "scratch.h"

namespace lcgi::test {

namespace fs = std::filesystem;

/// How a run of the command ended.
struct CliResult {
  bool exited = false;  ///< ended by exit(), not by a signal
  int code = -1;        ///< exit code when exited
  int signal = 0;       ///< the signal that ended it, when !exited
  std::string out, err;
};

/// A cache file shared by the tests of one build folder (the test processes reuse what the first
/// one wrote; writes are atomic). The tests sharing one must make the same pre-process: the same
/// scene, counts and light pose (the VPLs' darts start at the lights). It lives in the build folder
/// and its name carries the cache format version, so a file left by another build or an older
/// format is never read.
inline fs::path SharedCacheFile(const std::string& name) {
  const fs::path dir = LCGI_TEST_WORK_DIR;
  fs::create_directories(dir);
  return dir / (name + ".v" + std::to_string(kCacheVersion) + ".lcgi");
}

inline std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

inline void WriteBytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

/// The lines of text (a last line without '\n' counts).
inline std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::stringstream ss(text);
  for (std::string line; std::getline(ss, line);) lines.push_back(line);
  return lines;
}

/// A running `lcgi <args>` in folder dir, stdin from /dev/null, stdout and stderr to files
/// (dir/<name>.out, dir/<name>.err). Only async-signal-safe calls run between fork and exec.
class CliProcess {
 public:
  CliProcess(const fs::path& dir, const std::vector<std::string>& args,
             const std::string& name = "lcgi")
      : out_(dir / (name + ".out")), err_(dir / (name + ".err")) {
    std::vector<std::string> argv{LCGI_BINARY};
    argv.insert(argv.end(), args.begin(), args.end());
    std::vector<char*> cargv;
    for (std::string& a : argv) cargv.push_back(a.data());
    cargv.push_back(nullptr);
    const std::string cwd = dir.string(), out = out_.string(), err = err_.string();
    pid_ = ::fork();
    if (pid_ == 0) {
      const int in = ::open("/dev/null", O_RDONLY);
      const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (::chdir(cwd.c_str()) != 0 || in < 0 || o < 0 || e < 0) ::_exit(127);
      ::dup2(in, 0), ::dup2(o, 1), ::dup2(e, 2);
      ::execv(cargv[0], cargv.data());
      ::_exit(127);
    }
  }
  CliProcess(const CliProcess&) = delete;
  CliProcess& operator=(const CliProcess&) = delete;
  ~CliProcess() {
    if (pid_ > 0 && !waited_) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }

  [[nodiscard]] pid_t pid() const { return pid_; }
  void Signal(int sig) const { ::kill(pid_, sig); }

  /// Waits for the end (killing it after timeout) and collects its output.
  CliResult Wait(std::chrono::seconds timeout = std::chrono::seconds(120)) {
    CliResult r;
    int status = 0;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
      const pid_t w = ::waitpid(pid_, &status, WNOHANG);
      if (w == pid_) break;
      if (std::chrono::steady_clock::now() > deadline) {
        ADD_FAILURE() << "lcgi did not end within " << timeout.count() << " s; killed";
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, &status, 0);
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    waited_ = true;
    r.exited = WIFEXITED(status);
    r.code = r.exited ? WEXITSTATUS(status) : -1;
    r.signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
    r.out = ReadBytes(out_);
    r.err = ReadBytes(err_);
    return r;
  }

 private:
  fs::path out_, err_;
  pid_t pid_ = -1;
  bool waited_ = false;
};

/// Runs `lcgi <args>` in dir to its end.
inline CliResult RunCli(const fs::path& dir, const std::vector<std::string>& args) {
  CliProcess p(dir, args);
  return p.Wait();
}

/// "exit 3" or "signal 11", for failure messages.
inline std::string Describe(const CliResult& r) {
  return r.exited ? "exit " + std::to_string(r.code) : "signal " + std::to_string(r.signal);
}

}  // namespace lcgi::test
