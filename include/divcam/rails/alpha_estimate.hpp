// alpha from the straight scene lines of one distorted frame, for a camera without a
// calibration (beyond the paper). Every straight scene line images to a circle with
// |m|^2 - r^2 = 1/alpha (Eq. 8-10): with the right alpha the constrained fits of Eq. 29,
// which impose exactly that, leave only the noise, with a wrong one they leave the bend
// that alpha does not explain. The rails, the sleepers' edges and any other straight
// edge on the ground all serve.
//
//   1. Each line k alone: alpha_k minimising its points' squared distances to the best
//      arc of Eq. 29, C_k(alpha), with the variance 2 s_k^2 / C_k'' (s_k^2 = C_k / (n_k - 3)),
//      large for lines through the center or short ones, which carry little bend.
//   2. The lines combined. The points along one line are not independent (their
//      residuals are correlated, and a line may be wrong as a whole, e.g. a sleeper edge
//      merged with its neighbour, a ridge center biased where the rail head narrows), the
//      lines are: a random-effects mean with weights 1 / (sigma_k^2 + tau^2), tau^2 the
//      scatter beyond the sigma_k (DerSimonian-Laird), sigma its standard error; a line
//      more than 3 sqrt(sigma_k^2 + tau^2) off is dropped, one at a time.
//   3. The lines are gathered again (Hough of Eq. 32 and fits of Eq. 29) at the new
//      alpha, from alpha = 0, until alpha settles: the gates of the search keep the points
//      near the arcs of the current alpha, and these grow towards the true arcs.
#pragma once

#include <cstddef>
#include <optional>
#include <span>

#include <opencv2/core.hpp>

#include "divcam/model/normalization.hpp"
#include "divcam/rails/rail_meter.hpp"

namespace divcam::rails {

struct AlphaEstimateOptions {
  double min_alpha = -0.8;  // the range searched; clipped so that the corners stay inside C_alpha
  double max_alpha = 0.3;
  int max_rounds = 8;             // of gathering and combining
  int min_lines = 3;              // fewer usable lines are an error
  double min_extent_px = 120.0;   // shorter arcs carry little bend
  RailMeterOptions meter;         // ridges, Hough and fit settings of the search
};

struct AlphaEstimate {
  double alpha = 0.0;
  double sigma = 0.0;        // standard deviation (step 2)
  int lines = 0;             // the lines used (after dropping outliers)
  int rounds = 0;            // of step 3 (for several frames: the most any frame took)
  int frames = 1;            // the frames used
  std::size_t points = 0;    // their points
  double rms_px = 0.0;       // the points' distance to their arcs at alpha
};

// Throws divcam::Error when the frame shows fewer than min_lines usable straight lines.
AlphaEstimate estimate_alpha(const cv::Mat& grey_distorted_frame, const model::Normalization& normalization,
                             const AlphaEstimateOptions& options = {});

// alpha from several frames of one lens (e.g. spread over a video): each frame alone as
// above, then the frames combined as the lines of one frame are (step 2), so that what
// one frame's lines get wrong together (a curve of the track, a lens beyond the model)
// shows as scatter between frames and widens sigma. `lines`, `points` and `rms_px` sum
// or pool over the frames used. Throws divcam::Error when no frame has min_lines usable
// lines.
AlphaEstimate estimate_alpha(std::span<const cv::Mat> grey_distorted_frames, const model::Normalization& normalization,
                             const AlphaEstimateOptions& options = {});

// The part of sigma_d that an uncertain alpha adds: the four rails of an ok measurement
// made with `alpha` refitted (Eq. 29, same points) at alpha +- alpha_sigma, and half the
// difference of their distances (Eq. 28). std::nullopt unless both are real distances.
std::optional<double> distance_sigma_from_alpha(const Measurement& measurement,
                                                const model::Normalization& normalization, double alpha,
                                                double alpha_sigma, double gauge_m);

}  // namespace divcam::rails
