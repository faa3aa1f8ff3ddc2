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
       // At most one; none is reported after parsing with the names, so that an unknown one
       // is named as an extra argument (as the top level does).
       app.require_subcommand(0, 1);
       std::vector<Command> commands = BenchCommands();
       std::sort(commands.begin(), commands.end(),
                 [](const Command& a, const Command& b) { return a.name < b.name; });
       auto runners = std::make_shared<std::map<CLI::App*, std::function<int()>>>();
       std::string names;
       for (const Command& c : commands) {
         CLI::App* sub = app.add_subcommand(c.name, c.description);
         (*runners)[sub] = c.setup(*sub);
         names += (names.empty() ? "" : ", ") + c.name;
       }
       return [runners, names] {
         for (auto& [sub, run] : *runners)
           if (sub->parsed()) return run();
         std::fprintf(stderr, "lcgi: bench: a benchmark is required: %s (see --help)\n",
                      names.c_str());
         return 106;  // as CLI11's RequiredError
       };
     }}};

}  // namespace
}  // namespace lcgi::app
