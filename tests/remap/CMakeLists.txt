divcam_tests(remap DEPS opencv_imgproc)
# The kernel selection (src/remap/kernels.hpp) is internal; the tests check it.
target_include_directories(test_remap PRIVATE ${PROJECT_SOURCE_DIR}/src/remap)
