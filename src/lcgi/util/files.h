// File names: a path's extension in lower case, the check that an input is a regular file, and
// the temporary name a file is written to before it is renamed over its final name (so that a
// failed or stopped write never leaves a half-written file, nor destroys the one that was there).
#pragma once

#include <unistd.h>

#include <atomic>
#include <cctype>
#include <filesystem>
#include <string>

#include "lcgi/util/error.h"

namespace lcgi {

/// The extension of path with its dot, in lower case ("Scene.OBJ" -> ".obj"); empty when none.
inline std::string LowerCaseExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

/// Throws Error unless path names a regular file (after symbolic links), in one line naming it:
/// "<path>: <what> not found", "<path>: is a folder, not a <what>", "<path>: is a FIFO, not a
/// <what>" (or a device, a socket). Reading a FIFO blocks and a device such as /dev/zero never
/// ends, so inputs are checked before they are opened.
inline void RequireRegularFile(const std::string& path, const std::string& what) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  switch (st.type()) {
    case fs::file_type::regular:
      return;
    case fs::file_type::directory:
      throw Error(path + ": is a folder, not a " + what);
    case fs::file_type::fifo:
      throw Error(path + ": is a FIFO, not a " + what);
    case fs::file_type::socket:
      throw Error(path + ": is a socket, not a " + what);
    case fs::file_type::block:
    case fs::file_type::character:
      throw Error(path + ": is a device, not a " + what);
    case fs::file_type::not_found:
      throw Error(path + ": " + what + " not found");
    default:
      throw Error(path + ": cannot read the " + what + (ec ? " (" + ec.message() + ")" : ""));
  }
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
