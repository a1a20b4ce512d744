# divcam-bench: every Google Benchmark of the project in one binary (bench/*.cpp).
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(divcam-bench ${sources})
target_link_libraries(divcam-bench PRIVATE divcam benchmark::benchmark benchmark::benchmark_main)
