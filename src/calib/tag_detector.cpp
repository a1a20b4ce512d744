#include "divcam/calib/tag_detector.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>

#include "divcam/board/family.hpp"
#include "divcam/calib/homography.hpp"
#include "divcam/core/error.hpp"
#include "divcam/core/median.hpp"

namespace divcam::calib {
namespace {

constexpr double kUpsample = 2.0;
// Frames above this many pixels are searched at half resolution first.
constexpr double kDecimateAbovePixels = 1.5e6;
// A neighbour agrees when it lies within this share of a tag's side of where the tag's own
// corners put it: lens distortion over one pitch moves it far less, a wrong id by a pitch.
constexpr double kNeighbourTolerance = 0.35;

double side_px(const TagDetection& t) {
  double sum = 0.0;
  for (std::size_t k = 0; k < 4; ++k) sum += (t.corners[k] - t.corners[(k + 1) % 4]).norm();
  return sum / 4.0;
}


const std::vector<Vec2> kUnitSquare{{0, 0}, {1, 0}, {1, 1}, {0, 1}};  // board::Tag's corner order

double bilinear(const cv::Mat& grey, const Vec2& p) {
  const double u = std::clamp(p.x(), 0.0, grey.cols - 1.001);
  const double v = std::clamp(p.y(), 0.0, grey.rows - 1.001);
  const int u0 = static_cast<int>(u);
  const int v0 = static_cast<int>(v);
  const double fu = u - u0;
  const double fv = v - v0;
  const auto at = [&](int r, int c) { return static_cast<double>(grey.at<std::uint8_t>(r, c)); };
  return (1 - fv) * ((1 - fu) * at(v0, u0) + fu * at(v0, u0 + 1)) + fv * ((1 - fu) * at(v0 + 1, u0) + fu * at(v0 + 1, u0 + 1));
}

// Cells whose colour differs from the board's print of the tag: every cell of its pattern
// and the ring of white paper outside it (without its corners, where Kalibr's squares
// are), read at the cell centers through the tag's homography, thresholded halfway between
// the means of the cells that should be black and white. apriltag checks only the data
// bits; the border and the ring tell a Kalibr tag (2-cell border) from a standard one
// (1-cell border in a white ring), whose codes the other family also decodes.
int pattern_mismatches(const cv::Mat& grey, const TagDetection& t, const board::TagPattern& pattern) {
  std::vector<Vec2> seen(t.corners.begin(), t.corners.end());
  const auto h = homography_from_points(kUnitSquare, seen);
  if (!h) return std::numeric_limits<int>::max();
  std::vector<std::pair<double, bool>> cells;  // grey level, should be white
  for (int cy = -1; cy <= pattern.cells; ++cy)
    for (int cx = -1; cx <= pattern.cells; ++cx) {
      const bool outside = cx < 0 || cy < 0 || cx == pattern.cells || cy == pattern.cells;
      const bool corner = (cx < 0 || cx == pattern.cells) && (cy < 0 || cy == pattern.cells);
      if (corner) continue;
      const double u = (cx + 0.5 - pattern.corner_offset) / pattern.corner_cells;
      const double v = 1.0 - (cy + 0.5 - pattern.corner_offset) / pattern.corner_cells;
      const Vec3 p = *h * Vec3(u, v, 1.0);
      if (!(std::abs(p.z()) > 1e-12)) return std::numeric_limits<int>::max();
      cells.emplace_back(bilinear(grey, p.hnormalized()), outside || pattern.is_white(cx, cy));
    }
  double sums[2] = {0.0, 0.0};
  int counts[2] = {0, 0};
  for (const auto& [level, white] : cells) {
    sums[white] += level;
    ++counts[white];
  }
  if (counts[0] == 0 || counts[1] == 0) return 0;
  const double threshold = 0.5 * (sums[0] / counts[0] + sums[1] / counts[1]);
  int mismatches = 0;
  for (const auto& [level, white] : cells) mismatches += (level > threshold) != white;
  return mismatches;
}

}  // namespace

TagDetector::TagDetector(const board::BoardSpec& spec, const TagDetectorOptions& options)
    : spec_(spec), board_(spec), options_(options), family_(board::detection_family(spec)) {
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

void TagDetector::detect_pass(const cv::Mat& image, double scale, const Vec2& origin, float decimate,
                              std::vector<TagDetection>& found) const {
  detector_->quad_decimate = decimate;  // the detector's own setting, per pass
  image_u8_t u8{image.cols, image.rows, static_cast<int32_t>(image.step[0]), image.data};
  zarray_t* detections = apriltag_detector_detect(detector_, &u8);
  const int first = spec_.first_id;
  const int last = first + spec_.rows * spec_.cols - 1;
  for (int i = 0; i < zarray_size(detections); ++i) {
    apriltag_detection_t* d = nullptr;
    zarray_get(detections, i, &d);
    if (d->id < first || d->id > last || d->hamming > options_.max_hamming) continue;
    TagDetection t;
    t.id = d->id;
    t.hamming = d->hamming;
    t.margin = d->decision_margin;
    // Pixel centers: cv::resize puts pass pixel q at image pixel (q + 1/2) / scale - 1/2.
    for (std::size_t k = 0; k < 4; ++k)
      t.corners[k] = origin + (Vec2(d->p[k][0], d->p[k][1]) + Vec2::Constant(0.5)) / scale - Vec2::Constant(0.5);
    found.push_back(t);
  }
  apriltag_detections_destroy(detections);
}

void TagDetector::detect_aruco(const cv::Mat& grey, std::vector<TagDetection>& found) const {
  if (spec_.family != board::TagFamily::tag36h11) return;  // aruco has no tagStandard41h12
  const auto dictionary = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_APRILTAG_36h11);
  const auto parameters = cv::aruco::DetectorParameters::create();
  parameters->markerBorderBits = spec_.style == board::BoardStyle::kalibr ? 2 : 1;
  parameters->cornerRefinementMethod = cv::aruco::CORNER_REFINE_NONE;  // seeds only
  std::vector<int> ids;
  std::vector<std::vector<cv::Point2f>> corners;
  cv::aruco::detectMarkers(grey, dictionary, corners, ids, parameters);
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (ids[i] < spec_.first_id || ids[i] >= spec_.first_id + spec_.rows * spec_.cols) continue;
    TagDetection t;
    t.id = ids[i];
    // aruco's first corner is apriltag's second, and both go round the other way.
    constexpr std::array<std::size_t, 4> kFromAruco{1, 0, 3, 2};
    for (std::size_t k = 0; k < 4; ++k) t.corners[k] = {corners[i][kFromAruco[k]].x, corners[i][kFromAruco[k]].y};
    found.push_back(t);
  }
}

std::vector<TagDetection> TagDetector::consistent(const cv::Mat& grey, std::vector<TagDetection> found) const {
  // Of several detections of one id (several passes) the one with the largest margin, of
  // those that show the board's print of the tag.
  std::map<int, TagDetection> best;
  std::map<int, int> mismatches;
  for (const auto& t : found) {
    const board::TagPattern& pattern = board_.pattern(static_cast<std::size_t>(t.id - spec_.first_id));
    // Blur greys lone cells of small tags, and a fisheye bends a tag's outer cells away
    // from its corners' homography (up to 10 of tag36h11's 140 in the real photographs
    // tried); a standard tag read as a Kalibr one differs in 10 to 25 and is then alone.
    const int allowed = options_.max_hamming + (pattern.cells + 2) * (pattern.cells + 2) / 12;
    const int wrong = pattern_mismatches(grey, t, pattern);
    if (wrong > allowed) continue;
    auto [it, inserted] = best.emplace(t.id, t);
    if (inserted || t.margin > it->second.margin) {
      it->second = t;
      mismatches[t.id] = wrong;
    }
  }
  // Each tag's homography (tag-local board coordinates -> pixels) predicts the centers of
  // its 8 grid neighbours; a tag that disagrees with every neighbour found is dropped.
  const double pitch = 1.0 + spec_.spacing;  // in tag sides
  std::vector<TagDetection> out;
  for (const auto& [id, t] : best) {
    const int row = (id - spec_.first_id) / spec_.cols;
    const int col = (id - spec_.first_id) % spec_.cols;
    std::vector<Vec2> seen(t.corners.begin(), t.corners.end());
    const auto h = homography_from_points(kUnitSquare, seen);
    if (!h) continue;
    int neighbours = 0;
    int agree = 0;
    for (int dr = -1; dr <= 1; ++dr)
      for (int dc = -1; dc <= 1; ++dc) {
        const int r = row + dr;
        const int c = col + dc;
        if ((dr == 0 && dc == 0) || r < 0 || c < 0 || r >= spec_.rows || c >= spec_.cols) continue;
        const auto n = best.find(spec_.first_id + r * spec_.cols + c);
        if (n == best.end()) continue;
        ++neighbours;
        const Vec3 predicted = *h * Vec3(dc * pitch + 0.5, dr * pitch + 0.5, 1.0);
        if (!(predicted.z() > 0.0 || predicted.z() < 0.0)) continue;
        const double error = (predicted.hnormalized() - n->second.center()).norm();
        agree += error < kNeighbourTolerance * std::max(side_px(t), side_px(n->second));
      }
    // A tag must agree with a neighbour; a lone one is believed only where its bits and
    // cells are all as printed.
    if (agree > 0 || (neighbours == 0 && t.hamming == 0 && mismatches[id] <= options_.max_hamming)) out.push_back(t);
  }
  return out;
}

std::vector<TagDetection> TagDetector::detect(const cv::Mat& grey) const {
  if (grey.type() != CV_8UC1 || grey.empty()) {
    throw Error("tag detection needs a non-empty 8-bit grey image");
  }
  const bool kalibr = spec_.style == board::BoardStyle::kalibr;
  std::vector<TagDetection> found;
  const auto all_found = [&] {
    std::vector<int> ids;
    for (const auto& t : found) ids.push_back(t.id);
    std::sort(ids.begin(), ids.end());
    return std::unique(ids.begin(), ids.end()) - ids.begin() == spec_.rows * spec_.cols;
  };
  cv::Mat separated;
  if (kalibr) cv::dilate(grey, separated, cv::Mat::ones(3, 3, CV_8U));
  // The passes from the cheapest, until every board tag is found: on large frames first
  // at half resolution for the quads (apriltag still refines the edges at full
  // resolution), which finds a board of large tags in a quarter of the time.
  const float full = options_.quad_decimate;
  const bool large = static_cast<double>(grey.total()) > kDecimateAbovePixels && full < 2.0f;
  for (const float decimate : {large ? 2.0f : full, full}) {
    detect_pass(grey, 1.0, {0, 0}, decimate, found);
    if (kalibr && !all_found()) detect_pass(separated, 1.0, {0, 0}, decimate, found);
    if (all_found() || !options_.thorough) return consistent(grey, std::move(found));
    if (!large) break;
  }
  detect_aruco(grey, found);

  // Small tags again at twice the resolution, in the region the found ones span widened
  // by three tag pitches (the whole frame when none was found).
  std::vector<double> sides;
  cv::Rect2d span;
  for (const auto& t : found) {
    sides.push_back(side_px(t));
    for (const Vec2& c : t.corners) span |= cv::Rect2d(c.x(), c.y(), 1.0, 1.0);
  }
  const double median_side = sides.empty() ? 0.0 : upper_median(sides);
  if (!sides.empty() && median_side >= options_.upsample_below_px) return consistent(grey, std::move(found));
  cv::Rect roi(0, 0, grey.cols, grey.rows);
  if (!sides.empty()) {
    const double widen = 3.0 * (1.0 + spec_.spacing) * median_side;
    roi &= cv::Rect(cv::Point(static_cast<int>(span.x - widen), static_cast<int>(span.y - widen)),
                    cv::Point(static_cast<int>(span.br().x + widen), static_cast<int>(span.br().y + widen)));
  }
  if (kUpsample * kUpsample * roi.area() <= options_.max_upsampled_pixels) {
    cv::Mat up;
    cv::resize(grey(roi), up, cv::Size(), kUpsample, kUpsample, cv::INTER_CUBIC);
    // Unsharp masking at the scale of one original pixel gives blurred 2-3 px cells back
    // the contrast apriltag's thresholding needs (at blur 1.5 px twice the tags found).
    cv::Mat smooth;
    cv::GaussianBlur(up, smooth, cv::Size(), kUpsample);
    cv::addWeighted(up, 2.0, smooth, -1.0, 0.0, up);
    if (kalibr) cv::dilate(up, up, cv::Mat::ones(3, 3, CV_8U));
    detect_pass(up, kUpsample, Vec2(roi.x, roi.y), options_.quad_decimate, found);
  }
  return consistent(grey, std::move(found));
}

}  // namespace divcam::calib
