// The apriltag library's own detector decodes every tag of a rendered board with the id
// the board assigns (for Kalibr with the widened-border family of board::detection_family),
// at the forward-projected corners.
#include <apriltag/apriltag.h>
#include <gtest/gtest.h>

#include <memory>
#include <opencv2/imgproc.hpp>
#include <set>

#include "divcam/board/family.hpp"
#include "divcam/synth/board_scene.hpp"

namespace divcam::synth {
namespace {

TEST(RenderBoard, ApriltagDetectorFindsEveryTagAtItsTrueCorners) {
  for (const char* text : {"tags:3x4:0.08:0.3:tag36h11:40", "tags:3x4:0.08:1:tagStandard41h12:1000",
                           "kalibr:3x4:0.08:0.3"}) {
    const board::Board board(board::parse_board_spec(text));
    Camera camera;
    const BoardRendering r = render_board(camera, board, frame_board(camera, board, 0.8, 0.2, -0.15, 0.1));
    const auto family = board::detection_family(board.spec());
    std::unique_ptr<apriltag_detector_t, void (*)(apriltag_detector_t*)> detector(apriltag_detector_create(),
                                                                                 apriltag_detector_destroy);
    apriltag_detector_add_family(detector.get(), family.get());
    detector->nthreads = 1;
    // Kalibr's corner squares touch the tags' corners and merge them into one dark blob for
    // the quad finder; a 3x3 white dilation separates them again (and moves the corners inwards by over a pixel).
    const bool kalibr = board.spec().style == board::BoardStyle::kalibr;
    cv::Mat grey = r.image.clone();
    if (kalibr) cv::dilate(grey, grey, cv::Mat());
    image_u8_t image{grey.cols, grey.rows, static_cast<int32_t>(grey.step), grey.data};
    std::unique_ptr<zarray_t, void (*)(zarray_t*)> detections(apriltag_detector_detect(detector.get(), &image),
                                                              apriltag_detections_destroy);
    std::set<int> found;
    for (int i = 0; i < zarray_size(detections.get()); ++i) {
      apriltag_detection_t* d = nullptr;
      zarray_get(detections.get(), i, &d);
      const auto truth = std::find_if(r.truth.tags.begin(), r.truth.tags.end(),
                                      [&](const TagTruth& t) { return t.id == d->id; });
      ASSERT_NE(truth, r.truth.tags.end()) << text << ": unexpected id " << d->id;
      found.insert(d->id);
      // The detector reports corners in board.hpp's order; its lines are fitted, not exact.
      for (int k = 0; k < 4; ++k)
        EXPECT_LT((Vec2(d->p[k][0], d->p[k][1]) - *truth->corners_px[k]).norm(), kalibr ? 3.0 : 1.0)
            << text << " id " << d->id;
    }
    EXPECT_EQ(found.size(), board.tags().size()) << text;
    apriltag_detector_remove_family(detector.get(), family.get());
  }
}

}  // namespace
}  // namespace divcam::synth
