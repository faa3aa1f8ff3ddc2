// `lcgi view --script file`: a scripted list of viewer events, one per line, for tests and
// reproducible demos. Blank lines and lines starting with '#' are skipped.
//
//   key NAME          press and release a key (one frame of a movement key)
//   down NAME         press a key and keep it held
//   up NAME           release a held key
//   hold NAME N       press a key, release it N frames later
//   drag DX DY        drag the mouse by DX, DY pixels with the left button (turns the camera)
//   wait N            let N frames pass
//   sleep S           let S seconds pass (real time; frames keep coming)
//   screenshot FILE   save the next frame as a PNG (without the heads-up text)
//   capture FILE      save the next frame as shown in the window (with the heads-up text)
//   quit              close the viewer
//
// Key names are SDL's (SDL_GetKeyName): a, d, 1, Tab, Space, Left, PageUp, F12, [, =, -, ...
#pragma once

#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace lcgi::app {

/// One line of a viewer script.
struct ScriptEvent {
  enum class Kind { kKey, kDown, kUp, kHold, kDrag, kWait, kSleep, kScreenshot, kCapture, kQuit };
  Kind kind = Kind::kWait;
  int key = 0;           ///< key code (kKey, kDown, kUp, kHold), as the resolver gave it
  int frames = 0;        ///< kHold, kWait: number of frames
  float dx = 0, dy = 0;  ///< kDrag: pixels
  double seconds = 0;    ///< kSleep
  std::string file;      ///< kScreenshot
  int line = 0;          ///< line number in the script, for messages
};

/// Reads a script; keyCode maps a key name to a code, or returns a negative value for an unknown
/// name. Throws Error("<file>:<line>: ...") on an unreadable file, an unknown command or key, or a
/// bad count.
[[nodiscard]] std::vector<ScriptEvent> ReadScript(
    const std::string& path, const std::function<int(std::string_view)>& keyCode);

}  // namespace lcgi::app
