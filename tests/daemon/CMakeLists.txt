divcam_tests(daemon DEPS PkgConfig::HTTPLIB)
