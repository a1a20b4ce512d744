# cmake -DOUTPUT=file.cpp -DINPUTS=function=file.fds,... -P embed_descriptors.cmake
# Writes a C++ source defining, for each input, `std::span<const std::uint8_t>
# divcam::record::function()` returning the file's bytes (the FileDescriptorSets protoc
# writes for the Foxglove schemas, declared in foxglove_descriptors.hpp).
cmake_minimum_required(VERSION 3.22)
set(text "// Generated at build time by src/record/embed_descriptors.cmake from protoc's output.\n")
string(APPEND text "#include \"foxglove_descriptors.hpp\"\n\nnamespace divcam::record {\n")
string(REPLACE "," ";" inputs "${INPUTS}")
list(REMOVE_ITEM inputs "")
foreach(input IN LISTS inputs)
  string(REPLACE "=" ";" pair "${input}")
  list(GET pair 0 function)
  list(GET pair 1 path)
  file(READ "${path}" hex HEX)
  string(REGEX REPLACE "([0-9a-f][0-9a-f])" "0x\\1," bytes "${hex}")
  string(APPEND text "\nstd::span<const std::uint8_t> ${function}() {\n"
         "  static constexpr std::uint8_t bytes[] = {${bytes}};\n"
         "  return bytes;\n}\n")
endforeach()
string(APPEND text "\n}  // namespace divcam::record\n")
file(WRITE "${OUTPUT}" "${text}")
