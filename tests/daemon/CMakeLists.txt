divcam_tests(daemon)
