// divcamd: the camera node (see include/divcam/daemon/node.hpp).
#include <CLI/CLI.hpp>
#include <iostream>

#include "divcam/core/version.hpp"
#include "divcam/daemon/config.hpp"
#include "divcam/daemon/logging.hpp"
#include "divcam/daemon/node.hpp"

int main(int argc, char** argv) {
  CLI::App app{"divcamd: the divcam camera node. Grabs frames, undistorts them into shared memory and\n"
               "publishes rail track distances. Runs under systemd as divcam@NAME.service."};
  app.set_version_flag("--version", std::string("divcamd ") + divcam::kVersion);
  std::string config_path;
  std::string check_path;
  auto* config_option = app.add_option("--config", config_path, "the node's TOML config")->check(CLI::ExistingFile);
  auto* check_option = app.add_option("--check-config", check_path, "validate a config file and exit")
                           ->check(CLI::ExistingFile);
  config_option->excludes(check_option);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;  // --help and --version 0, a usage error 2
  }
  if (config_path.empty() && check_path.empty()) {
    std::cerr << "divcamd: give --config FILE (or --check-config FILE); see --help\n";
    return 2;
  }

  try {
    if (!check_path.empty()) {
      divcam::daemon::check_config(divcam::daemon::load_config(check_path), check_path);
      std::cout << check_path << ": ok\n";
      return 0;
    }
    const divcam::daemon::Config config = divcam::daemon::load_config(config_path);
    divcam::daemon::setup_logging(config.logging.level);
    divcam::daemon::block_signals();  // before any thread starts: signals go to run()
    divcam::daemon::Node node(config, config_path);
    const divcam::daemon::NodeSummary summary = node.run();
    std::cout << summary.text() << std::flush;
    return divcam::daemon::exit_code(summary.stop_cause);
  } catch (const std::exception& e) {
    std::cerr << "divcamd: error: " << e.what() << '\n';
    return 1;
  }
}
