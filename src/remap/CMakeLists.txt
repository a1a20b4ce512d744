# The undistortion LUT, its kernels and the thread pool of its row bands.
divcam_subsystem(remap DEPS divcam_core divcam_model divcam_image opencv_core Threads::Threads)
# GCC 12 builds a vector constant whose elements are all equal from an integer register
# (mov, vmovd, vpbroadcast: three instructions at every use, as register pressure makes it
# rebuild them), which in the block kernels, bound by their instruction count, cost more
# than a tenth of them; without inter-unit moves it takes them from memory, mostly as the
# operand of the instruction that uses them.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(kernels_x86.cpp PROPERTIES COMPILE_OPTIONS "-mtune-ctrl=^inter_unit_moves_to_vec")
endif()
