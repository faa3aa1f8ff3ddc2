// The `lcgi` command: dispatches to the sub-commands registered in this folder.
#include <algorithm>
#include <cstdio>
#include <exception>
#include <map>
#include <memory>
#include <optional>

#include <tbb/global_control.h>

#include "lcgi/app/command.h"
#include "lcgi/util/error.h"

namespace lcgi::app {
std::vector<Command>& Commands() {
  static std::vector<Command> commands;
  return commands;
}
}  // namespace lcgi::app

int main(int argc, char** argv) {
  using namespace lcgi::app;
  CLI::App app{"lcgi: dynamic indirect illumination for a CPU ray tracer, with Lightcuts"};
  // At most one; none is reported after parsing, so that an unknown one is named as an extra.
  app.require_subcommand(0, 1);
  app.set_version_flag("--version", "lcgi 0.1.0");
  // Parse errors are one line on stderr, like every other error (`--help` still lists options).
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return std::string("lcgi: ") + e.what() + " (see --help)\n";
  });
  // Global thread limit for every sub-command (the determinism tests compare 1 and 2 threads).
  std::optional<int> threads;
  app.add_option("--threads", threads, "worker threads for any sub-command (default: all cores)")
      ->envname("LCGI_THREADS")
      ->check(CLI::Range(1, 1024));
  std::vector<Command> commands = Commands();
  std::sort(commands.begin(), commands.end(),
            [](const Command& a, const Command& b) { return a.name < b.name; });
  std::map<CLI::App*, std::function<int()>> runners;
  for (const Command& c : commands) {
    CLI::App* sub = app.add_subcommand(c.name, c.description);
    runners[sub] = c.setup(*sub);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (app.get_subcommands().empty()) {
    std::string names;
    for (const Command& c : commands) names += (names.empty() ? "" : ", ") + c.name;
    std::fprintf(stderr, "lcgi: a sub-command is required: %s (see --help)\n", names.c_str());
    return 106;  // as CLI11's RequiredError
  }
  std::unique_ptr<tbb::global_control> limit;
  if (threads)
    limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                  static_cast<size_t>(*threads));
  try {
    for (auto& [sub, run] : runners)
      if (sub->parsed()) return run();
  } catch (const lcgi::Error& e) {
    std::fprintf(stderr, "lcgi: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lcgi: %s\n", e.what());
    return 1;
  }
  return 1;
}
