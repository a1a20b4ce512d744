divcam_tests(model)
