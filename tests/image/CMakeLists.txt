divcam_tests(image)
