divcam_subsystem(record DEPS divcam_core divcam_image nlohmann_json::nlohmann_json PRIVATE_DEPS spdlog::spdlog)
