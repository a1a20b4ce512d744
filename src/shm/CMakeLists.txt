divcam_subsystem(shm DEPS divcam_core divcam_image Threads::Threads)
