#include "head_widths.hpp"

#include <algorithm>
#include <cstddef>

#include "divcam/core/median.hpp"

namespace divcam::rails {

void HeadWidths::set_reference(const Rail& left, const Rail& right) {
  reference_.clear();
  for (const Rail* rail : {&left, &right})
    for (std::size_t i = 0; i < rail->points_px.size() && i < rail->widths_px.size(); ++i)
      reference_.emplace_back(rail->points_px[i].y(), rail->widths_px[i]);
  std::sort(reference_.begin(), reference_.end());
}

std::optional<double> HeadWidths::ratio(const Rail& rail) {
  ratios_.clear();
  for (std::size_t i = 0; i < rail.points_px.size() && i < rail.widths_px.size(); ++i) {
    const double row = rail.points_px[i].y();
    auto at = std::lower_bound(reference_.begin(), reference_.end(), std::pair<double, float>(row - kRowWindowPx, 0.0f));
    near_.clear();
    for (; at != reference_.end() && at->first <= row + kRowWindowPx; ++at) near_.push_back(at->second);
    if (near_.size() < 3) continue;
    const float own = upper_median(near_);
    if (own > 0.0f) ratios_.push_back(rail.widths_px[i] / own);
  }
  if (ratios_.size() < kMinPoints) return std::nullopt;
  return upper_median(ratios_);
}

}  // namespace divcam::rails
