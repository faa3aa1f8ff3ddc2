// The one error type of lcgi: a message that names the file, the field and what was wrong.
#pragma once

#include <stdexcept>
#include <string>

namespace lcgi {

/// Thrown for bad input (scene, mesh, cache, option). what() is one line meant for the user,
/// e.g. "scenes/x.json: lights[0].intensity: expected 3 numbers, got 2".
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace lcgi
