// Thin rail heads. A head is kHeadWidthM of the gauge (rail heads are 65-75 mm wide), so it
// images narrower with depth. Where it is a few pixels wide under the blur, the ridge
// center (midway between the head's two edges) leaves the head's center line, pushed away
// from the side face the camera sees: on renders with 0-1 px of blur by about
// kCenterOffsetPx2 / w px for a head w px wide (0.05 px at 5 px, 0.1-0.15 px at 2-3 px,
// 0.15-0.7 px below 2 px). The meter fits ridge centers only where heads image at least
// kMinHeadPx wide, and the offset that remains there is no noise of independent points:
// it grows along each rail with depth and so turns the rail's line, which the fit's
// residuals cannot show. On two-track renders at 1280x720 each rail's offset moves d by
// 1-8 mm, within about a third of what sigma_m() predicts for it, and the four parts
// largely cancel: the renderer shades every rail alike. Real rails need not: the camera
// sees the gauge faces of some rails and the field faces of others, and wheel flanges
// polish the one, rust dulls the other. So the rails' offsets count as independent, each
// of the size predicted for its head, and are not subtracted.
#pragma once

#include <array>
#include <optional>
#include <span>
#include <vector>

#include "divcam/model/normalization.hpp"
#include "divcam/rails/types.hpp"

namespace divcam::rails {

inline constexpr double kHeadWidthM = 0.07;
inline constexpr double kMinHeadPx = 2.0;
inline constexpr double kCenterOffsetPx2 = 0.3;

// The standard deviation of d (Eq. 28, gauge_m) from these offsets: the root sum of
// squares, over the four rails (`order`: indices into `rails`, across the two tracks), of
// the change of d when every ridge point of that rail alone moves away from the camera by
// kCenterOffsetPx2 / w px, w its head's image width (at least 1 px): kHeadWidthM of its
// track's width there. Away from the camera is away from the ground straight ahead of
// it, which runs down the image from the vanishing point. std::nullopt where d is not
// defined before or after a move.
class ThinHeads {
 public:
  std::optional<double> sigma_m(std::span<const Rail> rails, const std::array<int, 4>& order,
                                const model::Normalization& normalization, double alpha, double gauge_m);

 private:
  std::vector<model::Vec2> x_, shifted_;  // work buffers: one rail's points, before and after the move
};

}  // namespace divcam::rails
