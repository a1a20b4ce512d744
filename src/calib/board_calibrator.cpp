#include "divcam/calib/board_calibrator.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <map>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <tuple>

#include "divcam/calib/edge_locator.hpp"
#include "divcam/calib/homography.hpp"
#include "divcam/core/error.hpp"
#include "divcam/core/median.hpp"
#include "divcam/core/version.hpp"
#include "divcam/model/iterated.hpp"
#include "divcam/model/normalization.hpp"

namespace divcam::calib {
namespace {

using model::Mat3;
using model::Vec3;

constexpr double kSpacingPx = 2.0;  // between edge samples along a line
// Edge samples keep this many cells away from the ends of a black/white segment, where
// the perpendicular edges (tag corners, Kalibr's X-junctions) begin.
constexpr double kEndMarginCells = 1.0;
constexpr double kRedetectAlpha = 0.02;  // below this the undistorted view adds nothing
// A frame's own fit beyond this is a runaway, not a lens: fisheyes whose image circle lies
// inside the sensor reach alpha -1.5 (the TUM-VI lens), 1 + alpha |x|^2 vanishing inside it.
constexpr double kMaxFrameAlpha = 3.0;

model::IteratedDivisionModel lens_model(const LensParams& lens) {
  return model::IteratedDivisionModel({lens.alpha, lens.alpha2});
}

// Board point -> scene plane (a homography into the normalised, undistorted plane of
// Eq. 1 about the distortion center) -> distorted pixel through the lens (Eq. 35).
class BoardToImage {
 public:
  BoardToImage(const Mat3& board_to_scene, const LensParams& lens, const model::Normalization& norm)
      : h_(board_to_scene), lens_(lens_model(lens)), norm_(norm) {}

  std::optional<Vec2> operator()(const Vec2& board_point) const {
    const Vec3 s = h_ * board_point.homogeneous();
    if (!(std::abs(s.z()) > 1e-12)) return std::nullopt;
    const auto x = lens_.distort(s.hnormalized());
    if (!x) return std::nullopt;
    return norm_.to_pixel(*x);
  }

 private:
  Mat3 h_;
  model::IteratedDivisionModel lens_;
  const model::Normalization& norm_;
};

// How the edges of one round are searched.
struct SamplingPlan {
  double uncertainty_cells = 0.5;  // how far the prediction may be off, in cells ...
  double uncertainty_px = 1.5;     // ... plus pixels
  double edge_width_px = 0.0;      // the frame's edge width when known (0: per edge)
};

// Samples edge points of `line` between `lo` and `hi` (metres along it) where the board
// shows a black/white transition, each searched along the image normal of the predicted
// arc. The profile reaches on each side to the board's next transition there
// (Board::uniform_run), so that a blurred edge is never cut by a fixed window and never
// mixed with its neighbours; samples keep clear of the segment's ends by a cell and by the
// edge's blur, where the perpendicular edges of tag corners and X-junctions begin.
void sample_line(const cv::Mat& grey, const board::Board& board, const board::BoardLine& line, double lo,
                 double hi, const BoardToImage& project, const SamplingPlan& plan, EdgeLine& out,
                 std::vector<double>& widths) {
  const double cell = board.cell_size();
  const double probe = 0.25 * cell;
  const double max_reach = 4.0 * cell;
  const Vec2 left(-line.direction.y(), line.direction.x());
  for (const auto& segment : line.segments) {
    const auto at = [&](double s) { return line.point + s * line.direction; };
    double a = std::max(segment.from, lo);
    double b = std::min(segment.to, hi);
    if (b <= a) continue;
    const auto pa = project(at(a));
    const auto pb = project(at(b));
    if (!pa || !pb) continue;
    const double px_per_metre = (*pb - *pa).norm() / (b - a);
    const double margin = std::max(kEndMarginCells * cell, (3.0 * plan.edge_width_px + 0.5) / px_per_metre);
    a += margin;
    b -= margin;
    if (b <= a) continue;
    const int steps = std::max(1, static_cast<int>((b - a) * px_per_metre / kSpacingPx));
    const Vec2 light = segment.dark_on_left ? Vec2(-left) : left;
    for (int k = 0; k <= steps; ++k) {
      const Vec2 point = at(a + (b - a) * k / steps);
      const auto p = project(point);
      const auto q = project(point + probe * light);
      const auto t0 = project(point - probe * line.direction);
      const auto t1 = project(point + probe * line.direction);
      if (!p || !q || !t0 || !t1) continue;
      const double cell_px = (*q - *p).norm() / 0.25;
      const Vec2 tangent = *t1 - *t0;
      Vec2 normal = Vec2(-tangent.y(), tangent.x()).normalized();
      if (normal.dot(*q - *p) < 0.0) normal = -normal;
      EdgeSearch search;
      search.seed = *p;
      search.normal = normal;
      search.uncertainty = plan.uncertainty_cells * cell_px + plan.uncertainty_px;
      // The print must stay uniform over the blur's reach beside the normal too: a white
      // data cell diagonally behind a standard tag's 1-cell border brightens its dark side.
      const double beside = (3.0 * plan.edge_width_px + 0.5) * cell / cell_px;
      double reach_light = max_reach;
      double reach_dark = max_reach;
      for (const double offset : {-beside, 0.0, beside}) {
        const Vec2 at_offset = point + offset * line.direction;
        reach_light = std::min(reach_light, board.uniform_run(at_offset, light, max_reach));
        reach_dark = std::min(reach_dark, board.uniform_run(at_offset, -light, max_reach));
      }
      search.reach_light = reach_light / cell * cell_px;
      search.reach_dark = reach_dark / cell * cell_px;
      search.width = plan.edge_width_px;
      if (const auto edge = locate_edge(grey, search)) {
        out.points.push_back(edge->position);
        widths.push_back(edge->width);
      }
    }
  }
}

// The undistorted view of the frame for re-detection: output pixel q shows the scene
// point xi = scale * x(q), scaled so that the whole frame stays in view.
struct UndistortedView {
  cv::Mat image;
  double scale = 1.0;
};

std::optional<Vec2> view_to_frame(const Vec2& q, double scale, const model::IteratedDivisionModel& lens,
                                  const model::Normalization& norm) {
  const auto x = lens.distort(scale * norm.to_normalized(q));
  if (!x) return std::nullopt;
  return norm.to_pixel(*x);
}

UndistortedView undistorted_view(const cv::Mat& grey, const LensParams& lens,
                                 const model::Normalization& norm) {
  const auto model = lens_model(lens);
  UndistortedView view;
  for (const Vec2& corner : {Vec2(0, 0), Vec2(grey.cols - 1, 0), Vec2(0, grey.rows - 1),
                            Vec2(grey.cols - 1, grey.rows - 1)}) {
    const Vec2 x = norm.to_normalized(corner);
    if (const auto xi = model.undistort(x)) view.scale = std::max(view.scale, xi->norm() / x.norm());
  }
  cv::Mat map(grey.size(), CV_32FC2);
  for (int v = 0; v < grey.rows; ++v) {
    auto* row = map.ptr<cv::Vec2f>(v);
    for (int u = 0; u < grey.cols; ++u) {
      const Vec2 p = view_to_frame(Vec2(u, v), view.scale, model, norm).value_or(Vec2(-1.0, -1.0));
      row[u] = cv::Vec2f(static_cast<float>(p.x()), static_cast<float>(p.y()));
    }
  }
  cv::remap(grey, view.image, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, 128);
  return view;
}

std::string utc_now() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

StraightnessStats stats_of(const LensFit& fit) { return {fit.rms_px, fit.p95_px}; }

}  // namespace

BoardCalibrator::BoardCalibrator(const board::BoardSpec& spec, const CalibratorOptions& options)
    : board_(spec), options_(options), detector_(spec, options.detector),
      covered_(kCoverageCols * kCoverageRows, 0) {}

double BoardCalibrator::coverage() const {
  return static_cast<double>(std::count(covered_.begin(), covered_.end(), 1)) /
         static_cast<double>(covered_.size());
}

void BoardCalibrator::mark_coverage(const std::vector<EdgeLine>& lines,
                                    std::vector<std::uint8_t>& cells) const {
  for (const auto& line : lines) {
    for (const Vec2& p : line.points) {
      const int cx = std::clamp(static_cast<int>(p.x() * kCoverageCols / width_), 0, kCoverageCols - 1);
      const int cy = std::clamp(static_cast<int>(p.y() * kCoverageRows / height_), 0, kCoverageRows - 1);
      cells[static_cast<std::size_t>(cy * kCoverageCols + cx)] = 1;
    }
  }
}

bool BoardCalibrator::shows_a_new_view(const FrameObservation& frame) const {
  // The board seen before moved by less than this share of a tag's side is the same view.
  constexpr double kSameViewShare = 0.5;
  for (const auto& kept : frames_) {
    if (!kept.kept) continue;
    std::vector<double> moves;
    std::vector<double> sides;
    for (const auto& t : frame.tags)
      for (const auto& k : kept.tags)
        if (k.id == t.id) {
          moves.push_back((t.center() - k.center()).norm());
          sides.push_back((t.corners[1] - t.corners[0]).norm());
        }
    if (moves.size() < 4) continue;
    if (upper_median(moves) < kSameViewShare * upper_median(sides)) return false;
  }
  return true;
}

const FrameObservation& BoardCalibrator::add_frame(const cv::Mat& grey) {
  if (grey.type() != CV_8UC1 || grey.empty()) throw Error("calibration frames must be 8-bit grey images");
  if (frames_.empty()) {
    width_ = grey.cols;
    height_ = grey.rows;
  } else if (grey.cols != width_ || grey.rows != height_) {
    throw Error("frame " + std::to_string(frames_.size()) + " is " + std::to_string(grey.cols) + "x" +
                std::to_string(grey.rows) + ", the first was " + std::to_string(width_) + "x" +
                std::to_string(height_) + ": all frames must come from one camera mode");
  }
  FrameObservation frame;
  frame.index = static_cast<int>(frames_.size());
  frame.tags = detector_.detect(grey);
  if (frame.tags.empty()) {
    frames_.push_back(std::move(frame));
    return frames_.back();
  }

  std::map<int, std::size_t> tag_index;
  for (std::size_t i = 0; i < board_.tags().size(); ++i) tag_index[board_.tags()[i].id] = i;
  std::map<std::tuple<int, int, bool>, std::size_t> line_index;
  for (std::size_t i = 0; i < board_.lines().size(); ++i) {
    const auto& l = board_.lines()[i];
    line_index[{static_cast<int>(l.axis), l.index, l.far_edge}] = i;
  }
  std::vector<double> widths;
  const auto keep_lines = [&](std::vector<EdgeLine>& lines) {
    std::erase_if(lines, [&](const EdgeLine& l) {
      return static_cast<int>(l.points.size()) < options_.min_points_per_line;
    });
  };
  const auto fit_frame = [&](const std::vector<EdgeLine>& lines, LensParams& lens) {
    if (lines.size() < 2) return;
    const LensFit fit = fit_lens(lines, width_, height_, lens, {});
    if (!std::isfinite(fit.alpha_sigma) || !(std::abs(fit.lens.alpha) < kMaxFrameAlpha)) return;
    lens = fit.lens;
    frame.alpha_sigma = fit.alpha_sigma;
  };
  // The frame's edge width: the median over a round's edges, used by the next round.
  SamplingPlan plan;
  const auto settle_width = [&] {
    if (widths.empty()) return;
    plan.edge_width_px = upper_median(widths);
    frame.edge_width_px = plan.edge_width_px;
    widths.clear();
  };

  LensParams lens = lens_;
  const model::Normalization identity_norm(width_, height_, lens.center_px);

  // Round 0 (only without an estimate from earlier frames): each tag's own edges.
  if (lens.alpha == 0.0) {
    std::vector<EdgeLine> lines(board_.lines().size());
    for (const auto& detection : frame.tags) {
      const board::Tag& tag = board_.tags()[tag_index.at(detection.id)];
      std::vector<Vec2> corners(tag.corners.begin(), tag.corners.end());
      std::vector<Vec2> seen;
      for (const Vec2& p : detection.corners) seen.push_back(identity_norm.to_normalized(p));
      const auto h = homography_from_points(corners, seen);
      if (!h) continue;
      const BoardToImage project(*h, {}, identity_norm);
      for (bool far : {false, true}) {
        const std::size_t row = line_index.at({0, tag.row, far});
        const std::size_t col = line_index.at({1, tag.col, far});
        const auto& r = board_.lines()[row];
        const auto& c = board_.lines()[col];
        sample_line(grey, board_, r, tag.corners[0].x() - r.point.x(), tag.corners[1].x() - r.point.x(), project,
                    plan, lines[row], widths);
        sample_line(grey, board_, c, tag.corners[0].y() - c.point.y(), tag.corners[3].y() - c.point.y(), project,
                    plan, lines[col], widths);
      }
    }
    for (std::size_t i = 0; i < lines.size(); ++i) lines[i].board_line = static_cast<int>(i);
    keep_lines(lines);
    fit_frame(lines, lens);
    settle_width();
    frame.lines = std::move(lines);
  }

  // Rounds of prediction from all tags and sampling along whole lines, until the set of
  // edge points stops growing: each better lens predicts the outer lines (the most curved,
  // the most informative) closer, so more of them are found.
  bool redetected = false;
  std::size_t best_points = 0;
  for (const auto& line : frame.lines) best_points += line.points.size();
  for (int round = 1; round <= options_.max_rounds; ++round) {
    const model::Normalization norm(width_, height_, lens.center_px);
    const auto model = lens_model(lens);
    const bool all_tags = static_cast<int>(frame.tags.size()) == board_.spec().rows * board_.spec().cols;
    if (!redetected && !all_tags && std::abs(lens.alpha) > kRedetectAlpha) {
      redetected = true;
      const UndistortedView view = undistorted_view(grey, lens, norm);
      for (auto detection : detector_.detect(view.image)) {
        const bool known = std::any_of(frame.tags.begin(), frame.tags.end(),
                                       [&](const TagDetection& t) { return t.id == detection.id; });
        if (known) continue;
        bool ok = true;
        for (Vec2& c : detection.corners) {
          const auto in_frame = view_to_frame(c, view.scale, model, norm);
          ok = ok && in_frame.has_value();
          if (in_frame) c = *in_frame;
        }
        if (!ok) continue;
        frame.tags.push_back(detection);
        ++frame.tags_redetected;
      }
    }
    // Board -> scene plane from all corners, undistorted by the current lens.
    std::vector<Vec2> board_points;
    std::vector<Vec2> scene_points;
    for (const auto& detection : frame.tags) {
      const board::Tag& tag = board_.tags()[tag_index.at(detection.id)];
      for (int k = 0; k < 4; ++k) {
        const auto xi = model.undistort(norm.to_normalized(detection.corners[static_cast<std::size_t>(k)]));
        if (!xi) continue;
        board_points.push_back(tag.corners[static_cast<std::size_t>(k)]);
        scene_points.push_back(*xi);
      }
    }
    const auto h = homography_from_points(board_points, scene_points);
    if (!h) break;  // a single tag seen edge-on: round 0's lines are all there is
    const BoardToImage project(*h, lens, norm);
    std::vector<EdgeLine> lines(board_.lines().size());
    for (std::size_t i = 0; i < lines.size(); ++i) {
      lines[i].board_line = static_cast<int>(i);
      lines[i].frame = frame.index;
      sample_line(grey, board_, board_.lines()[i], 0.0, std::numeric_limits<double>::infinity(), project, plan,
                  lines[i], widths);
    }
    keep_lines(lines);
    std::size_t points = 0;
    for (const auto& line : lines) points += line.points.size();
    settle_width();
    if (points <= best_points) break;  // no growth: keep the previous round's lines and lens
    const bool settled = points < best_points + best_points / 100;
    best_points = points;
    frame.lines = std::move(lines);
    frame.rounds = round;
    fit_frame(frame.lines, lens);
    if (settled) break;
  }
  for (auto& line : frame.lines) line.frame = frame.index;
  frame.alpha = lens.alpha;

  std::vector<std::uint8_t> cells = covered_;
  mark_coverage(frame.lines, cells);
  for (std::size_t i = 0; i < cells.size(); ++i) frame.new_cells += cells[i] && !covered_[i];
  frame.new_view = !frame.lines.empty() && shows_a_new_view(frame);
  frame.blurred = frame.edge_width_px > options_.max_edge_width_px;
  frame.kept = !frame.blurred && (frame.new_cells > 0 || frame.new_view);
  if (frame.kept) {
    covered_ = std::move(cells);
    lens_ = lens;
  }
  frames_.push_back(std::move(frame));
  return frames_.back();
}

BoardCalibration BoardCalibrator::solve(Refusal refusal) const {
  const std::string board_name = board::format_board_spec(board_.spec());
  const bool any_tags = std::any_of(frames_.begin(), frames_.end(),
                                    [](const FrameObservation& f) { return !f.tags.empty(); });
  if (!any_tags) {
    throw Error("no board found: none of the tags of " + board_name + " (ids " +
                std::to_string(board_.spec().first_id) + ".." +
                std::to_string(board_.spec().first_id + board_.spec().rows * board_.spec().cols - 1) +
                ") was detected in " + std::to_string(frames_.size()) +
                " frame(s); check --board (style, family, first id) and the focus");
  }
  BoardCalibration out;
  int kept_frames = 0;
  for (const auto& frame : frames_) {
    if (!frame.kept) continue;
    ++kept_frames;
    out.lines.insert(out.lines.end(), frame.lines.begin(), frame.lines.end());
  }
  if (static_cast<int>(out.lines.size()) < options_.min_lines) {
    throw Error("too few board lines: " + std::to_string(out.lines.size()) + " with at least " +
                std::to_string(options_.min_points_per_line) + " edge points, " +
                std::to_string(options_.min_lines) +
                " needed; show more of the board (whole tag rows and columns)");
  }

  FreeParams free;
  free.center = options_.estimate_center;
  const LensFit one = fit_lens(out.lines, width_, height_, lens_, free);
  // The frames as independent measurements of alpha: the standard error of their mean.
  std::vector<double> alphas;
  for (const auto& frame : frames_)
    if (frame.kept && frame.alpha_sigma > 0.0) alphas.push_back(frame.alpha);
  if (alphas.size() >= 3) {
    double mean = 0.0;
    for (double a : alphas) mean += a;
    mean /= static_cast<double>(alphas.size());
    double sum_sq = 0.0;
    for (double a : alphas) sum_sq += (a - mean) * (a - mean);
    const double n = static_cast<double>(alphas.size());
    out.frames_alpha_sigma = std::sqrt(sum_sq / (n - 1.0) / n);
  }
  const double alpha_sigma = std::max(one.alpha_sigma, out.frames_alpha_sigma);
  // Frames scattering by more than 3 times what the joint fit's sigma allows disagree: the
  // lens or the edges, not the board's placement, limit alpha.
  constexpr double kDisagreeingFrames = 3.0;
  const bool unsure = refusal == Refusal::when_unsure && !(alpha_sigma <= options_.max_alpha_sigma);
  if (unsure && out.frames_alpha_sigma > kDisagreeingFrames * one.alpha_sigma) {
    std::ostringstream text;
    text << "the frames disagree: their own alphas (" << alphas.size() << " frames) give alpha = " << one.lens.alpha
         << " only to +- " << out.frames_alpha_sigma << " > " << options_.max_alpha_sigma
         << " allowed, " << out.frames_alpha_sigma / one.alpha_sigma
         << " times the joint fit's sigma; the lens may not follow the model (try --model iterated2 or --center), "
            "or some views are out of focus or moving";
    throw Error(text.str());
  }
  if (unsure) {
    std::ostringstream text;
    text << "the board lines are too straight to constrain alpha: expected sigma(alpha) = "
         << alpha_sigma << " > " << options_.max_alpha_sigma << " allowed (alpha = " << one.lens.alpha
         << " from " << out.lines.size()
         << " lines); move the board towards the image edges and corners, where lines bend most";
    throw Error(text.str());
  }
  if (options_.iterated) {
    FreeParams both = free;
    both.alpha2 = true;
    out.fit = fit_lens(out.lines, width_, height_, one.lens, both);
  } else {
    out.fit = one;
  }
  out.before = stats_of(fit_lens(out.lines, width_, height_, {}, {.alpha = false}));
  out.after = stats_of(out.fit);

  // c from each kept frame's homography board -> scene plane, through its fitted lines.
  std::vector<Mat3> homographies;
  for (const auto& frame : frames_) {
    if (!frame.kept) continue;
    std::vector<Vec3> board_lines;
    std::vector<Vec3> scene_lines;
    for (std::size_t i = 0; i < out.lines.size(); ++i) {
      if (out.lines[i].frame != frame.index) continue;
      const LineFit& fit = out.fit.lines[i];
      board_lines.push_back(board_.lines()[static_cast<std::size_t>(out.lines[i].board_line)].homogeneous);
      scene_lines.emplace_back(std::cos(fit.theta), std::sin(fit.theta), fit.e);
    }
    if (const auto h = homography_from_lines(board_lines, scene_lines)) homographies.push_back(*h);
  }

  Calibration& c = out.calibration;
  c.model = options_.iterated ? LensModel::iterated2 : LensModel::division;
  c.alpha = one.lens.alpha;
  c.alpha_sigma = alpha_sigma;
  if (options_.iterated) {
    c.alpha1 = out.fit.lens.alpha;
    c.alpha2 = out.fit.lens.alpha2;
  }
  c.center_px = out.fit.lens.center_px;
  if (const auto focal = focal_length_from_homographies(homographies)) {
    c.c = *focal;
    c.alpha_hat = c.alpha * c.c * c.c;  // Eq. 5
  } else {
    out.focal_note = "c not observable: the board faces the camera too squarely; tilt it";
  }
  c.width = width_;
  c.height = height_;
  c.lines = static_cast<int>(out.lines.size());
  c.points = out.fit.inliers;
  c.frames = kept_frames;
  c.rms_px = out.after.rms_px;
  c.p95_px = out.after.p95_px;
  c.coverage = coverage();
  c.board = board_name;
  c.date = utc_now();
  c.tool_version = kVersion;
  return out;
}

}  // namespace divcam::calib
