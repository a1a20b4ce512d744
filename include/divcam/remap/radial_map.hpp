// The lens as the remap LUT sees it: a radial map given by its two factors as functions
// of the squared radius in the normalised coordinates of Eq. 1. Any radially symmetric
// model plugs in: the division model (Eq. 3 and its inverse Eq. 6), the iterated model
// (Eq. 34-35), or a model from a test.
#pragma once

#include <cmath>
#include <concepts>
#include <functional>
#include <optional>

#include "divcam/model/types.hpp"

namespace divcam::remap {

struct RadialMap {
  // Distortion xi -> x = xi * distort_factor(|xi|^2) (Eq. 6 for the division model).
  // std::nullopt outside the model's domain.
  std::function<std::optional<double>(double)> distort_factor;
  // Undistortion x -> xi = x * undistort_factor(|x|^2) (Eq. 3 for the division model).
  std::function<std::optional<double>(double)> undistort_factor;
};

template <class Model>
concept RadialModel = requires(const Model& m, double r2) {
  { m.distort_factor(r2) } -> std::convertible_to<std::optional<double>>;
  { m.undistort_factor(r2) } -> std::convertible_to<std::optional<double>>;
};

// Wraps a copy of `model` (e.g. model::DivisionModel).
template <RadialModel Model>
RadialMap radial_map_of(Model model) {
  return {[model](double xi2) -> std::optional<double> { return model.distort_factor(xi2); },
          [model](double x2) -> std::optional<double> { return model.undistort_factor(x2); }};
}

// A radial model that maps points (e.g. model::IteratedDivisionModel, Eq. 34-35): the
// factors are read off the point (r, 0) at radius r = sqrt(r^2).
template <class Model>
concept RadialPointModel = requires(const Model& m, const model::Vec2& p) {
  { m.distort(p) } -> std::convertible_to<std::optional<model::Vec2>>;
  { m.undistort(p) } -> std::convertible_to<std::optional<model::Vec2>>;
};

template <RadialPointModel Model>
  requires(!RadialModel<Model>)
RadialMap radial_map_of(Model model) {
  const auto factor = [](const std::optional<model::Vec2>& image, double r) -> std::optional<double> {
    if (!image) return std::nullopt;
    return image->x() / r;
  };
  // At r = 0 both factors are their limit 1 (every such model is the identity there).
  return {[model, factor](double xi2) -> std::optional<double> {
            if (xi2 == 0) return 1.0;
            const double r = std::sqrt(xi2);
            return factor(model.distort(model::Vec2(r, 0.0)), r);
          },
          [model, factor](double x2) -> std::optional<double> {
            if (x2 == 0) return 1.0;
            const double r = std::sqrt(x2);
            return factor(model.undistort(model::Vec2(r, 0.0)), r);
          }};
}

}  // namespace divcam::remap
