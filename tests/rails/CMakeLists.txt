divcam_tests(rails DEPS divcam_synth opencv_imgproc opencv_videoio)
target_link_libraries(test_rails PRIVATE divcam_test_allocation_counter)  # allocation_test.cpp
