// Sub-commands of `lcgi` register themselves here: one file per sub-command.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace lcgi::app {

/// A sub-command: setup adds its options to its CLI11 sub-app and returns the function that runs
/// it after parsing (returning the exit code).
struct Command {
  std::string name;
  std::string description;
  std::function<std::function<int()>(CLI::App&)> setup;
};

/// The registry, filled by static Registrar objects in the sub-command files.
std::vector<Command>& Commands();

struct Registrar {
  explicit Registrar(Command c) { Commands().push_back(std::move(c)); }
};

}  // namespace lcgi::app
