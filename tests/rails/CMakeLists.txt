divcam_tests(rails DEPS divcam_synth)
