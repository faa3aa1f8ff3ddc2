#include "lcgi/app/viewscript.h"

#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>

#include "lcgi/util/error.h"
#include "lcgi/util/files.h"

namespace lcgi::app {

std::vector<ScriptEvent> ReadScript(const std::string& path,
                                    const std::function<int(std::string_view)>& keyCode) {
  RequireRegularFile(path, "script file");
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot read the script");
  std::vector<ScriptEvent> events;
  std::string text;
  int number = 0;
  while (std::getline(in, text)) {
    ++number;
    const std::string where = path + ":" + std::to_string(number) + ": ";
    std::istringstream line(text);
    std::string command;
    if (!(line >> command) || command[0] == '#') continue;
    ScriptEvent e;
    e.line = number;
    auto key = [&] {
      std::string name;
      if (!(line >> name)) throw Error(where + "'" + command + "' needs a key name");
      const int code = keyCode(name);
      if (code < 0) throw Error(where + "unknown key '" + Shown(name) + "'");
      return code;
    };
    auto count = [&](const char* what) {
      long n = 0;
      if (!(line >> n) || n < 0 || n > 1000000)
        throw Error(where + "'" + command + "' needs " + what + " (0..1000000)");
      return static_cast<int>(n);
    };
    using K = ScriptEvent::Kind;
    if (command == "key") {
      e.kind = K::kKey, e.key = key();
    } else if (command == "down") {
      e.kind = K::kDown, e.key = key();
    } else if (command == "up") {
      e.kind = K::kUp, e.key = key();
    } else if (command == "hold") {
      e.kind = K::kHold, e.key = key(), e.frames = count("a number of frames");
    } else if (command == "drag") {
      e.kind = K::kDrag;
      if (!(line >> e.dx >> e.dy) || !std::isfinite(e.dx) || !std::isfinite(e.dy))
        throw Error(where + "'drag' needs two numbers DX DY (pixels)");
    } else if (command == "wait") {
      e.kind = K::kWait, e.frames = count("a number of frames");
    } else if (command == "sleep") {
      e.kind = K::kSleep;
      if (!(line >> e.seconds) || !(e.seconds >= 0 && e.seconds <= 3600))
        throw Error(where + "'sleep' needs a number of seconds (0..3600)");
    } else if (command == "screenshot" || command == "capture") {
      e.kind = command == "capture" ? K::kCapture : K::kScreenshot;
      std::getline(line >> std::ws, e.file);
      while (!e.file.empty() && std::isspace(static_cast<unsigned char>(e.file.back())))
        e.file.pop_back();
      if (e.file.empty()) throw Error(where + "'" + command + "' needs a file name");
    } else if (command == "quit") {
      e.kind = K::kQuit;
    } else {
      throw Error(where + "unknown command '" + Shown(command) +
                  "' (key, down, up, hold, drag, wait, sleep, screenshot, capture, quit)");
    }
    std::string rest;
    if (e.kind != K::kScreenshot && e.kind != K::kCapture && (line >> rest))
      throw Error(where + "unexpected '" + Shown(rest) + "' after '" + command + "'");
    events.push_back(std::move(e));
  }
  return events;
}

}  // namespace lcgi::app
