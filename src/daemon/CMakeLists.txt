divcam_subsystem(daemon DEPS divcam_core PkgConfig::SYSTEMD Threads::Threads PRIVATE_DEPS PkgConfig::HTTPLIB)
