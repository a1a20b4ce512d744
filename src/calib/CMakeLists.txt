# Calibration of alpha from an AprilTag board: the calibration file and the lens it
# gives the remap (lens.hpp), tag detection, sub-pixel edge sampling, the robust joint
# fit, the report, OpenCV's k1 calibration as the reference it is compared against, and
# the export of a calibration as the pinhole cameras of ROS, OpenCV and Kalibr.
divcam_subsystem(calib DEPS divcam_core divcam_model divcam_remap divcam_board opencv_core opencv_imgproc
                 opencv_calib3d opencv_aruco PkgConfig::APRILTAG yaml-cpp)
