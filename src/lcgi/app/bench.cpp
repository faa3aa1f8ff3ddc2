// `lcgi bench`: the parent of the benchmark sub-commands registered through bench.h.
#include "lcgi/app/bench.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <memory>
#include <string>

namespace lcgi::app {

std::vector<Command>& BenchCommands() {
  static std::vector<Command> commands;
  return commands;
}

void PrintJsonLine(const nlohmann::json& object) {
  std::printf("%s\n", object.dump().c_str());
  std::fflush(stdout);
}

namespace {

const Registrar kRegistrar{
    {"bench", "benchmarks; each prints one JSON object per line",
     [](CLI::App& app) -> std::function<int()> {
       app.require_subcommand(1);
       std::vector<Command> commands = BenchCommands();
       std::sort(commands.begin(), commands.end(),
                 [](const Command& a, const Command& b) { return a.name < b.name; });
       auto runners = std::make_shared<std::map<CLI::App*, std::function<int()>>>();
       for (const Command& c : commands) {
         CLI::App* sub = app.add_subcommand(c.name, c.description);
         (*runners)[sub] = c.setup(*sub);
       }
       return [runners] {
         for (auto& [sub, run] : *runners)
           if (sub->parsed()) return run();
         return 1;
       };
     }}};

}  // namespace
}  // namespace lcgi::app
