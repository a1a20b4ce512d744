divcam_subsystem(record DEPS divcam_core divcam_image nlohmann_json::nlohmann_json PRIVATE_DEPS spdlog::spdlog)

# The Foxglove schemas' FileDescriptorSets (the images and the camera calibration), compiled by protoc (Debian's
# protobuf-compiler; libprotobuf-dev ships google/protobuf/timestamp.proto) and embedded
# as bytes: divcam writes and reads the protobuf wire format itself.
find_program(DIVCAM_PROTOC protoc REQUIRED)
find_path(DIVCAM_PROTOBUF_INCLUDE google/protobuf/timestamp.proto REQUIRED)
set(proto_dir ${CMAKE_CURRENT_SOURCE_DIR}/proto)
set(embedded ${CMAKE_CURRENT_BINARY_DIR}/foxglove_descriptors.cpp)
set(inputs "")
set(sets "")
foreach(pair IN ITEMS raw_image_descriptor_set:RawImage compressed_image_descriptor_set:CompressedImage
                      camera_calibration_descriptor_set:CameraCalibration)
  string(REPLACE ":" ";" pair ${pair})
  list(GET pair 0 function)
  list(GET pair 1 message)
  set(set_file ${CMAKE_CURRENT_BINARY_DIR}/${message}.fds)
  add_custom_command(
    OUTPUT ${set_file}
    COMMAND ${DIVCAM_PROTOC} --include_imports --descriptor_set_out=${set_file}
            -I ${proto_dir} -I ${DIVCAM_PROTOBUF_INCLUDE} foxglove/${message}.proto
    DEPENDS ${proto_dir}/foxglove/${message}.proto
    COMMENT "protoc: the FileDescriptorSet of foxglove.${message}"
    VERBATIM)
  string(APPEND inputs "${function}=${set_file},")
  list(APPEND sets ${set_file})
endforeach()
add_custom_command(
  OUTPUT ${embedded}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${embedded} -DINPUTS=${inputs} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_descriptors.cmake
  DEPENDS ${sets} ${CMAKE_CURRENT_SOURCE_DIR}/embed_descriptors.cmake
  COMMENT "Embedding the Foxglove FileDescriptorSets"
  VERBATIM)
target_sources(divcam_record PRIVATE ${embedded})

# Compressed chunks of other writers: zstd (libzstd-dev) and lz4 (liblz4-dev).
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
target_link_libraries(divcam_record PRIVATE PkgConfig::ZSTD PkgConfig::LZ4)
