# libFuzzer targets for the parsers of untrusted input. Built with clang when
# -DDIVCAM_FUZZ=ON; scripts/fuzz configures that build (ASan+UBSan, and coverage
# instrumentation of the libraries through -fsanitize=fuzzer-no-link), generates a seed
# corpus with fuzz-seeds and runs every fuzzer for a bounded time.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "DIVCAM_FUZZ needs clang's libFuzzer: configure with CC=clang CXX=clang++")
endif()

set(DIVCAM_FUZZERS fuzz_mcap_reader fuzz_frame_message)
foreach(fuzzer IN LISTS DIVCAM_FUZZERS)
  add_executable(${fuzzer} ${fuzzer}.cpp)
  target_link_libraries(${fuzzer} PRIVATE divcam_record)
  target_compile_options(${fuzzer} PRIVATE -fsanitize=fuzzer)
  target_link_options(${fuzzer} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${fuzzer} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
endforeach()

# The shared-memory header validation is private to src/shm (segment.hpp).
add_executable(fuzz_shm_header fuzz_shm_header.cpp)
target_link_libraries(fuzz_shm_header PRIVATE divcam_shm)
target_include_directories(fuzz_shm_header PRIVATE ${PROJECT_SOURCE_DIR}/src/shm)
target_compile_options(fuzz_shm_header PRIVATE -fsanitize=fuzzer)
target_link_options(fuzz_shm_header PRIVATE -fsanitize=fuzzer)
set_target_properties(fuzz_shm_header PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
list(APPEND DIVCAM_FUZZERS fuzz_shm_header)

# The parsers of files and strings from outside: divcamd's config, the calibration file,
# board specs with board TOML and Kalibr YAML, live-source URIs, HTTP request heads.
foreach(pair IN ITEMS fuzz_daemon_config:divcam_daemon fuzz_calibration_file:divcam_calib
                      fuzz_board_spec:divcam_board fuzz_source_uri:divcam_capture
                      fuzz_http_request:divcam_daemon)
  string(REPLACE ":" ";" pair ${pair})
  list(GET pair 0 fuzzer)
  list(GET pair 1 library)
  add_executable(${fuzzer} ${fuzzer}.cpp)
  target_link_libraries(${fuzzer} PRIVATE ${library})
  target_compile_options(${fuzzer} PRIVATE -fsanitize=fuzzer)
  target_link_options(${fuzzer} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${fuzzer} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  list(APPEND DIVCAM_FUZZERS ${fuzzer})
endforeach()

add_executable(fuzz-seeds seeds.cpp)
target_link_libraries(fuzz-seeds PRIVATE divcam_record divcam_shm divcam_calib)
target_include_directories(fuzz-seeds PRIVATE ${PROJECT_SOURCE_DIR}/src/shm)
# The example configs of config/ seed the config fuzzer.
target_compile_definitions(fuzz-seeds PRIVATE DIVCAM_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
set_target_properties(fuzz-seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)

add_custom_target(divcam-fuzz DEPENDS ${DIVCAM_FUZZERS} fuzz-seeds)
