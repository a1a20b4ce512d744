// BoardSpec: the CLI string tags:/kalibr:ROWSxCOLS:SIZE:SPACING[:FAMILY[:FIRSTID]].
#include <gtest/gtest.h>

#include <random>
#include <string>

#include "divcam/board/board.hpp"
#include "divcam/core/error.hpp"

namespace divcam::board {
namespace {

std::string error_of(const std::string& text) {
  try {
    parse_board_spec(text);
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(BoardSpec, ParsesAllFields) {
  const BoardSpec spec = parse_board_spec("kalibr:6x7:0.088:0.3:tag36h11:12");
  EXPECT_EQ(spec.style, BoardStyle::kalibr);
  EXPECT_EQ(spec.rows, 6);
  EXPECT_EQ(spec.cols, 7);
  EXPECT_DOUBLE_EQ(spec.tag_size, 0.088);
  EXPECT_DOUBLE_EQ(spec.spacing, 0.3);
  EXPECT_EQ(spec.family, TagFamily::tag36h11);
  EXPECT_EQ(spec.first_id, 12);
  const BoardSpec short_form = parse_board_spec("tags:2x3:0.05:0.25");
  EXPECT_EQ(short_form.style, BoardStyle::standard);
  EXPECT_EQ(short_form.family, TagFamily::tag36h11);
  EXPECT_EQ(short_form.first_id, 0);
  EXPECT_EQ(parse_board_spec("tags:2x3:0.05:0.9:tagStandard41h12").family, TagFamily::tagStandard41h12);
}

TEST(BoardSpec, FormatThenParseRoundTripsRandomSpecs) {
  std::mt19937_64 rng(3);
  std::uniform_int_distribution<int> grid(1, 12), id(0, 400);
  std::uniform_real_distribution<double> size(0.001, 2.0), spacing(0.01, 3.0);
  for (int i = 0; i < 500; ++i) {
    BoardSpec spec;
    spec.style = i % 3 == 0 ? BoardStyle::kalibr : BoardStyle::standard;
    spec.family = spec.style == BoardStyle::standard && i % 2 ? TagFamily::tagStandard41h12 : TagFamily::tag36h11;
    spec.rows = grid(rng);
    spec.cols = grid(rng);
    spec.tag_size = size(rng);
    spec.spacing = spacing(rng) + (spec.family == TagFamily::tagStandard41h12 ? 0.8 : 0.0);
    spec.first_id = id(rng) % (family_size(spec.family) - spec.rows * spec.cols);
    const std::string text = format_board_spec(spec);
    EXPECT_EQ(parse_board_spec(text), spec) << text;
  }
}

TEST(BoardSpec, ErrorsNameTheBadPart) {
  EXPECT_NE(error_of("grid:4x6:0.08:0.3").find("must start with 'tags:'"), std::string::npos);
  EXPECT_NE(error_of("").find("must start with"), std::string::npos);
  EXPECT_NE(error_of("tags:4x6:0.08").find("has 3 ':'-separated fields"), std::string::npos);
  EXPECT_NE(error_of("tags:4x6:0.08:0.3:tag36h11:0:9").find("has 7"), std::string::npos);
  EXPECT_NE(error_of("tags:4by6:0.08:0.3").find("grid '4by6'"), std::string::npos);
  EXPECT_NE(error_of("tags:0x6:0.08:0.3").find("grid '0x6'"), std::string::npos);
  EXPECT_NE(error_of("tags:4x6x2:0.08:0.3").find("ROWSxCOLS"), std::string::npos);
  EXPECT_NE(error_of("tags:4x6:-1:0.3").find("tag size '-1'"), std::string::npos);
  EXPECT_NE(error_of("tags:4x6:nan:0.3").find("tag size 'nan'"), std::string::npos);
  EXPECT_NE(error_of("tags:4x6:20:0.3").find("(0, 10] metres"), std::string::npos);
  EXPECT_NE(error_of("tags:4x6:0.08:0").find("spacing '0'"), std::string::npos);
  EXPECT_NE(error_of("tags:4x6:0.08:0.3cm").find("spacing '0.3cm'"), std::string::npos);
  EXPECT_NE(error_of("tags:4x6:0.08:0.3:tag25h9").find("unknown tag family 'tag25h9'"), std::string::npos);
  EXPECT_NE(error_of("tags:4x6:0.08:0.3:tag36h11:-3").find("first id '-3'"), std::string::npos);
  EXPECT_NE(error_of("tags:4x6:0.08:0.3:tag36h11:580").find("ids 580..603 do not fit tag36h11"),
            std::string::npos);
  EXPECT_NE(error_of("kalibr:4x6:0.08:0.3:tagStandard41h12").find("Kalibr's aprilgrid needs tag36h11"),
            std::string::npos);
  // tagStandard41h12 has two possibly dark cell rings outside its 5-cell corner square.
  EXPECT_NE(error_of("tags:4x6:0.08:0.5:41h12").find("must be in [0.8, 10]"), std::string::npos);
}

TEST(BoardSpec, NamesRoundTrip) {
  for (auto family : {TagFamily::tag36h11, TagFamily::tagStandard41h12})
    EXPECT_EQ(parse_tag_family(name(family)), family);
  for (auto style : {BoardStyle::standard, BoardStyle::kalibr}) EXPECT_EQ(parse_board_style(name(style)), style);
  EXPECT_FALSE(parse_tag_family("tag16h5").has_value());
  EXPECT_EQ(family_size(TagFamily::tag36h11), 587);
  EXPECT_EQ(family_size(TagFamily::tagStandard41h12), 2115);
}

}  // namespace
}  // namespace divcam::board
