# The tool and the daemon as a user runs them: help, version, errors on stderr.
set(cli ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh)
foreach(case help_lists_commands every_command_has_help version bad_usage_fails
             point_maps_through_the_model daemon_check_config refused_calibration_still_reports
             measure_norway_video measure_norway_excerpt record_limits_and_sigterm
             measure_refuses_huge_and_truncated_images live_view_over_http
             export_camera_files)
  add_test(NAME cli.${case} COMMAND ${cli} ${case} $<TARGET_FILE:divcam-tool> $<TARGET_FILE:divcamd>
                                    ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.${case} PROPERTIES LABELS cli)
endforeach()
set_tests_properties(cli.measure_norway_video cli.measure_norway_excerpt PROPERTIES SKIP_RETURN_CODE 77
                     ENVIRONMENT DIVCAM_REAL_DATA_DIR=${DIVCAM_REAL_DATA_DIR})
# "long": a whole real recording, whose path a short case covers; the sanitizer run leaves it out.
set_tests_properties(cli.measure_norway_video PROPERTIES LABELS "cli;long")
