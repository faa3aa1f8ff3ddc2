// File names: a path's extension in lower case, and the temporary name a file is written to
// before it is renamed over its final name (so that a failed or stopped write never leaves a
// half-written file, nor destroys the one that was there).
#pragma once

#include <unistd.h>

#include <atomic>
#include <cctype>
#include <filesystem>
#include <string>

namespace lcgi {

/// The extension of path with its dot, in lower case ("Scene.OBJ" -> ".obj"); empty when none.
inline std::string LowerCaseExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

/// A name beside path (the same folder, so the final rename stays on one file system and is
/// atomic) for the file that will be renamed to path: "<path>.tmp.<pid>.<n>", unique across
/// processes and across the calls of one process (threads writing the same path included).
inline std::string TemporaryPath(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  return path + ".tmp." + std::to_string(::getpid()) + "." +
         std::to_string(counter.fetch_add(1, std::memory_order_relaxed));
}

}  // namespace lcgi
