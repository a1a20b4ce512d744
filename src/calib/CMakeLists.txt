# Calibration of alpha from an AprilTag board: the calibration file, tag detection,
# sub-pixel edge sampling and the robust joint fit.
divcam_subsystem(calib DEPS divcam_core divcam_model divcam_board opencv_core opencv_imgproc
                 PkgConfig::APRILTAG)
