# The shm: source's tests publish with the producer of divcam_shm.
divcam_tests(capture DEPS divcam_shm)
