file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(divcamd ${sources})
target_link_libraries(divcamd PRIVATE divcam CLI11::CLI11)
