#include "divcam/calib/tag_detector.hpp"

#include <algorithm>
#include <map>
#include <opencv2/imgproc.hpp>

#include "divcam/board/family.hpp"
#include "divcam/core/error.hpp"

namespace divcam::calib {

TagDetector::TagDetector(const board::BoardSpec& spec, const TagDetectorOptions& options)
    : spec_(spec), max_hamming_(options.max_hamming), family_(board::detection_family(spec)) {
  detector_ = apriltag_detector_create();
  if (!detector_) throw Error("cannot create the apriltag detector");
  detector_->nthreads = std::max(1, options.threads);
  detector_->quad_decimate = options.quad_decimate;
  detector_->quad_sigma = options.quad_sigma;
  detector_->refine_edges = true;
  detector_->qtp.max_line_fit_mse = options.max_line_fit_mse;
  apriltag_detector_add_family_bits(detector_, family_.get(), std::max(0, options.max_hamming));
}

TagDetector::~TagDetector() { apriltag_detector_destroy(detector_); }

std::vector<TagDetection> TagDetector::detect(const cv::Mat& grey) const {
  if (grey.type() != CV_8UC1 || grey.empty()) {
    throw Error("tag detection needs a non-empty 8-bit grey image");
  }
  // Kalibr's corner squares touch the tags' corners, so the white gaps around a tag are
  // four separate regions and apriltag's segmentation never sees the tag's border as one
  // quad. Growing white by one pixel (a 3x3 maximum) separates them; the corners move
  // inwards by about a pixel, which does not matter for seeds.
  cv::Mat separated;
  if (spec_.style == board::BoardStyle::kalibr) {
    cv::dilate(grey, separated, cv::Mat::ones(3, 3, CV_8U));
  } else {
    separated = grey;
  }
  image_u8_t image{separated.cols, separated.rows, static_cast<int32_t>(separated.step[0]), separated.data};
  zarray_t* found = apriltag_detector_detect(detector_, &image);
  const int first = spec_.first_id;
  const int last = first + spec_.rows * spec_.cols - 1;
  std::map<int, TagDetection> best;
  for (int i = 0; i < zarray_size(found); ++i) {
    apriltag_detection_t* d = nullptr;
    zarray_get(found, i, &d);
    if (d->id < first || d->id > last || d->hamming > max_hamming_) continue;
    TagDetection t;
    t.id = d->id;
    t.hamming = d->hamming;
    t.margin = d->decision_margin;
    for (int k = 0; k < 4; ++k) t.corners[static_cast<std::size_t>(k)] = {d->p[k][0], d->p[k][1]};
    auto [it, inserted] = best.emplace(t.id, t);
    if (!inserted && t.margin > it->second.margin) it->second = t;
  }
  apriltag_detections_destroy(found);
  std::vector<TagDetection> out;
  out.reserve(best.size());
  for (auto& [id, t] : best) out.push_back(t);
  return out;
}

}  // namespace divcam::calib
