// Progress reports of the long pre-process stages. The library never prints: the app decides how
// (and whether) to show them.
#pragma once

#include <functional>
#include <string_view>

namespace lcgi {

/// Called with the stage's name ("points", "vpls", "visibility", ...) and the fraction done in
/// [0, 1]. Never called concurrently; it may be called from any thread. May be empty.
using ProgressFn = std::function<void(std::string_view stage, double fraction)>;

}  // namespace lcgi
