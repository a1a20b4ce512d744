divcam_tests(daemon DEPS PkgConfig::HTTPLIB divcam_synth)

# The steady-state allocation test replaces the process's allocator: a binary of its own,
# and not under the sanitizers, which bring their own.
if(NOT DIVCAM_SANITIZE)
  add_executable(test_daemon_allocation allocation/steady_state_allocation_test.cpp)
  set_target_properties(test_daemon_allocation PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests
                                                          ENABLE_EXPORTS ON)  # names in its stack traces
  target_link_libraries(test_daemon_allocation PRIVATE divcam_daemon divcam_test_allocation_counter GTest::gtest
                                                       GTest::gtest_main)
  gtest_discover_tests(test_daemon_allocation DISCOVERY_TIMEOUT 60 PROPERTIES LABELS daemon)
endif()
