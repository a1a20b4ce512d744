divcam_tests(capture)
