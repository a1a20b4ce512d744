divcam_tests(core)
