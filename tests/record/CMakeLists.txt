divcam_tests(record DEPS divcam_capture opencv_imgcodecs opencv_videoio nlohmann_json::nlohmann_json)
# The interop test measures a file another tool wrote with the divcam tool itself.
add_dependencies(test_record divcam-tool)
