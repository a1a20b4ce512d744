# Board descriptions and geometry (tag patterns from the apriltag families), and the
# board files (TOML, Kalibr YAML).
divcam_subsystem(board DEPS divcam_core Eigen3::Eigen PkgConfig::APRILTAG PkgConfig::TOMLPLUSPLUS yaml-cpp)
