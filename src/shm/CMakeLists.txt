divcam_subsystem(shm DEPS divcam_core divcam_image Threads::Threads)

# libdivcam-shm: the consumers' library for programs outside this tree (the C API of
# shm/consumer.h and the C++ Consumer of shm/consumer.hpp), installed with its headers, a
# pkg-config file and a CMake package (docs/shm-protocol.md, "Consumer SDK"). It is built
# from the consumer's sources and the two image files the C++ header needs, so that it
# pulls in no OpenCV. Its SOVERSION is the shared-memory ABI version: a library of
# another ABI cannot be loaded by a program built against these headers.
file(STRINGS ${PROJECT_SOURCE_DIR}/include/divcam/shm_abi.h abi_line
     REGEX "^#define DIVCAM_SHM_ABI_VERSION [0-9]+u$")
string(REGEX REPLACE ".* ([0-9]+)u$" "\\1" DIVCAM_SHM_ABI_VERSION "${abi_line}")
set(DIVCAM_SHM_ABI_VERSION ${DIVCAM_SHM_ABI_VERSION} PARENT_SCOPE)
include(GNUInstallDirs)
add_library(divcam-shm SHARED consumer.cpp consumer_c.cpp segment.cpp
            ${PROJECT_SOURCE_DIR}/src/image/pixel_format.cpp ${PROJECT_SOURCE_DIR}/src/image/frame.cpp)
add_library(divcam::shm ALIAS divcam-shm)
target_include_directories(divcam-shm PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
                                             $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(divcam-shm PROPERTIES
  EXPORT_NAME shm
  VERSION ${DIVCAM_SHM_ABI_VERSION}.${PROJECT_VERSION}
  SOVERSION ${DIVCAM_SHM_ABI_VERSION}
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

include(CMakePackageConfigHelpers)
install(TARGETS divcam-shm EXPORT divcam-shm-targets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES ${PROJECT_SOURCE_DIR}/include/divcam/shm_abi.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/divcam)
install(FILES ${PROJECT_SOURCE_DIR}/include/divcam/shm/consumer.h ${PROJECT_SOURCE_DIR}/include/divcam/shm/consumer.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/divcam/shm)
install(FILES ${PROJECT_SOURCE_DIR}/include/divcam/image/frame.hpp ${PROJECT_SOURCE_DIR}/include/divcam/image/pixel_format.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/divcam/image)
install(FILES ${PROJECT_SOURCE_DIR}/include/divcam/core/error.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/divcam/core)
set(package_dir ${CMAKE_INSTALL_LIBDIR}/cmake/divcam-shm)
install(EXPORT divcam-shm-targets NAMESPACE divcam:: DESTINATION ${package_dir})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/divcam-shm-config.cmake.in
                              ${CMAKE_BINARY_DIR}/divcam-shm-config.cmake INSTALL_DESTINATION ${package_dir})
# The library's version is the ABI version: a program asking for 2 gets a library of ABI 2.
write_basic_package_version_file(${CMAKE_BINARY_DIR}/divcam-shm-config-version.cmake
                                 VERSION ${DIVCAM_SHM_ABI_VERSION}.${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_BINARY_DIR}/divcam-shm-config.cmake ${CMAKE_BINARY_DIR}/divcam-shm-config-version.cmake
        DESTINATION ${package_dir})
# The .pc names the prefix relative to itself, so it holds wherever the tree is installed
# (cmake --install --prefix).
file(RELATIVE_PATH pc_prefix /${CMAKE_INSTALL_LIBDIR}/pkgconfig /)
string(REGEX REPLACE "/$" "" pc_prefix "${pc_prefix}")
configure_file(${PROJECT_SOURCE_DIR}/cmake/divcam-shm.pc.in ${CMAKE_BINARY_DIR}/divcam-shm.pc @ONLY)
install(FILES ${CMAKE_BINARY_DIR}/divcam-shm.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
