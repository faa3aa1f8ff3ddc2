// The `lcgi` command: dispatches to the sub-commands registered in this folder.
#include <algorithm>
#include <cstdio>
#include <exception>
#include <map>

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
  app.require_subcommand(1);
  app.set_version_flag("--version", "lcgi 0.1.0");
  // Parse errors are one line on stderr, like every other error (`--help` still lists options).
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return std::string("lcgi: ") + e.what() + " (see --help)\n";
  });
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
