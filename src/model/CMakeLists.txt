# The paper's mathematics: Eigen only, no OpenCV.
divcam_subsystem(model DEPS divcam_core Eigen3::Eigen)
