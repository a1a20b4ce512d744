// The `divcam` tool's command registry. Each command lives in its own cmd_*.cpp and
// registers itself with a static CommandRegistration, so adding a command touches no
// other file.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace divcam::cli {

// Declares a command's options on its CLI11 subcommand and returns the function that
// runs it after parsing (its return value is the exit code).
using CommandSetup = std::function<std::function<int()>(CLI::App&)>;

struct Command {
  std::string name;
  std::string description;
  CommandSetup setup;
};

std::vector<Command>& command_registry();

struct CommandRegistration {
  CommandRegistration(std::string name, std::string description, CommandSetup setup) {
    command_registry().push_back({std::move(name), std::move(description), std::move(setup)});
  }
};

}  // namespace divcam::cli
