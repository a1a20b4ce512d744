divcam_subsystem(daemon
  DEPS divcam_core divcam_capture divcam_remap divcam_rails divcam_shm divcam_calib divcam_board
       divcam_image PkgConfig::SYSTEMD Threads::Threads spdlog::spdlog nlohmann_json::nlohmann_json)
