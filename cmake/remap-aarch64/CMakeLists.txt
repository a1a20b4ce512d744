# The remap library and its tests alone, for a cross build (scripts/test-aarch64): the
# remap's sources and those of the subsystems it uses (the model, the image frames and
# pixel formats), against OpenCV core and imgproc and GoogleTest from Debian's arm64
# multiarch packages. The full build needs far more arm64 packages (libcamera, codecs,
# ...) than the remap, the one subsystem with architecture-specific code, calls for.
cmake_minimum_required(VERSION 3.22)
project(divcam_remap_cross LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
add_compile_options(-Wall -Wextra -Werror)

get_filename_component(root ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(GTest REQUIRED)
find_package(Threads REQUIRED)
# Debian's arm64 OpenCV ships no CMake package (that is libopencv-dev's): its headers are
# the shared /usr/include/opencv4 and the arm64 cvconfig.h, its libraries the arm64 ones.
find_path(OPENCV_ARCH_INCLUDE opencv2/cvconfig.h PATHS /usr/include/${CMAKE_LIBRARY_ARCHITECTURE}/opencv4
          NO_DEFAULT_PATH REQUIRED)
find_library(OPENCV_CORE opencv_core REQUIRED)
find_library(OPENCV_IMGPROC opencv_imgproc REQUIRED)

file(GLOB remap_sources CONFIGURE_DEPENDS ${root}/src/remap/*.cpp ${root}/src/model/*.cpp)
add_library(divcam_remap STATIC ${remap_sources} ${root}/src/image/frame.cpp ${root}/src/image/pixel_format.cpp)
target_include_directories(divcam_remap PUBLIC ${root}/include)
target_include_directories(divcam_remap SYSTEM PUBLIC /usr/include/opencv4 ${OPENCV_ARCH_INCLUDE})
target_link_libraries(divcam_remap PUBLIC Eigen3::Eigen ${OPENCV_CORE} Threads::Threads)

file(GLOB test_sources CONFIGURE_DEPENDS ${root}/tests/remap/*.cpp)
add_executable(test_remap ${test_sources})
target_include_directories(test_remap PRIVATE ${root}/src/remap)
target_compile_definitions(test_remap PRIVATE DIVCAM_SOURCE_DIR="${root}" DIVCAM_BINARY_DIR="${CMAKE_BINARY_DIR}")
target_link_libraries(test_remap PRIVATE divcam_remap ${OPENCV_IMGPROC} GTest::gtest GTest::gtest_main)
