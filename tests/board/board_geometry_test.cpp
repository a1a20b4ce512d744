// Board geometry: tag patterns against the apriltag library's own renderer, tag corners,
// Kalibr corner squares and the board lines' black/white segments against the layout.
#include <apriltag/apriltag.h>
#include <apriltag/common/image_u8.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>

#include "divcam/board/board.hpp"
#include "divcam/board/family.hpp"
#include "divcam/core/error.hpp"

namespace divcam::board {
namespace {

TEST(TagPattern, StandardLayoutEqualsApriltagToImage) {
  std::mt19937_64 rng(4);
  for (auto family : {TagFamily::tag36h11, TagFamily::tagStandard41h12}) {
    auto& fam = const_cast<apriltag_family_t&>(apriltag_family(family));
    std::uniform_int_distribution<int> id(0, family_size(family) - 1);
    for (int i = 0; i < 50; ++i) {
      const int tag = id(rng);
      const TagPattern pattern = tag_pattern(family, BoardStyle::standard, tag);
      std::unique_ptr<image_u8_t, void (*)(image_u8_t*)> reference(apriltag_to_image(&fam, tag),
                                                                    image_u8_destroy);
      ASSERT_EQ(pattern.cells, reference->width);
      for (int y = 0; y < pattern.cells; ++y)
        for (int x = 0; x < pattern.cells; ++x)
          ASSERT_EQ(pattern.is_white(x, y), reference->buf[y * reference->stride + x] != 0)
              << name(family) << " id " << tag << " cell " << x << "," << y;
    }
  }
}

TEST(TagPattern, KalibrIsTheStandardTagWithOneMoreBlackBorderCell) {
  for (int id : {0, 1, 17, 300, 586}) {
    const TagPattern kalibr = tag_pattern(TagFamily::tag36h11, BoardStyle::kalibr, id);
    const TagPattern standard = tag_pattern(TagFamily::tag36h11, BoardStyle::standard, id);
    ASSERT_EQ(kalibr.cells, 10);
    EXPECT_EQ(kalibr.corner_cells, 10);
    EXPECT_EQ(standard.corner_cells, 8);
    for (int y = 0; y < 10; ++y)
      for (int x = 0; x < 10; ++x) {
        const bool outer_ring = x == 0 || y == 0 || x == 9 || y == 9;
        // Inside the new outer black ring sits the stock tag's 8-cell black square.
        const bool expected = outer_ring ? false : standard.is_white(x, y);
        EXPECT_EQ(kalibr.is_white(x, y), expected) << id << " " << x << "," << y;
      }
  }
  EXPECT_THROW(tag_pattern(TagFamily::tag36h11, BoardStyle::kalibr, 587), Error);
}

TEST(Board, TagsSitOnThePitchGridWithIdsFromTheBottomLeft) {
  const Board board(parse_board_spec("tags:3x4:0.1:0.25:tag36h11:7"));
  ASSERT_EQ(board.tags().size(), 12u);
  EXPECT_DOUBLE_EQ(board.pitch(), 0.125);
  EXPECT_DOUBLE_EQ(board.cell_size(), 0.1 / 8);
  for (const Tag& tag : board.tags()) {
    EXPECT_EQ(tag.id, 7 + tag.row * 4 + tag.col);
    EXPECT_NEAR((tag.corners[0] - Vec2(tag.col * 0.125, tag.row * 0.125)).norm(), 0, 1e-15);
    // Counter-clockwise with y up: BL, BR, TR, TL, edges of tag_size.
    for (int k = 0; k < 4; ++k) {
      const Vec2 edge = tag.corners[(k + 1) % 4] - tag.corners[k];
      EXPECT_NEAR(edge.norm(), 0.1, 1e-15);
      const Vec2 next = tag.corners[(k + 2) % 4] - tag.corners[(k + 1) % 4];
      EXPECT_GT(edge.x() * next.y() - edge.y() * next.x(), 0.0);
    }
  }
}

TEST(Board, IsDarkReproducesEveryCellOfEveryPattern) {
  for (const char* text : {"tags:2x3:0.06:0.3", "kalibr:3x2:0.05:0.3", "tags:2x2:0.05:0.9:41h12:100"}) {
    const Board board(parse_board_spec(text));
    const double cell = board.cell_size();
    for (std::size_t i = 0; i < board.tags().size(); ++i) {
      const Tag& tag = board.tags()[i];
      const TagPattern& pattern = board.pattern(i);
      // Cell (cx, cy) counts from the top-left of the pattern grid.
      const Vec2 top_left = tag.corners[3] + Vec2(-1, 1) * (pattern.corner_offset * cell);
      for (int cy = 0; cy < pattern.cells; ++cy)
        for (int cx = 0; cx < pattern.cells; ++cx) {
          const Vec2 center = top_left + Vec2((cx + 0.5) * cell, -(cy + 0.5) * cell);
          EXPECT_EQ(board.is_dark(center), !pattern.is_white(cx, cy)) << text << " tag " << tag.id;
        }
    }
  }
}

TEST(Board, KalibrCornerSquaresFillEveryGapCrossing) {
  const Board board(parse_board_spec("kalibr:2x3:0.08:0.25"));
  const double g = 0.02, p = 0.1;
  ASSERT_EQ(board.corner_squares().size(), 12u);
  for (int i = 0; i <= 2; ++i)
    for (int j = 0; j <= 3; ++j) {
      const Vec2 center(j * p - g / 2, i * p - g / 2);
      EXPECT_TRUE(board.is_dark(center));
      // The squares touch the tags' corners: just outside a square, in a gap, is white.
      if (j < 3) {
        EXPECT_FALSE(board.is_dark(center + Vec2(g, 0)));
      }
      if (i < 2) {
        EXPECT_FALSE(board.is_dark(center + Vec2(0, g)));
      }
    }
  // Paper margin around all dark parts.
  EXPECT_LT(board.sheet_min().x(), -g);
  EXPECT_GT(board.sheet_max().y(), 2 * p - g);
}

TEST(BoardLine, StandardTag36h11LinesHaveOneSegmentPerTagDarkOnTheTagSide) {
  const Board board(parse_board_spec("tags:3x4:0.1:0.3"));
  ASSERT_EQ(board.lines().size(), 2u * 3 + 2u * 4);
  for (const BoardLine& line : board.lines()) {
    const bool row = line.axis == BoardLine::Axis::row;
    ASSERT_EQ(line.segments.size(), row ? 4u : 3u);
    const double offset = line.index * 0.13 + (line.far_edge ? 0.1 : 0.0);
    // The homogeneous line holds both ends of every segment.
    for (std::size_t k = 0; k < line.segments.size(); ++k) {
      const EdgeSegment& s = line.segments[k];
      EXPECT_NEAR(s.to - s.from, 0.1, 1e-12);
      const Vec2 a = line.point + s.from * line.direction;
      EXPECT_NEAR((row ? a.x() : a.y()), k * 0.13, 1e-12);
      EXPECT_NEAR((row ? a.y() : a.x()), offset, 1e-12);
      EXPECT_NEAR(line.homogeneous.dot(Vec3(a.x(), a.y(), 1)), 0.0, 1e-12);
      // Rows: the tag is above (left of +x) the bottom edge. Columns: left of +y is -x, so
      // the tag is on the left of its right edge.
      EXPECT_EQ(s.dark_on_left, row ? !line.far_edge : line.far_edge);
    }
  }
}

TEST(BoardLine, KalibrLinesRunUnbrokenThroughTheCornerSquaresWithAlternatingSides) {
  const Board board(parse_board_spec("kalibr:2x3:0.08:0.25"));
  for (const BoardLine& line : board.lines()) {
    const int count = line.axis == BoardLine::Axis::row ? 3 : 2;
    ASSERT_EQ(line.segments.size(), static_cast<std::size_t>(2 * count + 1));
    const double start = line.segments.front().from;
    EXPECT_NEAR(line.segments.back().to - start, count * 0.08 + (count + 1) * 0.02, 1e-12);
    for (std::size_t k = 0; k + 1 < line.segments.size(); ++k) {
      EXPECT_NEAR(line.segments[k].to, line.segments[k + 1].from, 1e-12);
      EXPECT_NE(line.segments[k].dark_on_left, line.segments[k + 1].dark_on_left);
      const double length = line.segments[k].to - line.segments[k].from;
      EXPECT_NEAR(length, k % 2 == 0 ? 0.02 : 0.08, 1e-12);  // square, tag, square, ...
    }
  }
}

TEST(BoardLine, TagStandard41h12LinesHoldTheInnerSquareEdgesDarkOutside) {
  const Board board(parse_board_spec("tags:2x2:0.05:1:tagStandard41h12"));
  const double cell = 0.01;
  for (const BoardLine& line : board.lines()) {
    const bool row = line.axis == BoardLine::Axis::row;
    int square_edges = 0;
    for (const EdgeSegment& s : line.segments) {
      const Vec2 a = line.point + s.from * line.direction;
      const double along = row ? a.x() : a.y();
      const bool on_square = std::abs(s.to - s.from - 0.05) < 1e-12 &&
                             (std::abs(along) < 1e-12 || std::abs(along - 0.1) < 1e-12);
      if (on_square) {
        ++square_edges;
        EXPECT_EQ(s.dark_on_left, row ? line.far_edge : !line.far_edge);
      } else {
        // Elsewhere only whole cells of the outer data ring, where neighbouring bits differ.
        const double cells = (s.to - s.from) / cell;
        EXPECT_NEAR(cells, std::round(cells), 1e-9);
      }
    }
    EXPECT_EQ(square_edges, 2);
  }
}

// The run to the next transition from a board line: into a Kalibr tag its 2-cell black
// border, out of it the white gap (spacing * tag_size) up to the next tag or corner square;
// and from every point the colour stays constant over the run and changes just after it.
TEST(Board, UniformRunReachesTheNextTransition) {
  const Board board(parse_board_spec("kalibr:3x3:0.1:0.3"));
  const double cell = board.cell_size();
  const double tolerance = cell / 32.0;
  const Vec2 bottom_mid(board.tags()[4].corners[0] + Vec2(4.5 * cell, 0.0));
  const TagPattern& pattern = board.pattern(4);
  int dark_cells = 0;  // up column 4 from the bottom row (row 0 of the pattern is the top)
  while (dark_cells < pattern.cells && !pattern.is_white(4, pattern.cells - 1 - dark_cells)) ++dark_cells;
  ASSERT_GE(dark_cells, 2);
  EXPECT_NEAR(board.uniform_run(bottom_mid, Vec2(0, 1), 20 * cell), dark_cells * cell, tolerance);
  EXPECT_NEAR(board.uniform_run(bottom_mid, Vec2(0, -1), 10 * cell), board.gap(), tolerance);
  EXPECT_DOUBLE_EQ(board.uniform_run(bottom_mid, Vec2(0, -1), 0.5 * cell), 0.5 * cell);  // the limit
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> where(0.0, 3.0 * board.pitch());
  for (int i = 0; i < 200; ++i) {
    const Vec2 p(where(rng), where(rng));
    const Vec2 direction = i % 2 ? Vec2(1, 0) : Vec2(0, -1);
    const double run = board.uniform_run(p, direction, 6.0 * cell);
    const bool dark = board.is_dark(p + 1e-3 * cell * direction);
    for (double t = 2e-3 * cell; t < run - tolerance; t += 0.05 * cell) {
      ASSERT_EQ(board.is_dark(p + t * direction), dark) << i;
    }
    if (run < 6.0 * cell) {
      EXPECT_NE(board.is_dark(p + (run + tolerance) * direction), dark) << i;
    }
  }
}

TEST(DetectionFamily, KalibrWidensTheBorderAndKeepsTheCodes) {
  const auto stock = detection_family(parse_board_spec("tags:1x1:0.1:0.3"));
  const auto kalibr = detection_family(parse_board_spec("kalibr:1x1:0.1:0.3"));
  EXPECT_EQ(stock->width_at_border, 8);
  EXPECT_EQ(kalibr->width_at_border, 10);
  EXPECT_EQ(kalibr->codes, stock->codes);
  for (std::uint32_t i = 0; i < stock->nbits; ++i) EXPECT_EQ(kalibr->bit_x[i], stock->bit_x[i] + 1);
  EXPECT_NE(stock.get(), detection_family(parse_board_spec("tags:1x1:0.1:0.3")).get());
}

}  // namespace
}  // namespace divcam::board
