#include "divcam/model/iterated.hpp"

namespace divcam::model {

IteratedDivisionModel::IteratedDivisionModel(const std::vector<double>& alphas)
    : stages_(alphas.begin(), alphas.end()) {}

std::vector<double> IteratedDivisionModel::alphas() const {
  std::vector<double> out;
  out.reserve(stages_.size());
  for (const auto& stage : stages_) out.push_back(stage.alpha());
  return out;
}

std::optional<Vec2> IteratedDivisionModel::undistort(const Vec2& x) const {
  std::optional<Vec2> current = x;
  for (auto stage = stages_.begin(); current && stage != stages_.end(); ++stage) {
    current = stage->undistort(*current);  // Eq. 34, stage k
  }
  return current;
}

std::optional<Vec2> IteratedDivisionModel::distort(const Vec2& xi) const {
  std::optional<Vec2> current = xi;
  for (auto stage = stages_.rbegin(); current && stage != stages_.rend(); ++stage) {
    current = stage->distort(*current);  // Eq. 35, stage k back to k - 1
  }
  return current;
}

bool IteratedDivisionModel::undistort_is_invertible_at(const Vec2& x) const {
  if (!x.allFinite()) return false;
  std::optional<Vec2> current = x;
  for (const auto& stage : stages_) {
    if (!stage.undistort_is_invertible_at(*current)) return false;
    current = stage.undistort(*current);
    if (!current) return false;
  }
  return true;
}

RadialCoefficients second_order_radial_coefficients(double alpha1, double alpha2) {
  return {alpha1 + alpha2, -alpha1 * alpha2};  // Eq. 37 without its x^6 term
}

}  // namespace divcam::model
