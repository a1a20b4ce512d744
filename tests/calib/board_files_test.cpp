// Boards from the TOML config and from Kalibr's target YAML: the same board read three
// ways gives the same BoardSpec; bad files are refused naming file, line and key.
#include "divcam/board/board_files.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "divcam/core/error.hpp"

namespace divcam::board {
namespace {

std::filesystem::path write(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::path(DIVCAM_BINARY_DIR) / "board_files_test";
  std::filesystem::create_directories(dir);
  const auto path = dir / name;
  std::ofstream(path) << text;
  return path;
}

void expect_error(const std::function<void()>& load, const std::vector<std::string>& fragments) {
  try {
    load();
    ADD_FAILURE() << "accepted";
  } catch (const Error& e) {
    for (const auto& f : fragments) EXPECT_NE(std::string(e.what()).find(f), std::string::npos) << e.what() << " lacks " << f;
  }
}

// Kalibr's own example target file (kalibr/wiki "Calibration targets").
constexpr const char* kKalibrYaml =
    "target_type: 'aprilgrid' #gridtype\n"
    "tagCols: 6               #number of apriltags\n"
    "tagRows: 5               #number of apriltags\n"
    "tagSize: 0.088           #size of apriltag, edge to edge [m]\n"
    "tagSpacing: 0.3          #ratio of space between tags to tagSize\n"
    "codeOffset: 4            #code offset for the first tag in the aprilboard\n";

TEST(BoardFiles, KalibrYamlTomlAndSpecStringAgree) {
  const BoardSpec yaml = read_kalibr_target(write("april.yaml", kKalibrYaml));
  const BoardSpec toml = read_board_toml(write("board.toml",
                                               "[board]\nstyle = \"kalibr\"\nrows = 5\ncols = 6\n"
                                               "tag_size = 0.088\nspacing = 0.3\nfirst_id = 4\n"));
  const BoardSpec text = parse_board_spec("kalibr:5x6:0.088:0.3:tag36h11:4");
  EXPECT_EQ(yaml, text);
  EXPECT_EQ(toml, text);
  EXPECT_EQ(load_board(write("april.yml", kKalibrYaml).string()), text);
  EXPECT_EQ(load_board("kalibr:5x6:0.088:0.3:tag36h11:4"), text);
}

TEST(BoardFiles, TopLevelTomlAndOptionalKeys) {
  const BoardSpec spec = read_board_toml(write(
      "flat.toml", "style = \"standard\"\nrows = 4\ncols = 6\ntag_size = 0.05\nspacing = 1.0\nfamily = \"tagStandard41h12\"\n"));
  EXPECT_EQ(spec.style, BoardStyle::standard);
  EXPECT_EQ(spec.family, TagFamily::tagStandard41h12);
  EXPECT_EQ(spec.first_id, 0);
  EXPECT_EQ(load_board(write("flat2.toml", "style = \"standard\"\nrows = 4\ncols = 6\ntag_size = 0.05\nspacing = 1.0\nfamily = \"tagStandard41h12\"\n").string()), spec);
}

TEST(BoardFiles, BadTomlNamesFileLineAndKey) {
  expect_error([] { read_board_toml(write("b1.toml", "[board]\nstyle = \"kalibr\"\nrows = 0\ncols = 6\ntag_size = 0.088\nspacing = 0.3\n")); },
               {"b1.toml:3", "board.rows", "0"});
  expect_error([] { read_board_toml(write("b2.toml", "[board]\nstyle = \"chess\"\nrows = 5\ncols = 6\ntag_size = 0.088\nspacing = 0.3\n")); },
               {"b2.toml", "board.style", "chess", "allowed"});
  expect_error([] { read_board_toml(write("b3.toml", "[board]\nstyle = \"kalibr\"\nrows = 5\ncols = 6\nspacing = 0.3\n")); },
               {"b3.toml", "tag_size", "missing"});
  expect_error([] { read_board_toml(write("b4.toml", "[board]\nstyle = \"kalibr\"\nrows = 5\ncols = 6\ntag_size = 0.088\nspacing = 0.3\ntagsize = 1\n")); },
               {"b4.toml", "unknown key", "tagsize"});
  // validate(): Kalibr needs tag36h11.
  expect_error([] { read_board_toml(write("b5.toml", "[board]\nstyle = \"kalibr\"\nrows = 5\ncols = 6\ntag_size = 0.088\nspacing = 0.3\nfamily = \"tagStandard41h12\"\n")); },
               {"b5.toml", "tag36h11"});
  expect_error([] { read_board_toml("/nonexistent/board.toml"); }, {"/nonexistent/board.toml"});
}

TEST(BoardFiles, BadKalibrYamlNamesFileLineAndKey) {
  expect_error([] { read_kalibr_target(write("k1.yaml", "target_type: 'checkerboard'\ntargetCols: 6\n")); },
               {"k1.yaml:1", "target_type", "checkerboard", "aprilgrid"});
  expect_error([] { read_kalibr_target(write("k2.yaml", "target_type: 'aprilgrid'\ntagCols: 6\ntagRows: 5\ntagSize: 0.088\n")); },
               {"k2.yaml", "tagSpacing", "missing"});
  expect_error([] { read_kalibr_target(write("k3.yaml", "target_type: 'aprilgrid'\ntagCols: six\ntagRows: 5\ntagSize: 0.088\ntagSpacing: 0.3\n")); },
               {"k3.yaml:2", "tagCols", "six", "integer"});
  expect_error([] { read_kalibr_target(write("k4.yaml", "target_type: 'aprilgrid'\ntagCols: 6\ntagRows: 5\ntagSize: -1\ntagSpacing: 0.3\n")); },
               {"k4.yaml:4", "tagSize", "-1", "positive"});
  expect_error([] { read_kalibr_target(write("k5.yaml", "target_type: [aprilgrid\n")); }, {"k5.yaml:", "YAML"});
  expect_error([] { read_kalibr_target("/nonexistent/april.yaml"); }, {"/nonexistent/april.yaml"});
}

}  // namespace
}  // namespace divcam::board
