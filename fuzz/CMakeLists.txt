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

add_executable(fuzz-seeds seeds.cpp)
target_link_libraries(fuzz-seeds PRIVATE divcam_record)
set_target_properties(fuzz-seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)

add_custom_target(divcam-fuzz DEPENDS ${DIVCAM_FUZZERS} fuzz-seeds)
