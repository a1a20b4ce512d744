divcam_tests(calib DEPS divcam_synth opencv_imgcodecs opencv_aruco)
