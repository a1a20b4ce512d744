divcam_subsystem(core)
