file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(divcam-tool ${sources})
set_target_properties(divcam-tool PROPERTIES OUTPUT_NAME divcam)
target_link_libraries(divcam-tool PRIVATE divcam CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog)
