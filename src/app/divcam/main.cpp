// divcam: the command-line tool over libdivcam.
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <exception>
#include <iostream>
#include <memory>

#include "command.hpp"
#include "divcam/core/error.hpp"
#include "divcam/core/version.hpp"

namespace divcam::cli {

std::vector<Command>& command_registry() {
  static std::vector<Command> commands;
  return commands;
}

}  // namespace divcam::cli

int main(int argc, char** argv) {
  using divcam::cli::command_registry;
  // Library warnings are diagnostics: stdout carries only results (--json lines).
  spdlog::set_default_logger(spdlog::stderr_logger_mt("divcam"));
  CLI::App app{
      "divcam: undistort and measure with the one-parameter division model.\n"
      "Run `divcam COMMAND --help` for the options of a command."};
  app.set_version_flag("--version", std::string("divcam ") + divcam::kVersion);
  app.require_subcommand(1);

  auto& commands = command_registry();
  std::sort(commands.begin(), commands.end(),
            [](const auto& a, const auto& b) { return a.name < b.name; });
  std::vector<std::pair<CLI::App*, std::function<int()>>> runners;
  for (const auto& command : commands) {
    CLI::App* sub = app.add_subcommand(command.name, command.description);
    runners.emplace_back(sub, command.setup(*sub));
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; every usage error 2 (README: exit codes).
    return app.exit(e) == 0 ? 0 : 2;
  }

  for (auto& [sub, run] : runners) {
    if (!sub->parsed()) continue;
    try {
      return run();
    } catch (const std::exception& e) {
      std::cerr << "divcam " << sub->get_name() << ": error: " << e.what() << '\n';
      return 1;
    }
  }
  return 1;
}
