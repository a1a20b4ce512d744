// AprilTag calibration boards: the description (BoardSpec), its CLI string, and the board's
// exact geometry in metric board coordinates, shared by the renderer (synth) and the
// calibration (calib).
//
// Board coordinates (metres, on the board plane z = 0): x to the right, y UP, z out of
// the printed side towards the viewer. The origin is the bottom-left corner of the bottom-
// left tag. Tag (row r, col c) has id first_id + r * cols + c, row 0 at the bottom (as in
// Kalibr's aprilgrid). A tag's `corners` are the corners of the square the AprilTag
// detector reports, in AprilTag's and Kalibr's order: bottom-left, bottom-right, top-right,
// top-left (counter-clockwise in the image of an upright tag).
//
// Two styles:
// - standard: the family's own layout (apriltag_to_image): tag36h11 is a black square of
//   8 cells (1-cell black border around 6x6 data) with the tag corners on its outer edge;
//   tagStandard41h12 has a 5-cell white square inside a black ring with data bits inside
//   and outside; its corners are those of the 5-cell square (black outside, white inside).
//   tag_size is the edge of the corner square (8 resp. 5 cells).
// - kalibr: Kalibr's aprilgrid: the family's code with a 2-cell black border (10 cells for
//   tag36h11, all of it is tag_size) and black squares of side spacing * tag_size in every
//   gap crossing, touching the tags' corners (X-junctions). Only families with a normal
//   (non-reversed) border fit this layout, so tagStandard41h12 is refused.
// In both styles the gap between the corner squares of neighbouring tags is
// spacing * tag_size (Kalibr's tagSpacing).
//
// Board lines: every tag row gives two straight lines (the bottom and top edges of all its
// tags), every column two (left and right edges). `segments` lists where along a line the
// board actually shows a black/white transition (for Kalibr the corner squares continue the
// transition across the gaps, with the dark side flipping), so calibration can sample
// sub-pixel edge points along whole lines.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace divcam::board {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;

enum class BoardStyle : std::uint8_t { standard, kalibr };
enum class TagFamily : std::uint8_t { tag36h11, tagStandard41h12 };

std::string_view name(BoardStyle style);  // "standard", "kalibr"
std::string_view name(TagFamily family);  // "tag36h11", "tagStandard41h12"
std::optional<BoardStyle> parse_board_style(std::string_view text);
std::optional<TagFamily> parse_tag_family(std::string_view text);  // also "36h11", "41h12"

// How many distinct tags (codes) the family has (from the apriltag library).
int family_size(TagFamily family);

struct BoardSpec {
  BoardStyle style = BoardStyle::standard;
  int rows = 4;
  int cols = 6;
  double tag_size = 0.08;  // metres, edge of the tag's corner square
  double spacing = 0.3;    // gap between tags as a fraction of tag_size (Kalibr's tagSpacing)
  TagFamily family = TagFamily::tag36h11;
  int first_id = 0;

  bool operator==(const BoardSpec&) const = default;
};

// Throws divcam::Error naming the offending field and what is allowed: rows, cols >= 1;
// 0 < tag_size <= 10 m; spacing > 0 and large enough that neighbouring tags do not overlap
// (tagStandard41h12 has 2 cells outside its corner square, so spacing >= 0.8); first_id >= 0
// and all ids within the family; kalibr needs tag36h11.
void validate(const BoardSpec& spec);

// "tags:ROWSxCOLS:TAGSIZE:SPACING[:FAMILY[:FIRSTID]]" (standard) and
// "kalibr:ROWSxCOLS:TAGSIZE:SPACING[:FAMILY[:FIRSTID]]"; TAGSIZE in metres.
// Example: "kalibr:6x6:0.088:0.3". Throws divcam::Error saying which part is wrong.
BoardSpec parse_board_spec(std::string_view text);
// The canonical string of a spec; parse_board_spec(format_board_spec(s)) == s.
std::string format_board_spec(const BoardSpec& spec);

// A tag's printed pattern as a square grid of cells, row 0 at the TOP (image order, as the
// apriltag library's bit_y). `corner_offset`/`corner_cells` locate the corner square in it.
struct TagPattern {
  int cells = 0;          // grid side
  int corner_offset = 0;  // first cell of the corner square
  int corner_cells = 0;   // side of the corner square (tag_size / cell size)
  std::vector<std::uint8_t> white;  // cells * cells, row-major, 1 = white

  bool is_white(int cx, int cy) const { return white[static_cast<std::size_t>(cy * cells + cx)] != 0; }
};

// The family's code `id` laid out for the style (codes, bit_x/bit_y, width_at_border,
// total_width, reversed_border of the apriltag family). Throws for an id out of range.
TagPattern tag_pattern(TagFamily family, BoardStyle style, int id);

struct Tag {
  int id = 0;
  int row = 0;  // 0 = bottom row
  int col = 0;  // 0 = left column
  std::array<Vec2, 4> corners;  // bottom-left, bottom-right, top-right, top-left
};

// A black/white transition along a board line, between positions `from` < `to` (metres
// along the line's direction from its `point`).
struct EdgeSegment {
  double from = 0.0;
  double to = 0.0;
  bool dark_on_left = false;  // dark side on the left of `direction` (x right, y up)
};

struct BoardLine {
  enum class Axis : std::uint8_t { row, column };
  Axis axis = Axis::row;  // row lines are horizontal (y constant), column lines vertical
  int index = 0;          // the row (from the bottom) or column (from the left)
  bool far_edge = false;  // row: false = bottom edge, true = top; column: left / right
  Vec2 point;             // a point on the line (the start of the board's extent along it)
  Vec2 direction;         // unit: +x for rows, +y for columns
  Vec3 homogeneous;       // (a, b, d) with a x + b y + d = 0 on the line, (a, b) unit
  std::vector<EdgeSegment> segments;
};

class Board {
 public:
  // Validates the spec (throws divcam::Error).
  explicit Board(const BoardSpec& spec);

  const BoardSpec& spec() const { return spec_; }
  double cell_size() const { return cell_; }  // metres per tag cell
  double gap() const { return gap_; }         // spacing * tag_size
  double pitch() const { return pitch_; }     // tag_size + gap

  const std::vector<Tag>& tags() const { return tags_; }
  const std::vector<BoardLine>& lines() const { return lines_; }
  const TagPattern& pattern(std::size_t tag_index) const { return patterns_[tag_index]; }

  // The printed sheet (white paper with a quiet margin around all dark parts).
  const Vec2& sheet_min() const { return sheet_min_; }
  const Vec2& sheet_max() const { return sheet_max_; }
  bool on_sheet(const Vec2& p) const {
    return p.x() >= sheet_min_.x() && p.x() <= sheet_max_.x() && p.y() >= sheet_min_.y() &&
           p.y() <= sheet_max_.y();
  }
  // True where the sheet is printed black (tag cells, Kalibr corner squares).
  bool is_dark(const Vec2& p) const;
  // How far (metres, at most `limit`) from p along the unit `direction` the print keeps
  // the colour it has just past p: where the next black/white transition lies. Resolved
  // to 1/64 cell; the edge sampling bounds its profiles with it.
  double uniform_run(const Vec2& p, const Vec2& direction, double limit) const;

  // The corner squares of Kalibr boards (empty for standard): min and max corner.
  const std::vector<std::array<Vec2, 2>>& corner_squares() const { return squares_; }

 private:
  bool tag_cell_dark(const Vec2& p) const;
  bool corner_square_dark(const Vec2& p) const;
  void build_lines();

  BoardSpec spec_;
  double cell_ = 0.0;
  double gap_ = 0.0;
  double pitch_ = 0.0;
  std::vector<Tag> tags_;
  std::vector<TagPattern> patterns_;
  std::vector<BoardLine> lines_;
  std::vector<std::array<Vec2, 2>> squares_;
  Vec2 sheet_min_;
  Vec2 sheet_max_;
};

}  // namespace divcam::board
