divcam_subsystem(core DEPS PkgConfig::TOMLPLUSPLUS)
