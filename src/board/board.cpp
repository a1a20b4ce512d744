// Board geometry: tag patterns from the apriltag family data, tag corners, Kalibr corner
// squares, and the straight board lines with their black/white segments.
#include "divcam/board/board.hpp"

#include <algorithm>
#include <cmath>

#include "divcam/board/family.hpp"
#include "divcam/core/error.hpp"

namespace divcam::board {

TagPattern tag_pattern(TagFamily family_name, BoardStyle style, int id) {
  const apriltag_family_t& family = apriltag_family(family_name);
  if (id < 0 || id >= static_cast<int>(family.ncodes))
    throw Error("tag id " + std::to_string(id) + " is not in " + std::string(name(family_name)) +
                " (ids 0.." + std::to_string(family.ncodes - 1) + ")");
  TagPattern pattern;
  int data_offset = 0;  // where the family's bit_x/bit_y origin (the border square) sits
  if (style == BoardStyle::standard) {
    // As apriltag_to_image draws it: a 1-cell white ring (outside the black border, or for
    // a reversed border just inside the corner square), black elsewhere, then the bits.
    pattern.cells = family.total_width;
    pattern.corner_cells = family.width_at_border;
    pattern.corner_offset = (family.total_width - family.width_at_border) / 2;
    data_offset = pattern.corner_offset;
    pattern.white.assign(static_cast<std::size_t>(pattern.cells * pattern.cells), 0);
    const int ring = family.width_at_border + (family.reversed_border ? 0 : 2);
    const int lo = (family.total_width - ring) / 2;
    const int hi = lo + ring - 1;
    for (int y = 0; y < pattern.cells; ++y)
      for (int x = 0; x < pattern.cells; ++x) {
        const bool inside = x >= lo && x <= hi && y >= lo && y <= hi;
        const bool on_ring = inside && (x == lo || x == hi || y == lo || y == hi);
        if (on_ring) pattern.white[static_cast<std::size_t>(y * pattern.cells + x)] = 1;
      }
  } else {
    // Kalibr: the code inside a 2-cell black border; the whole square is the tag.
    if (family.reversed_border)
      throw Error(std::string(name(family_name)) + " has a reversed border and no Kalibr layout");
    pattern.cells = family.width_at_border + 2;
    pattern.corner_cells = pattern.cells;
    pattern.corner_offset = 0;
    data_offset = 1;
    pattern.white.assign(static_cast<std::size_t>(pattern.cells * pattern.cells), 0);
  }
  const std::uint64_t code = family.codes[id];
  for (std::uint32_t i = 0; i < family.nbits; ++i) {
    // The apriltag library's bit order: bit i is bit (nbits - 1 - i) of the code.
    if ((code >> (family.nbits - 1 - i)) & 1u) {
      const int x = static_cast<int>(family.bit_x[i]) + data_offset;
      const int y = static_cast<int>(family.bit_y[i]) + data_offset;
      pattern.white[static_cast<std::size_t>(y * pattern.cells + x)] = 1;
    }
  }
  return pattern;
}

Board::Board(const BoardSpec& spec) : spec_(spec) {
  validate(spec_);
  gap_ = spec_.spacing * spec_.tag_size;
  pitch_ = spec_.tag_size + gap_;
  for (int row = 0; row < spec_.rows; ++row)
    for (int col = 0; col < spec_.cols; ++col) {
      Tag tag;
      tag.id = spec_.first_id + row * spec_.cols + col;
      tag.row = row;
      tag.col = col;
      const Vec2 bl(col * pitch_, row * pitch_);
      const double t = spec_.tag_size;
      tag.corners = {bl, bl + Vec2(t, 0), bl + Vec2(t, t), bl + Vec2(0, t)};
      tags_.push_back(tag);
      patterns_.push_back(tag_pattern(spec_.family, spec_.style, tag.id));
    }
  const TagPattern& first = patterns_.front();
  cell_ = spec_.tag_size / first.corner_cells;

  // The extent of everything that can be dark, then a quiet margin of white paper.
  Vec2 dark_min(-first.corner_offset * cell_, -first.corner_offset * cell_);
  Vec2 dark_max = Vec2((spec_.cols - 1) * pitch_, (spec_.rows - 1) * pitch_) +
                  Vec2::Constant(spec_.tag_size + first.corner_offset * cell_);
  if (spec_.style == BoardStyle::kalibr) {
    for (int i = 0; i <= spec_.rows; ++i)
      for (int j = 0; j <= spec_.cols; ++j) {
        const Vec2 max(j * pitch_, i * pitch_);
        squares_.push_back({max - Vec2::Constant(gap_), max});
      }
    dark_min -= Vec2::Constant(gap_);
    dark_max += Vec2::Constant(gap_);
  }
  const double margin = std::max(gap_, 2.0 * cell_);
  sheet_min_ = dark_min - Vec2::Constant(margin);
  sheet_max_ = dark_max + Vec2::Constant(margin);
  build_lines();
}

bool Board::tag_cell_dark(const Vec2& p) const {
  // The tag whose pitch cell (its square plus half the gap around it) holds p: validate()
  // keeps every dark cell of a tag inside it.
  const int col = static_cast<int>(std::floor((p.x() + 0.5 * gap_) / pitch_));
  const int row = static_cast<int>(std::floor((p.y() + 0.5 * gap_) / pitch_));
  if (col < 0 || col >= spec_.cols || row < 0 || row >= spec_.rows) return false;
  const TagPattern& pattern = patterns_[static_cast<std::size_t>(row * spec_.cols + col)];
  const double left = col * pitch_;
  const double top = row * pitch_ + spec_.tag_size;
  const int cx = static_cast<int>(std::floor((p.x() - left) / cell_)) + pattern.corner_offset;
  const int cy = static_cast<int>(std::floor((top - p.y()) / cell_)) + pattern.corner_offset;
  if (cx < 0 || cx >= pattern.cells || cy < 0 || cy >= pattern.cells) return false;
  return !pattern.is_white(cx, cy);
}

bool Board::corner_square_dark(const Vec2& p) const {
  if (squares_.empty()) return false;
  // Square (i, j) spans [j pitch - gap, j pitch] x [i pitch - gap, i pitch].
  const double u = p.x() + gap_;
  const double v = p.y() + gap_;
  const double j = std::floor(u / pitch_);
  const double i = std::floor(v / pitch_);
  return j >= 0 && j <= spec_.cols && i >= 0 && i <= spec_.rows && u - j * pitch_ <= gap_ &&
         v - i * pitch_ <= gap_;
}

bool Board::is_dark(const Vec2& p) const { return tag_cell_dark(p) || corner_square_dark(p); }

double Board::uniform_run(const Vec2& p, const Vec2& direction, double limit) const {
  // Steps of a quarter cell (no black or white region of a board is narrower), then
  // bisection of the step where the colour changes.
  const double step = cell_ / 4.0;
  const bool dark = is_dark(p + 1e-3 * cell_ * direction);
  for (double lo = 0.0; lo < limit; lo += step) {
    const double end = std::min(lo + step, limit);
    if (is_dark(p + end * direction) == dark) continue;
    double hi = end;
    while (hi - lo > cell_ / 32.0) {
      const double mid = 0.5 * (lo + hi);
      (is_dark(p + mid * direction) == dark ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  }
  return limit;
}

void Board::build_lines() {
  // Positions along a line where the colour on either side can change: every cell edge of
  // every tag and every corner-square edge. Between two of them the colours are constant.
  const TagPattern& first = patterns_.front();
  auto breakpoints = [&](int count, double sheet_lo, double sheet_hi) {
    std::vector<double> at{sheet_lo, sheet_hi};
    for (int k = 0; k < count; ++k)
      for (int c = -first.corner_offset; c <= first.cells - first.corner_offset; ++c)
        at.push_back(k * pitch_ + c * cell_);
    if (!squares_.empty())
      for (int k = 0; k <= count; ++k) {
        at.push_back(k * pitch_ - gap_);
        at.push_back(k * pitch_);
      }
    std::sort(at.begin(), at.end());
    at.erase(std::remove_if(at.begin(), at.end(), [&](double s) { return s < sheet_lo || s > sheet_hi; }),
             at.end());
    return at;
  };
  const double probe = 1e-3 * cell_;
  auto add_line = [&](BoardLine::Axis axis, int index, bool far_edge) {
    BoardLine line;
    line.axis = axis;
    line.index = index;
    line.far_edge = far_edge;
    const double offset = index * pitch_ + (far_edge ? spec_.tag_size : 0.0);
    const bool row = axis == BoardLine::Axis::row;
    line.point = row ? Vec2(sheet_min_.x(), offset) : Vec2(offset, sheet_min_.y());
    line.direction = row ? Vec2(1, 0) : Vec2(0, 1);
    const Vec2 left_normal(-line.direction.y(), line.direction.x());
    line.homogeneous = Vec3(left_normal.x(), left_normal.y(), -left_normal.dot(line.point));
    const double lo = row ? sheet_min_.x() : sheet_min_.y();
    const double hi = row ? sheet_max_.x() : sheet_max_.y();
    const auto at = breakpoints(row ? spec_.cols : spec_.rows, lo, hi);
    for (std::size_t k = 0; k + 1 < at.size(); ++k) {
      if (at[k + 1] - at[k] < probe) continue;
      const Vec2 mid = line.point + (0.5 * (at[k] + at[k + 1]) - lo) * line.direction;
      const bool dark_left = is_dark(mid + probe * left_normal);
      const bool dark_right = is_dark(mid - probe * left_normal);
      if (dark_left == dark_right) continue;
      const double from = at[k] - lo;
      const double to = at[k + 1] - lo;
      if (!line.segments.empty() && line.segments.back().dark_on_left == dark_left &&
          std::abs(line.segments.back().to - from) < probe) {
        line.segments.back().to = to;
      } else {
        line.segments.push_back({from, to, dark_left});
      }
    }
    lines_.push_back(std::move(line));
  };
  for (int r = 0; r < spec_.rows; ++r) {
    add_line(BoardLine::Axis::row, r, false);
    add_line(BoardLine::Axis::row, r, true);
  }
  for (int c = 0; c < spec_.cols; ++c) {
    add_line(BoardLine::Axis::column, c, false);
    add_line(BoardLine::Axis::column, c, true);
  }
}

}  // namespace divcam::board
