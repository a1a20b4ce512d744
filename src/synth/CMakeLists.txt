# The synthetic camera: lenses, ray-casting renderer, board and rails scenes with ground
# truth, image effects, outputs and a live FrameSource.
divcam_subsystem(synth DEPS divcam_core divcam_model divcam_image divcam_board Eigen3::Eigen
                 opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio nlohmann_json::nlohmann_json)

# Under the sanitizers, divcam_test_renderer is a second build of the same library without
# AddressSanitizer (UndefinedBehaviorSanitizer stays), for the tests that only draw their
# scenes with it (divcam_tests' UNCHECKED_RENDERER): they check the meter and the
# calibrator, and ASan's check on each of the renderer's loads, millions of rays a scene,
# made them over twice as slow. The renderer's own tests, the tool and the daemon link
# divcam_synth with every check.
if(DIVCAM_SANITIZE)
  get_target_property(synth_sources divcam_synth SOURCES)
  add_library(divcam_test_renderer STATIC ${synth_sources})
  foreach(property INCLUDE_DIRECTORIES COMPILE_DEFINITIONS LINK_LIBRARIES INTERFACE_INCLUDE_DIRECTORIES
                   INTERFACE_COMPILE_DEFINITIONS INTERFACE_LINK_LIBRARIES)
    get_target_property(value divcam_synth ${property})
    if(value)
      set_target_properties(divcam_test_renderer PROPERTIES ${property} "${value}")
    endif()
  endforeach()
  target_compile_options(divcam_test_renderer PRIVATE -fno-sanitize=address)
endif()
