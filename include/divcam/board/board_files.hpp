// Boards from files: the [board] table of a divcam TOML file and Kalibr's target YAML
// (users already have those), and the --board argument that takes either or a spec
// string.
//
// TOML ([board] table, or the top level of a file without one):
//   style = "kalibr"        # or "standard"
//   rows = 6
//   cols = 6
//   tag_size = 0.088        # metres, edge of the tag's corner square
//   spacing = 0.3           # gap / tag_size
//   family = "tag36h11"     # optional, or "tagStandard41h12"
//   first_id = 0            # optional
//
// Kalibr (e.g. april_6x6.yaml):
//   target_type: 'aprilgrid'
//   tagCols: 6
//   tagRows: 6
//   tagSize: 0.088
//   tagSpacing: 0.3
//   codeOffset: 0           # optional: the first id
#pragma once

#include <filesystem>
#include <string_view>

#include "divcam/board/board.hpp"
#include "divcam/core/toml_reader.hpp"

namespace divcam::board {

// The board keys of one TOML table (unknown keys are left for the caller to reject).
// Throws divcam::Error naming the file, line, key and value.
BoardSpec board_from_toml(TomlTable& table);

// A TOML file's [board] table, or its top level. Throws divcam::Error naming the file.
BoardSpec read_board_toml(const std::filesystem::path& path);

// Kalibr's aprilgrid target YAML. Throws divcam::Error naming the file, the line and the
// key for unreadable YAML, another target_type, a missing or invalid key.
BoardSpec read_kalibr_target(const std::filesystem::path& path);

// `--board`: a file ending in .yaml/.yml (Kalibr) or .toml, otherwise a spec string
// (parse_board_spec).
BoardSpec load_board(std::string_view spec_or_path);

}  // namespace divcam::board
