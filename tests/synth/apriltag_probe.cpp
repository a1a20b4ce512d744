#include "apriltag_probe.hpp"

#include <apriltag/apriltag.h>

#include <memory>

#include "divcam/board/family.hpp"

namespace divcam::synth::testing {

std::vector<FoundTag> apriltag_tags(const cv::Mat& grey, const board::BoardSpec& spec) {
  const auto family = board::detection_family(spec);
  std::unique_ptr<apriltag_detector_t, void (*)(apriltag_detector_t*)> detector(apriltag_detector_create(),
                                                                               apriltag_detector_destroy);
  apriltag_detector_add_family(detector.get(), family.get());
  detector->nthreads = 1;
  cv::Mat copy = grey.clone();
  image_u8_t image{copy.cols, copy.rows, static_cast<int32_t>(copy.step), copy.data};
  std::unique_ptr<zarray_t, void (*)(zarray_t*)> detections(apriltag_detector_detect(detector.get(), &image),
                                                            apriltag_detections_destroy);
  std::vector<FoundTag> out;
  for (int i = 0; i < zarray_size(detections.get()); ++i) {
    apriltag_detection_t* d = nullptr;
    zarray_get(detections.get(), i, &d);
    FoundTag& tag = out.emplace_back();
    tag.id = d->id;
    for (std::size_t k = 0; k < 4; ++k) tag.corners[k] = {d->p[k][0], d->p[k][1]};
  }
  apriltag_detector_remove_family(detector.get(), family.get());
  return out;
}

}  // namespace divcam::synth::testing
