# divcam_subsystem(NAME [DEPS target...] [PRIVATE_DEPS target...])
# Builds every .cpp under src/NAME/ (its subfolders too: capture has a folder per backend)
# into the static library divcam_NAME. What other subsystems and users call is in
# include/divcam/NAME/; headers used only inside the subsystem lie beside its sources and
# are included by their path under src/NAME/ ("v4l2/v4l2_device.hpp"), seen by the
# subsystem and its own tests only.
function(divcam_subsystem name)
  cmake_parse_arguments(ARG "" "" "DEPS;PRIVATE_DEPS" ${ARGN})
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  if(sources)
    add_library(divcam_${name} STATIC ${sources})
    set(scope PUBLIC)
  else()  # a header-only subsystem
    add_library(divcam_${name} INTERFACE)
    set(scope INTERFACE)
  endif()
  target_include_directories(divcam_${name} ${scope} ${PROJECT_SOURCE_DIR}/include)
  if(sources)
    target_include_directories(divcam_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  endif()
  target_link_libraries(divcam_${name} ${scope} ${ARG_DEPS})
  if(ARG_PRIVATE_DEPS)
    target_link_libraries(divcam_${name} PRIVATE ${ARG_PRIVATE_DEPS})
  endif()
  target_compile_definitions(divcam_${name} ${scope} DIVCAM_VERSION="${PROJECT_VERSION}")
endfunction()

# The real frames of the workspace (../shared/data/real beside the checkout); a clone
# elsewhere names them with -DDIVCAM_REAL_DATA_DIR=... and the tests that need them say
# they are skipped when they are not there.
set(DIVCAM_REAL_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data/real" CACHE PATH "folder of the real test frames")

# divcam_tests(NAME [DEPS target...] [UNCHECKED_RENDERER])
# Builds tests/NAME/*.cpp into test_NAME and registers every GoogleTest case with ctest.
# The tests of a subsystem also see its private headers (src/NAME/). UNCHECKED_RENDERER:
# under the sanitizers the tests draw their scenes with divcam_test_renderer, divcam_synth
# built without AddressSanitizer (src/synth/CMakeLists.txt says why).
function(divcam_tests name)
  cmake_parse_arguments(ARG "UNCHECKED_RENDERER" "" "DEPS" ${ARGN})
  if(ARG_UNCHECKED_RENDERER AND DIVCAM_SANITIZE)
    list(TRANSFORM ARG_DEPS REPLACE "^divcam_synth$" divcam_test_renderer)
  endif()
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  if(NOT sources)
    message(WARNING "tests/${name} has no test sources yet")
    return()
  endif()
  add_executable(test_${name} ${sources})
  set_target_properties(test_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  target_link_libraries(test_${name} PRIVATE divcam_${name} ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  target_include_directories(test_${name} PRIVATE ${PROJECT_SOURCE_DIR}/src/${name})
  target_compile_definitions(test_${name} PRIVATE
    DIVCAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    DIVCAM_BINARY_DIR="${CMAKE_BINARY_DIR}"
    DIVCAM_REAL_DATA_DIR="${DIVCAM_REAL_DATA_DIR}")
  gtest_discover_tests(test_${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${name})
endfunction()
