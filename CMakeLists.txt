cmake_minimum_required(VERSION 3.22)
project(divcam VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(DIVCAM_WERROR "Treat warnings as errors" ON)
option(DIVCAM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(DIVCAM_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(DIVCAM_BENCH "Build divcam-bench (Google Benchmark)" ON)

# Binaries land in build/bin (the contract of the README and DESIGN.md).
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

add_compile_options(-Wall -Wextra)
if(DIVCAM_WERROR)
  add_compile_options(-Werror)
endif()
if(DIVCAM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d)
find_package(Threads REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(GTest REQUIRED)
# Debian's own interpreter (python3-numpy is installed for it), not whatever python3 comes
# first on PATH.
find_program(DIVCAM_SYSTEM_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
pkg_check_modules(APRILTAG REQUIRED IMPORTED_TARGET apriltag)
pkg_check_modules(LIBCAMERA REQUIRED IMPORTED_TARGET libcamera)
pkg_check_modules(LIBV4L2 REQUIRED IMPORTED_TARGET libv4l2)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
pkg_check_modules(TOMLPLUSPLUS REQUIRED IMPORTED_TARGET tomlplusplus)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
if(DIVCAM_BENCH)
  find_package(benchmark REQUIRED)
endif()

include(cmake/DivcamTargets.cmake)
enable_testing()
include(GoogleTest)

# One folder per subsystem; each declares its library (divcam_<name>) and its link
# dependencies in its own CMakeLists.txt, so a subsystem cannot silently use a library it
# did not declare (the model, for one, sees Eigen and nothing else).
set(DIVCAM_SUBSYSTEMS core model image board remap synth record capture calib rails shm daemon)
foreach(sub IN LISTS DIVCAM_SUBSYSTEMS)
  if(EXISTS ${CMAKE_SOURCE_DIR}/src/${sub}/CMakeLists.txt)
    add_subdirectory(src/${sub})
    list(APPEND DIVCAM_PRESENT ${sub})
  endif()
endforeach()

# libdivcam: everything, for the front ends.
add_library(divcam INTERFACE)
foreach(sub IN LISTS DIVCAM_PRESENT)
  target_link_libraries(divcam INTERFACE divcam_${sub})
endforeach()

add_subdirectory(src/app/divcam)
add_subdirectory(src/app/divcamd)
if(DIVCAM_BENCH)
  add_subdirectory(bench)
endif()

add_subdirectory(tests/support)
foreach(sub IN LISTS DIVCAM_PRESENT)
  if(EXISTS ${CMAKE_SOURCE_DIR}/tests/${sub}/CMakeLists.txt)
    add_subdirectory(tests/${sub})
  endif()
endforeach()
# Tests of the front ends as processes (the tool's CLI, the unit file, divcamd end to end)
# and of the include layering.
foreach(dir cli systemd e2e layering)
  if(EXISTS ${CMAKE_SOURCE_DIR}/tests/${dir}/CMakeLists.txt)
    add_subdirectory(tests/${dir})
  endif()
endforeach()
if(DIVCAM_FUZZ AND EXISTS ${CMAKE_SOURCE_DIR}/fuzz/CMakeLists.txt)
  add_subdirectory(fuzz)
endif()

# FHS places: binaries, the service unit (ExecStart pointing at the installed divcamd), its
# user (sysusers.d) and config folder (tmpfiles.d),
# example configs and the Python consumer (the consumers' library installs from src/shm).
include(GNUInstallDirs)
install(TARGETS divcam-tool divcamd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
file(READ ${CMAKE_SOURCE_DIR}/systemd/divcam@.service unit)
string(REPLACE "/usr/bin/divcamd" "${CMAKE_INSTALL_FULL_BINDIR}/divcamd" unit "${unit}")
file(WRITE ${CMAKE_BINARY_DIR}/systemd/divcam@.service "${unit}")
install(FILES ${CMAKE_BINARY_DIR}/systemd/divcam@.service DESTINATION lib/systemd/system)
install(FILES systemd/sysusers.d/divcam.conf DESTINATION lib/sysusers.d)
install(FILES systemd/tmpfiles.d/divcam.conf DESTINATION lib/tmpfiles.d)
file(GLOB example_configs ${CMAKE_SOURCE_DIR}/config/*.toml)
install(FILES ${example_configs} DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples)
# The Python package's source, for `pip install --no-build-isolation share/divcam/python`.
install(DIRECTORY python/divcam_shm DESTINATION ${CMAKE_INSTALL_DATADIR}/divcam/python
        PATTERN __pycache__ EXCLUDE)
install(FILES python/pyproject.toml python/README.md DESTINATION ${CMAKE_INSTALL_DATADIR}/divcam/python)
