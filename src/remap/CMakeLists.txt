# The undistortion LUT and its kernels.
divcam_subsystem(remap DEPS divcam_core divcam_model divcam_image opencv_core)
