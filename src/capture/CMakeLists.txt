# A folder per backend (v4l2/, libcamera/, replay/, synth/, shm/); what they share (the source
# interface, open_source's URI dispatch, the live URI grammar, the device list) is here.
# Replay (MCAP, video, images) needs the recordings and OpenCV's codecs, synth: the
# renderer, shm: the consumer of a running divcamd's segment; the live backends need
# libcamera and libv4l2.
divcam_subsystem(capture
  DEPS divcam_core divcam_image divcam_record divcam_synth opencv_imgcodecs opencv_videoio
       PkgConfig::LIBCAMERA PkgConfig::LIBV4L2 Threads::Threads
  PRIVATE_DEPS divcam_shm spdlog::spdlog)
