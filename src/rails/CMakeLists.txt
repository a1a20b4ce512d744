# Rail measurement on the distorted frame (paper, Sec. 4.9-4.11): ridge edgels, the
# Hough transform over homogeneous circle centers, constrained arc fits, the four rails
# of two tracks, the cross-ratio distance and its tracking over frames.
divcam_subsystem(rails DEPS divcam_core divcam_model Eigen3::Eigen opencv_core opencv_imgproc
  nlohmann_json::nlohmann_json)
