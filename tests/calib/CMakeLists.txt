divcam_tests(calib)
