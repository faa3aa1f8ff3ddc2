// `lcgi bench <x>`: benchmark sub-commands register themselves here, one file each, exactly as
// top-level sub-commands do with Registrar (command.h):
//
//   namespace { const lcgi::app::BenchRegistrar kRegistrar{{"precompute", "times the pre-process",
//       [](CLI::App& app) -> std::function<int()> { ...add options...; return [] { ...; }; }}}; }
//
// Benchmarks print one JSON object per line on stdout (PrintJsonLine), one per measurement.
#pragma once

#include <nlohmann/json.hpp>

#include <vector>

#include "lcgi/app/command.h"

namespace lcgi::app {

/// The `bench` sub-commands, filled by static BenchRegistrar objects.
std::vector<Command>& BenchCommands();

struct BenchRegistrar {
  explicit BenchRegistrar(Command c) { BenchCommands().push_back(std::move(c)); }
};

/// Prints one measurement as a JSON object on one line of stdout, then flushes.
void PrintJsonLine(const nlohmann::json& object);

}  // namespace lcgi::app
