# The synthetic camera: lenses, ray-casting renderer, board and rails scenes with ground
# truth, image effects, outputs and a live FrameSource.
divcam_subsystem(synth DEPS divcam_core divcam_model divcam_image divcam_board Eigen3::Eigen
                 opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio nlohmann_json::nlohmann_json)
