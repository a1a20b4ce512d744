// The apriltag library's own detector decodes every tag of a rendered board with the id
// the board assigns (for Kalibr with the widened-border family of board::detection_family),
// at the forward-projected corners.
#include <gtest/gtest.h>

#include <algorithm>
#include <opencv2/imgproc.hpp>
#include <set>

#include "apriltag_probe.hpp"
#include "divcam/synth/board_scene.hpp"

namespace divcam::synth {
namespace {

TEST(RenderBoard, ApriltagDetectorFindsEveryTagAtItsTrueCorners) {
  for (const char* text : {"tags:3x4:0.08:0.3:tag36h11:40", "tags:3x4:0.08:1:tagStandard41h12:1000",
                           "kalibr:3x4:0.08:0.3"}) {
    const board::Board board(board::parse_board_spec(text));
    Camera camera;
    const BoardRendering r = render_board(camera, board, frame_board(camera, board, 0.8, 0.2, -0.15, 0.1));
    // Kalibr's corner squares touch the tags' corners and merge them into one dark blob for
    // the quad finder; a 3x3 white dilation separates them again (and moves the corners inwards by over a pixel).
    const bool kalibr = board.spec().style == board::BoardStyle::kalibr;
    cv::Mat grey = r.image.clone();
    if (kalibr) cv::dilate(grey, grey, cv::Mat());
    std::set<int> found;
    for (const testing::FoundTag& tag : testing::apriltag_tags(grey, board.spec())) {
      const auto truth = std::find_if(r.truth.tags.begin(), r.truth.tags.end(),
                                      [&](const TagTruth& t) { return t.id == tag.id; });
      ASSERT_NE(truth, r.truth.tags.end()) << text << ": unexpected id " << tag.id;
      found.insert(tag.id);
      // The detector reports corners in board.hpp's order; its lines are fitted, not exact.
      for (std::size_t k = 0; k < 4; ++k)
        EXPECT_LT((tag.corners[k] - *truth->corners_px[k]).norm(), kalibr ? 3.0 : 1.0) << text << " id " << tag.id;
    }
    EXPECT_EQ(found.size(), board.tags().size()) << text;
  }
}

}  // namespace
}  // namespace divcam::synth
