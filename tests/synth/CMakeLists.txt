divcam_tests(synth DEPS PkgConfig::APRILTAG)
