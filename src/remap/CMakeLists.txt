# The undistortion LUT, its kernels and the thread pool of its row bands.
divcam_subsystem(remap DEPS divcam_core divcam_model divcam_image opencv_core Threads::Threads)
