#include "divcam/board/family.hpp"

#include <apriltag/tag36h11.h>
#include <apriltag/tagStandard41h12.h>

#include <string>
#include <vector>

namespace divcam::board {
namespace {

struct FamilyDeleter {
  void (*destroy)(apriltag_family_t*);
  void operator()(apriltag_family_t* family) const { destroy(family); }
};
using FamilyPtr = std::unique_ptr<apriltag_family_t, FamilyDeleter>;

// Owns the arrays a run-time family points to (the codes stay in the stock family).
struct OwnedFamily {
  apriltag_family_t family{};
  std::vector<std::uint32_t> bit_x;
  std::vector<std::uint32_t> bit_y;
  std::string name;
};

}  // namespace

const apriltag_family_t& apriltag_family(TagFamily family) {
  static const FamilyPtr tag36h11{tag36h11_create(), {tag36h11_destroy}};
  static const FamilyPtr tag41h12{tagStandard41h12_create(), {tagStandard41h12_destroy}};
  return family == TagFamily::tag36h11 ? *tag36h11 : *tag41h12;
}

std::shared_ptr<apriltag_family_t> detection_family(const BoardSpec& spec) {
  validate(spec);
  const apriltag_family_t& stock = apriltag_family(spec.family);
  auto owned = std::make_shared<OwnedFamily>();
  owned->family = stock;
  owned->family.impl = nullptr;
  owned->bit_x.assign(stock.bit_x, stock.bit_x + stock.nbits);
  owned->bit_y.assign(stock.bit_y, stock.bit_y + stock.nbits);
  owned->name = stock.name;
  if (spec.style == BoardStyle::kalibr) {
    // One more border cell on each side: the data moves in by one cell and the detected
    // square (the outer edge of the black border) grows by two cells.
    for (auto& x : owned->bit_x) ++x;
    for (auto& y : owned->bit_y) ++y;
    owned->family.width_at_border = stock.width_at_border + 2;
    owned->family.total_width = stock.total_width + 2;
  }
  owned->family.bit_x = owned->bit_x.data();
  owned->family.bit_y = owned->bit_y.data();
  owned->family.name = owned->name.data();
  return {owned, &owned->family};
}

}  // namespace divcam::board
