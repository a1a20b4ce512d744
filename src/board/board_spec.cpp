// BoardSpec: names, validation and the CLI string tags:/kalibr:ROWSxCOLS:SIZE:SPACING[...].
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <vector>

#include "divcam/board/board.hpp"
#include "divcam/board/family.hpp"
#include "divcam/core/error.hpp"

namespace divcam::board {
namespace {

constexpr std::string_view kSpecForm = "tags|kalibr:ROWSxCOLS:TAGSIZE:SPACING[:FAMILY[:FIRSTID]]";

bool iequals(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
         });
}

template <typename T>
std::optional<T> parse_number(std::string_view text) {
  T value{};
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return value;
}

std::vector<std::string_view> split(std::string_view text, char separator) {
  std::vector<std::string_view> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t end = text.find(separator, start);
    parts.push_back(text.substr(start, end == std::string_view::npos ? end : end - start));
    if (end == std::string_view::npos) return parts;
    start = end + 1;
  }
}

std::string shortest(double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return {buffer, result.ptr};
}

}  // namespace

std::string_view name(BoardStyle style) { return style == BoardStyle::standard ? "standard" : "kalibr"; }

std::string_view name(TagFamily family) {
  return family == TagFamily::tag36h11 ? "tag36h11" : "tagStandard41h12";
}

std::optional<BoardStyle> parse_board_style(std::string_view text) {
  if (iequals(text, "standard")) return BoardStyle::standard;
  if (iequals(text, "kalibr")) return BoardStyle::kalibr;
  return std::nullopt;
}

std::optional<TagFamily> parse_tag_family(std::string_view text) {
  if (iequals(text, "tag36h11") || iequals(text, "36h11") || iequals(text, "t36h11"))
    return TagFamily::tag36h11;
  if (iequals(text, "tagStandard41h12") || iequals(text, "41h12")) return TagFamily::tagStandard41h12;
  return std::nullopt;
}

int family_size(TagFamily family) { return static_cast<int>(apriltag_family(family).ncodes); }

void validate(const BoardSpec& spec) {
  if (spec.rows < 1 || spec.cols < 1)
    throw Error("board grid " + std::to_string(spec.rows) + "x" + std::to_string(spec.cols) +
                ": rows and cols must be at least 1");
  if (!(spec.tag_size > 0.0 && spec.tag_size <= 10.0))
    throw Error("board tag size " + shortest(spec.tag_size) + " m: must be in (0, 10] metres");
  if (spec.style == BoardStyle::kalibr && spec.family != TagFamily::tag36h11)
    throw Error("Kalibr's aprilgrid needs tag36h11 (a 2-cell black border around the code); " +
                std::string(name(spec.family)) + " has data bits outside its border");
  const apriltag_family_t& family = apriltag_family(spec.family);
  // Cells outside the corner square that can be dark (tagStandard41h12's black ring and
  // outer data ring) must not reach into the neighbouring tag.
  const int outside_dark = family.reversed_border ? (family.total_width - family.width_at_border) / 2 : 0;
  const double min_spacing = 2.0 * outside_dark / family.width_at_border;
  if (!(spec.spacing > 0.0 && spec.spacing >= min_spacing && spec.spacing <= 10.0))
    throw Error("board spacing " + shortest(spec.spacing) + ": must be in " +
                (min_spacing > 0 ? "[" + shortest(min_spacing) : std::string("(0")) +
                ", 10] (gap / tag size) for " + std::string(name(spec.family)));
  const long long ids = static_cast<long long>(spec.rows) * spec.cols;
  if (spec.first_id < 0 || spec.first_id + ids > family.ncodes)
    throw Error("board ids " + std::to_string(spec.first_id) + ".." +
                std::to_string(spec.first_id + ids - 1) + " do not fit " +
                std::string(name(spec.family)) + ", which has ids 0.." +
                std::to_string(family.ncodes - 1));
}

BoardSpec parse_board_spec(std::string_view text) {
  const std::string quoted = "board spec '" + std::string(text) + "': ";
  const auto parts = split(text, ':');
  BoardSpec spec;
  if (iequals(parts[0], "tags")) {
    spec.style = BoardStyle::standard;
  } else if (iequals(parts[0], "kalibr")) {
    spec.style = BoardStyle::kalibr;
  } else {
    throw Error(quoted + "must start with 'tags:' (standard layout) or 'kalibr:' (Kalibr aprilgrid), form " +
                std::string(kSpecForm) + ", e.g. tags:4x6:0.08:0.3");
  }
  if (parts.size() < 4 || parts.size() > 6)
    throw Error(quoted + "has " + std::to_string(parts.size()) + " ':'-separated fields, expected 4 to 6: " +
                std::string(kSpecForm));
  const auto grid = split(parts[1], 'x');
  const auto rows = grid.size() == 2 ? parse_number<int>(grid[0]) : std::nullopt;
  const auto cols = grid.size() == 2 ? parse_number<int>(grid[1]) : std::nullopt;
  if (!rows || !cols || *rows < 1 || *cols < 1)
    throw Error(quoted + "grid '" + std::string(parts[1]) + "' must be ROWSxCOLS with positive integers, e.g. 4x6");
  spec.rows = *rows;
  spec.cols = *cols;
  const auto size = parse_number<double>(parts[2]);
  if (!size || !(*size > 0.0))
    throw Error(quoted + "tag size '" + std::string(parts[2]) + "' must be a positive number of metres, e.g. 0.08");
  spec.tag_size = *size;
  const auto spacing = parse_number<double>(parts[3]);
  if (!spacing || !(*spacing > 0.0))
    throw Error(quoted + "spacing '" + std::string(parts[3]) +
                "' must be a positive number (gap between tags / tag size), e.g. 0.3");
  spec.spacing = *spacing;
  if (parts.size() > 4) {
    const auto family = parse_tag_family(parts[4]);
    if (!family)
      throw Error(quoted + "unknown tag family '" + std::string(parts[4]) + "' (allowed: tag36h11, tagStandard41h12)");
    spec.family = *family;
  }
  if (parts.size() > 5) {
    const auto first = parse_number<int>(parts[5]);
    if (!first || *first < 0)
      throw Error(quoted + "first id '" + std::string(parts[5]) + "' must be a non-negative integer");
    spec.first_id = *first;
  }
  try {
    validate(spec);
  } catch (const Error& e) {
    throw Error(quoted + e.what());
  }
  return spec;
}

std::string format_board_spec(const BoardSpec& spec) {
  return std::string(spec.style == BoardStyle::standard ? "tags" : "kalibr") + ":" +
         std::to_string(spec.rows) + "x" + std::to_string(spec.cols) + ":" + shortest(spec.tag_size) +
         ":" + shortest(spec.spacing) + ":" + std::string(name(spec.family)) + ":" +
         std::to_string(spec.first_id);
}

}  // namespace divcam::board
