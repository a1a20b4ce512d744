divcam_tests(remap DEPS opencv_imgproc)
