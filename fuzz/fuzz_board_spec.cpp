// Feeds arbitrary bytes to the board readers, the first byte choosing which: 0 the spec
// string of --board (parse_board_spec), 1 a board TOML file, 2 a Kalibr target YAML file.
// Each returns a board or throws divcam::Error; a board it returns passes validate(), and
// its canonical spec string parses back to it.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "divcam/board/board.hpp"
#include "divcam/board/board_files.hpp"
#include "divcam/core/error.hpp"
#include "input_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace board = divcam::board;
  if (size < 1) return 0;
  const std::uint8_t which = data[0] % 3;
  ++data;
  --size;
  board::BoardSpec spec;
  try {
    if (which == 0) {
      spec = board::parse_board_spec({reinterpret_cast<const char*>(data), size});
    } else {
      const InputFile file(data, size);
      spec = which == 1 ? board::read_board_toml(file.path()) : board::read_kalibr_target(file.path());
    }
  } catch (const divcam::Error&) {
    return 0;
  }
  board::validate(spec);  // a divcam::Error here escapes: a finding
  if (!(board::parse_board_spec(board::format_board_spec(spec)) == spec)) __builtin_trap();
  return 0;
}
