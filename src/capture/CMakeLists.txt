divcam_subsystem(capture
  DEPS divcam_core divcam_image divcam_record opencv_imgcodecs opencv_videoio
  PRIVATE_DEPS spdlog::spdlog)
