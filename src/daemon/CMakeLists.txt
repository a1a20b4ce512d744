divcam_subsystem(daemon DEPS divcam_core PkgConfig::SYSTEMD Threads::Threads)
