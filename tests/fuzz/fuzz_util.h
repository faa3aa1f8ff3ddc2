// Helpers of the libFuzzer targets: a private scratch folder in /dev/shm (or the temporary
// folder) holding the files a target reads, and an exact file write.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <string_view>

namespace lcgi::fuzz {

/// A folder of this process, made on first use: /dev/shm/lcgi-fuzz-<name>-<pid>, removed when
/// the process exits normally (a crash leaves it, next to the input libFuzzer saved).
inline const std::filesystem::path& ScratchFolder(const char* name) {
  static const std::filesystem::path dir = [name] {
    std::error_code ec;
    std::filesystem::path base = "/dev/shm";
    if (!std::filesystem::is_directory(base, ec)) base = std::filesystem::temp_directory_path();
    const std::filesystem::path d =
        base / ("lcgi-fuzz-" + std::string(name) + "-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    // A copy that outlives the static path (atexit handlers may run after its destructor).
    static const std::string* removeAtExit = new std::string(d.string());
    std::atexit([] {
      std::error_code ignored;
      std::filesystem::remove_all(*removeAtExit, ignored);
    });
    return d;
  }();
  return dir;
}

/// Writes bytes to path exactly (truncating); aborts if it cannot, so no input is skipped.
inline void WriteExactly(const std::filesystem::path& path, std::string_view bytes) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f || std::fwrite(bytes.data(), 1, bytes.size(), f) != bytes.size() || std::fclose(f) != 0)
    __builtin_trap();
}

}  // namespace lcgi::fuzz
