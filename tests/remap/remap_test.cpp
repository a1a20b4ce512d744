// The remap kernels against the exact double-precision bilinear reference of
// reference.hpp (the analytic mapping of Eq. 1 and Eq. 6, independent of the LUT), and
// against cv::remap.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <optional>
#include <random>
#include <tuple>
#include <vector>

#include "divcam/core/error.hpp"
#include "divcam/image/frame.hpp"
#include "divcam/model/division.hpp"
#include "divcam/remap/remap.hpp"
#include "kernels.hpp"  // src/remap: which kernels a Kernels value selects
#include "reference.hpp"

namespace divcam::remap {
namespace {

using image::PixelFormat;
using test::ErrorStats;
using test::Point;

// The images of the tests, as cv::Mats: GREY 8UC1, BGR24 8UC3, YUYV 8UC2 (Y, then U or
// V), NV12 8UC1 with 3H/2 rows.
image::FrameView view_of(const cv::Mat& m, PixelFormat format) {
  const int height = format == PixelFormat::NV12 ? m.rows * 2 / 3 : m.rows;
  return {format, m.cols, height, m.step, {m.data, m.step * m.rows}};
}

// The inverse of view_of(), copied.
cv::Mat mat_of(const image::FrameView& v) {
  const int rows = v.format == PixelFormat::NV12 ? v.height * 3 / 2 : v.height;
  const int channels = v.format == PixelFormat::BGR24 ? 3 : v.format == PixelFormat::YUYV ? 2 : 1;
  return cv::Mat(rows, v.width, CV_8UC(channels), const_cast<std::uint8_t*>(v.data.data()), v.stride).clone();
}

cv::Mat run(const UndistortMap& map, const cv::Mat& src, PixelFormat in, PixelFormat out,
            RemapOptions options = {}) {
  image::Frame frame;
  remap(map, view_of(src, in), out, frame, options);
  return mat_of(frame.view());
}

// Every conversion of remap() with its source image: (source, source format, output format).
std::vector<std::tuple<cv::Mat, PixelFormat, PixelFormat>> every_conversion(const cv::Mat& grey, const cv::Mat& bgr,
                                                                           const cv::Mat& yuyv, const cv::Mat& nv12) {
  return {{grey, PixelFormat::GREY, PixelFormat::GREY},  {bgr, PixelFormat::BGR24, PixelFormat::BGR24},
          {yuyv, PixelFormat::YUYV, PixelFormat::YUYV},  {yuyv, PixelFormat::YUYV, PixelFormat::GREY},
          {yuyv, PixelFormat::YUYV, PixelFormat::BGR24}, {nv12, PixelFormat::NV12, PixelFormat::NV12}};
}

struct Case {
  int width;
  int height;
  double alpha;
  OutputGeometry geometry;
};

// Random lens in [-0.5, 0.3], size (even, for the 4:2:x formats) and policy.
Case random_case(std::mt19937& rng) {
  std::uniform_real_distribution<double> alpha(-0.5, 0.3);
  std::uniform_int_distribution<int> half(30, 110), policy(0, 3);
  Case c{2 * half(rng), 2 * half(rng), alpha(rng), {}};
  c.geometry.policy = static_cast<Policy>(policy(rng));
  c.geometry.scale = 0.9;
  return c;
}

test::ExactMapping exact_for(const Case& c, const UndistortMap& map) {
  const double a = c.alpha;
  return {c.width, c.height, map.width(), map.height(), map.scale(), {0, 0},
          [a](double r2) { return test::eq6_factor(a, r2); }};
}

std::string describe(const Case& c) {
  return "alpha " + std::to_string(c.alpha) + " " + std::to_string(c.width) + "x" +
         std::to_string(c.height) + " " + to_string(c.geometry);
}

// One random case: its map, the exact mapping (reference.hpp) and the map's validity.
struct Trial {
  Case c;
  UndistortMap map;
  test::ExactMapping exact;
  cv::Mat mask;

  explicit Trial(const Case& k)
      : c(k),
        map(model::Normalization(k.width, k.height), model::DivisionModel(k.alpha), k.geometry),
        exact(exact_for(k, map)),
        mask(map.validity_mask()) {}

  // The exact source position of output (u, v) where the map is valid at pixel (pu, pv)
  // and the position lies in the source (not within the LUT's quantum outside it).
  std::optional<Point> sampled(double u, double v, int pu, int pv) const {
    const auto e = exact(u, v);
    if (!e || !test::inside(*e, c.width, c.height) || !mask.at<std::uint8_t>(pv, pu)) return std::nullopt;
    return e;
  }
  std::optional<Point> sampled(int u, int v) const { return sampled(u, v, u, v); }
};

// The remap's accuracy bound: at most 1 level off the ideal 8-bit result on 99.9 % of the
// valid pixels and never more than 2.
void expect_accurate(const ErrorStats& s, const std::string& what) {
  EXPECT_GT(s.compared, 1000) << what;
  EXPECT_LE(s.over_one_fraction(), 0.001) << what << ": " << s.over_one << " of " << s.compared;
  EXPECT_LE(s.max_error, 2) << what;
}

enum class Scene { random, rendered };

cv::Mat scene(Scene kind, int width, int height, int channels, std::uint32_t seed) {
  return kind == Scene::random ? test::random_image(width, height, channels, seed)
                               : test::rendered_image(width, height, channels, seed);
}

// Packed formats whose every output channel is a bilinear sample of one source channel at
// the pixel's own position: GREY, BGR24, YUYV -> GREY (the Y channel).
void check_packed(PixelFormat in, PixelFormat out, int channels, Scene kind, std::uint32_t seed) {
  std::mt19937 rng(seed);
  for (int trial = 0; trial < 6; ++trial) {
    const Trial t(random_case(rng));
    const cv::Mat src = scene(kind, t.c.width, t.c.height, in == PixelFormat::YUYV ? 2 : channels, seed + trial);
    const cv::Mat result = run(t.map, src, in, out);
    ErrorStats stats;
    for (int v = 0; v < t.map.height(); ++v)
      for (int u = 0; u < t.map.width(); ++u) {
        const auto* o = result.ptr<std::uint8_t>(v) + u * channels;
        if (!t.mask.at<std::uint8_t>(v, u)) {
          for (int k = 0; k < channels; ++k) ASSERT_EQ(o[k], 0) << "fill at " << u << "," << v;
          continue;
        }
        if (const auto e = t.sampled(u, v))
          for (int k = 0; k < channels; ++k) stats.add(o[k], test::bilinear(src, k, *e));
      }
    expect_accurate(stats, describe(t.c));
  }
}

TEST(Remap, Grey8MatchesExactBilinearOnRandomImages) { check_packed(PixelFormat::GREY, PixelFormat::GREY, 1, Scene::random, 100); }
TEST(Remap, Grey8MatchesExactBilinearOnRenderedImages) { check_packed(PixelFormat::GREY, PixelFormat::GREY, 1, Scene::rendered, 200); }
TEST(Remap, Bgr24MatchesExactBilinearOnRandomImages) { check_packed(PixelFormat::BGR24, PixelFormat::BGR24, 3, Scene::random, 300); }
TEST(Remap, Bgr24MatchesExactBilinearOnRenderedImages) { check_packed(PixelFormat::BGR24, PixelFormat::BGR24, 3, Scene::rendered, 400); }
TEST(Remap, YuyvToGreyMatchesExactBilinearOfLumaOnRandomImages) { check_packed(PixelFormat::YUYV, PixelFormat::GREY, 1, Scene::random, 500); }
TEST(Remap, YuyvToGreyMatchesExactBilinearOfLumaOnRenderedImages) { check_packed(PixelFormat::YUYV, PixelFormat::GREY, 1, Scene::rendered, 600); }

// The planes of a YUYV image (8UC2): Y (W x H), U and V (W/2 x H, co-sited with the even
// pixels).
struct YuyvPlanes {
  cv::Mat y, u, v;
};
YuyvPlanes planes_of(const cv::Mat& yuyv) {
  YuyvPlanes p{cv::Mat(yuyv.rows, yuyv.cols, CV_8UC1), cv::Mat(yuyv.rows, yuyv.cols / 2, CV_8UC1),
               cv::Mat(yuyv.rows, yuyv.cols / 2, CV_8UC1)};
  for (int r = 0; r < yuyv.rows; ++r)
    for (int x = 0; x < yuyv.cols; ++x) {
      const auto* px = yuyv.ptr<std::uint8_t>(r) + 2 * x;
      p.y.at<std::uint8_t>(r, x) = px[0];
      (x % 2 ? p.v : p.u).at<std::uint8_t>(r, x / 2) = px[1];
    }
  return p;
}

// A luma position in chroma coordinates of a plane co-sited with the even pixels,
// clamped to the plane (the last luma column is half a chroma sample past the last).
Point chroma_point(Point luma, const cv::Mat& plane, double y_offset, double y_scale) {
  return {std::clamp(luma.x / 2, 0.0, plane.cols - 1.0),
          std::clamp((luma.y - y_offset) * y_scale, 0.0, plane.rows - 1.0)};
}

TEST(Remap, YuyvToYuyvMatchesExactBilinearOfEachPlane) {
  for (Scene kind : {Scene::random, Scene::rendered}) {
    std::mt19937 rng(700 + static_cast<int>(kind));
    for (int trial = 0; trial < 6; ++trial) {
      const Trial t(random_case(rng));
      const cv::Mat src = scene(kind, t.c.width, t.c.height, 2, 70 + trial);
      const YuyvPlanes planes = planes_of(src);
      const cv::Mat result = run(t.map, src, PixelFormat::YUYV, PixelFormat::YUYV);
      ErrorStats luma, chroma;
      for (int v = 0; v < t.map.height(); ++v)
        for (int u = 0; u < t.map.width(); ++u) {
          const auto e = t.sampled(u, v);
          const auto* o = result.ptr<std::uint8_t>(v) + 2 * u;
          if (!e) continue;
          luma.add(o[0], test::bilinear(planes.y, 0, *e));
          if (u % 2 == 0) {  // the pair's chroma, sited at its even pixel
            const Point cp = chroma_point(*e, planes.u, 0, 1);
            chroma.add(o[1], test::bilinear(planes.u, 0, cp));
            chroma.add(o[3], test::bilinear(planes.v, 0, cp));
          }
        }
      expect_accurate(luma, "Y " + describe(t.c));
      expect_accurate(chroma, "UV " + describe(t.c));
    }
  }
}

// OpenCV's BT.601 limited-range conversion (COLOR_YUV2BGR_YUYV) in double.
void bt601_to_bgr(double y, double u, double v, double bgr[3]) {
  const double luma = std::max(0.0, y - 16) * 1220542 / 1048576.0;
  bgr[0] = std::clamp(luma + 2116026 / 1048576.0 * (u - 128), 0.0, 255.0);
  bgr[1] = std::clamp(luma - 852492 / 1048576.0 * (v - 128) - 409993 / 1048576.0 * (u - 128), 0.0, 255.0);
  bgr[2] = std::clamp(luma + 1673527 / 1048576.0 * (v - 128), 0.0, 255.0);
}

TEST(Remap, YuyvToBgrFusedMatchesExactInterpolationThenBt601) {
  for (Scene kind : {Scene::random, Scene::rendered}) {
    std::mt19937 rng(800 + static_cast<int>(kind));
    for (int trial = 0; trial < 4; ++trial) {
      const Trial t(random_case(rng));
      const cv::Mat src = scene(kind, t.c.width, t.c.height, 2, 80 + trial);
      const YuyvPlanes planes = planes_of(src);
      const cv::Mat result = run(t.map, src, PixelFormat::YUYV, PixelFormat::BGR24);
      ErrorStats stats;
      for (int v = 0; v < t.map.height(); ++v)
        for (int u = 0; u < t.map.width(); ++u) {
          const auto e = t.sampled(u, v);
          if (!e) continue;
          const Point cp = chroma_point(*e, planes.u, 0, 1);
          double bgr[3];
          bt601_to_bgr(test::bilinear(planes.y, 0, *e), test::bilinear(planes.u, 0, cp),
                       test::bilinear(planes.v, 0, cp), bgr);
          for (int k = 0; k < 3; ++k) stats.add(result.ptr<std::uint8_t>(v)[3 * u + k], bgr[k]);
        }
      if (kind == Scene::rendered) {
        expect_accurate(stats, describe(t.c));
      } else {
        // On noise the conversion's gains multiply the interpolation error of Y (up to
        // 2 * 255/512 levels from the 1/512 px position error) and of U, V (half that,
        // chroma positions being twice as fine in chroma pixels): for B,
        // 1.164 * 1 + 2.018 * 0.5 + 0.5 (rounding) < 3.
        EXPECT_LE(stats.max_error, 3) << describe(t.c);
        EXPECT_LE(stats.over_one_fraction(), 0.01) << describe(t.c);
      }
    }
  }
}

TEST(Remap, Nv12MatchesExactBilinearOfEachPlane) {
  for (Scene kind : {Scene::random, Scene::rendered}) {
    std::mt19937 rng(900 + static_cast<int>(kind));
    for (int trial = 0; trial < 6; ++trial) {
      const Trial t(random_case(rng));
      const int height = t.c.height;
      const cv::Mat src = scene(kind, t.c.width, height * 3 / 2, 1, 90 + trial);
      const cv::Mat y = src.rowRange(0, height);
      // The UV plane as two W/2 x H/2 planes.
      cv::Mat uv = src.rowRange(height, height * 3 / 2).clone().reshape(2);
      std::vector<cv::Mat> u_v;
      cv::split(uv, u_v);
      const cv::Mat result = run(t.map, src, PixelFormat::NV12, PixelFormat::NV12);
      ErrorStats luma, chroma;
      for (int v = 0; v < t.map.height(); ++v)
        for (int u = 0; u < t.map.width(); ++u)
          if (const auto e = t.sampled(u, v)) luma.add(result.ptr<std::uint8_t>(v)[u], test::bilinear(y, 0, *e));
      // Chroma (i, j) is sited at luma (2i, 2j + 1/2) (MPEG-2), in chroma coordinates
      // (x/2, (y - 1/2)/2).
      for (int j = 0; j < t.map.height() / 2; ++j)
        for (int i = 0; i < t.map.width() / 2; ++i) {
          const auto e = t.sampled(2 * i, 2 * j + 0.5, 2 * i, 2 * j);
          if (!e || !t.mask.at<std::uint8_t>(2 * j + 1, 2 * i)) continue;
          const Point cp = chroma_point(*e, u_v[0], 0.5, 0.5);
          const auto* o = result.ptr<std::uint8_t>(t.map.height() + j) + 2 * i;
          chroma.add(o[0], test::bilinear(u_v[0], 0, cp));
          chroma.add(o[1], test::bilinear(u_v[1], 0, cp));
        }
      expect_accurate(luma, "Y " + describe(t.c));
      expect_accurate(chroma, "UV " + describe(t.c));
    }
  }
}

// Nearest: the source pixel at the exact position rounded, except where the exact
// position is within the LUT's quantum of a rounding boundary.
TEST(Remap, NearestPicksTheSourcePixelAtTheRoundedExactPosition) {
  std::mt19937 rng(1000);
  for (int trial = 0; trial < 6; ++trial) {
    const Trial t(random_case(rng));
    const cv::Mat src = test::random_image(t.c.width, t.c.height, 3, 10 + trial);
    const cv::Mat result = run(t.map, src, PixelFormat::BGR24, PixelFormat::BGR24, {Interpolation::nearest, nullptr, 0});
    long compared = 0;
    for (int v = 0; v < t.map.height(); ++v)
      for (int u = 0; u < t.map.width(); ++u) {
        const auto e = t.sampled(u, v);
        if (!e) continue;
        const auto near_half = [](double t) { return std::abs(t - std::floor(t) - 0.5) <= 1.0 / UndistortMap::kOne; };
        if (near_half(e->x) || near_half(e->y)) continue;
        ++compared;
        for (int k = 0; k < 3; ++k)
          ASSERT_EQ(result.ptr<std::uint8_t>(v)[3 * u + k], test::nearest(src, k, *e)) << u << "," << v;
      }
    EXPECT_GT(compared, 1000);
  }
}

// alpha = 0 with policy center is the identity (Eq. 3 and Eq. 6 are), for every format,
// odd sizes included.
TEST(Remap, AlphaZeroCenterReproducesTheInputExactly) {
  for (Interpolation interpolation : {Interpolation::bilinear, Interpolation::nearest}) {
    const RemapOptions options{interpolation, nullptr, 0};
    for (auto [w, h] : {std::pair{33, 17}, {64, 48}}) {
      const UndistortMap map(model::Normalization(w, h), model::DivisionModel(0.0));
      const cv::Mat grey = test::random_image(w, h, 1, 1), bgr = test::random_image(w, h, 3, 2);
      EXPECT_EQ(cv::norm(run(map, grey, PixelFormat::GREY, PixelFormat::GREY, options), grey, cv::NORM_INF), 0);
      EXPECT_EQ(cv::norm(run(map, bgr, PixelFormat::BGR24, PixelFormat::BGR24, options), bgr, cv::NORM_INF), 0);
    }
    const UndistortMap map(model::Normalization(64, 48), model::DivisionModel(0.0));
    const cv::Mat yuyv = test::random_image(64, 48, 2, 3), nv12 = test::random_image(64, 72, 1, 4);
    EXPECT_EQ(cv::norm(run(map, yuyv, PixelFormat::YUYV, PixelFormat::YUYV, options), yuyv, cv::NORM_INF), 0);
    EXPECT_EQ(cv::norm(run(map, nv12, PixelFormat::NV12, PixelFormat::NV12, options), nv12, cv::NORM_INF), 0);
    cv::Mat luma;
    cv::extractChannel(yuyv, luma, 0);
    EXPECT_EQ(cv::norm(run(map, yuyv, PixelFormat::YUYV, PixelFormat::GREY, options), luma, cv::NORM_INF), 0);
    // YUYV -> BGR24: the even pixels, where the chroma is sited, are cv::cvtColor's.
    cv::Mat bgr;
    cv::cvtColor(yuyv, bgr, cv::COLOR_YUV2BGR_YUYV);
    const cv::Mat fused = run(map, yuyv, PixelFormat::YUYV, PixelFormat::BGR24, options);
    for (int v = 0; v < 48; ++v)
      for (int u = 0; u < 64; u += 2)
        ASSERT_EQ(fused.at<cv::Vec3b>(v, u), bgr.at<cv::Vec3b>(v, u)) << u << "," << v;
  }
}

// Row bands on a ThreadPool of 2, 3 and 7 threads give one thread's output, for every
// conversion and kernel family (the invalid border of `fit` makes the bands uneven).
TEST(Remap, OutputIsTheSameForEveryThreadCount) {
  const UndistortMap map(model::Normalization(320, 240), model::DivisionModel(-0.35), {Policy::fit});
  const cv::Mat grey = test::random_image(320, 240, 1, 4), bgr = test::random_image(320, 240, 3, 5),
                yuyv = test::random_image(320, 240, 2, 6), nv12 = test::random_image(320, 360, 1, 7);
  ThreadPool pools[] = {ThreadPool(2), ThreadPool(3), ThreadPool(7)};
  for (Kernels kernels : {Kernels::fastest, Kernels::portable})
    for (auto [src, in, out] : every_conversion(grey, bgr, yuyv, nv12)) {
      const cv::Mat one = run(map, src, in, out, {Interpolation::bilinear, nullptr, 0, kernels});
      ASSERT_GT(cv::norm(one, cv::NORM_INF), 0);
      for (ThreadPool& pool : pools)
        EXPECT_EQ(cv::norm(run(map, src, in, out, {Interpolation::bilinear, &pool, 0, kernels}), one, cv::NORM_INF), 0)
            << pool.threads() << " threads, " << image::name(in) << " -> " << image::name(out);
    }
}

// A caller's buffer with a padded stride (a shared-memory slot): the pixels are those of
// a compact output and the padding is untouched; the source may be padded too.
TEST(Remap, WritesIntoAnyStrideAndLeavesPaddingAlone) {
  const UndistortMap map(model::Normalization(100, 60), model::DivisionModel(-0.2));
  const cv::Mat grey = test::random_image(100, 60, 1, 8);
  cv::Mat padded_source(60, 131, CV_8UC1, cv::Scalar(7));
  grey.copyTo(padded_source.colRange(0, 100));
  const cv::Mat expected = run(map, grey, PixelFormat::GREY, PixelFormat::GREY);
  for (auto format : {PixelFormat::GREY, PixelFormat::BGR24}) {
    const cv::Mat src = format == PixelFormat::GREY ? padded_source.colRange(0, 100) : test::random_image(100, 60, 3, 9);
    const std::size_t row_bytes = image::min_stride(format, 100), stride = row_bytes + 37;
    std::vector<std::uint8_t> buffer(stride * 59 + row_bytes, 0xAB);
    remap(map, view_of(src, format), {format, buffer, stride});
    const cv::Mat compact = run(map, src, format, format);
    for (int v = 0; v < 60; ++v) {
      ASSERT_EQ(std::memcmp(buffer.data() + v * stride, compact.ptr(v), row_bytes), 0) << v;
      if (v + 1 < 60) {
        for (std::size_t i = row_bytes; i < stride; ++i) ASSERT_EQ(buffer[v * stride + i], 0xAB);
      }
    }
    if (format == PixelFormat::GREY) {
      EXPECT_EQ(cv::norm(compact, expected, cv::NORM_INF), 0);
    }
  }
}

TEST(Remap, FillsInvalidPixelsWithTheFillValue) {
  const UndistortMap map(model::Normalization(80, 60), model::DivisionModel(-0.4), {Policy::fit});
  const cv::Mat mask = map.validity_mask();
  ASSERT_GT(cv::countNonZero(mask == 0), 0);
  const cv::Mat yuyv = test::random_image(80, 60, 2, 10);
  const cv::Mat grey = run(map, yuyv, PixelFormat::YUYV, PixelFormat::GREY, {Interpolation::bilinear, nullptr, 40});
  const cv::Mat out = run(map, yuyv, PixelFormat::YUYV, PixelFormat::YUYV, {Interpolation::bilinear, nullptr, 40});
  for (int v = 0; v < 60; ++v)
    for (int u = 0; u < 80; ++u) {
      if (mask.at<std::uint8_t>(v, u)) continue;
      EXPECT_EQ(grey.at<std::uint8_t>(v, u), 40);
      EXPECT_EQ(out.at<cv::Vec2b>(v, u)[0], 40);
      if (!mask.at<std::uint8_t>(v, u ^ 1)) {
        EXPECT_EQ(out.at<cv::Vec2b>(v, u)[1], 128);  // neutral chroma of a wholly invalid pair
      }
    }
}

// cv::remap with float maps of the exact positions and INTER_LINEAR. OpenCV rounds every
// position to 1/32 px (INTER_TAB_SIZE) even for float maps and uses 15-bit weights, so
// its error against the exact reference reaches 0.5 + 255 * 2/64 < 9 levels on noise; the
// LUT's 1/256 px keeps ours below 2, so the two differ by at most 11.
TEST(Remap, AgreesWithCvRemapFloatMapsUpToOpenCvsQuantisation) {
  std::mt19937 rng(1100);
  for (Scene kind : {Scene::random, Scene::rendered}) {
    for (int trial = 0; trial < 3; ++trial) {
      Case c = random_case(rng);
      c.geometry = {};
      const UndistortMap map(model::Normalization(c.width, c.height), model::DivisionModel(c.alpha));
      const cv::Mat src = scene(kind, c.width, c.height, 1, 20 + trial);
      const auto exact = exact_for(c, map);
      cv::Mat map_x(c.height, c.width, CV_32FC1), map_y(c.height, c.width, CV_32FC1);
      for (int v = 0; v < c.height; ++v)
        for (int u = 0; u < c.width; ++u) {
          const auto e = exact(u, v);
          map_x.at<float>(v, u) = e ? static_cast<float>(e->x) : -10.f;
          map_y.at<float>(v, u) = e ? static_cast<float>(e->y) : -10.f;
        }
      cv::Mat theirs;
      cv::remap(src, theirs, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
      const cv::Mat ours = run(map, src, PixelFormat::GREY, PixelFormat::GREY);
      const cv::Mat mask = map.validity_mask();
      ErrorStats our_error, their_error;
      double largest_difference = 0;
      for (int v = 0; v < c.height; ++v)
        for (int u = 0; u < c.width; ++u) {
          const auto e = exact(u, v);
          if (!mask.at<std::uint8_t>(v, u) || !e || test::border_distance(*e, c.width, c.height) < 1) continue;
          const double ref = test::bilinear(src, 0, *e);
          our_error.add(ours.at<std::uint8_t>(v, u), ref);
          their_error.add(theirs.at<std::uint8_t>(v, u), ref);
          largest_difference = std::max(largest_difference, std::abs(double(ours.at<std::uint8_t>(v, u)) - theirs.at<std::uint8_t>(v, u)));
        }
      EXPECT_LE(our_error.max_error, 2);
      EXPECT_LE(their_error.max_error, 9);
      EXPECT_LE(largest_difference, 11);
      EXPECT_LE(our_error.over_one, their_error.over_one) << describe(c);
    }
  }
}

// The kernels chosen for this CPU (kernels_x86.cpp: AVX-512 or AVX2 where the CPU has
// them; kernels_neon.cpp on aarch64) must give the portable kernels' output bit for bit: random and rendered frames,
// sizes with ragged row ends, centered and decentered maps, every policy, and strong
// barrel and pincushion lenses (rows that curve across many source rows, invalid
// borders).
TEST(Remap, AcceleratedKernelsAreBitIdenticalToThePortableOnes) {
  std::mt19937 rng(1300);
  std::uniform_real_distribution<double> alpha(-0.5, 0.3);
  std::uniform_int_distribution<int> size(9, 260), policy(0, 3);
  for (int trial = 0; trial < 44; ++trial) {
    // The first trials: sources at and below the smallest the block kernels take.
    const std::pair<int, int> tiny[] = {{4, 2}, {14, 4}, {16, 4}, {18, 2}};
    const int width = trial < 4 ? tiny[trial].first : 2 * size(rng), height = trial < 4 ? tiny[trial].second : 2 * size(rng);
    OutputGeometry geometry;
    geometry.policy = static_cast<Policy>(policy(rng));
    geometry.scale = 0.9;
    const double a = trial == 4 ? 0.0 : alpha(rng);
    // Every third map decentered, to either side: its mirrored part comes first or last.
    const model::Vec2 center = trial % 3 != 2 ? model::Vec2(0, 0)
                               : trial % 2   ? model::Vec2(-2.75, 1.25)
                                             : model::Vec2(3.25, -1.5);
    const UndistortMap map(model::Normalization(width, height, center), model::DivisionModel(a), geometry);
    const Scene kind = trial % 2 ? Scene::random : Scene::rendered;
    const cv::Mat grey = scene(kind, width, height, 1, 40 + trial), yuyv = scene(kind, width, height, 2, 80 + trial),
                  nv12 = scene(kind, width, height * 3 / 2, 1, 120 + trial), bgr = scene(kind, width, height, 3, 160 + trial);
    for (auto [src, in, out] : every_conversion(grey, bgr, yuyv, nv12)) {
      if (in == PixelFormat::NV12 && height < 4) continue;  // NV12 needs 4 rows
      const cv::Mat expected = run(map, src, in, out, {Interpolation::bilinear, nullptr, 17, Kernels::portable});
      for (Kernels kernels : {Kernels::fastest, Kernels::avx2}) {
        const cv::Mat actual = run(map, src, in, out, {Interpolation::bilinear, nullptr, 17, kernels});
        ASSERT_EQ(cv::norm(actual, expected, cv::NORM_INF), 0)
            << image::name(in) << "->" << image::name(out) << " alpha " << a << " " << width << "x" << height << " "
            << to_string(geometry) << (kernels == Kernels::avx2 ? " (at most AVX2)" : " (fastest)");
      }
    }
  }
}

// Every conversion the remap supports, with a source of its format (NV12: 3H/2 rows).
struct Conversion {
  PixelFormat in;
  PixelFormat out;
  int channels;  // of the source cv::Mat
};
constexpr Conversion kConversions[] = {{PixelFormat::GREY, PixelFormat::GREY, 1},   {PixelFormat::BGR24, PixelFormat::BGR24, 3},
                                       {PixelFormat::YUYV, PixelFormat::YUYV, 2},   {PixelFormat::YUYV, PixelFormat::GREY, 2},
                                       {PixelFormat::YUYV, PixelFormat::BGR24, 2}, {PixelFormat::NV12, PixelFormat::NV12, 1}};

// `kernels` has an accelerated kernel for every conversion (NV12's luma runs the GREY
// kernel, its chroma a kernel of its own), and Kernels::portable none.
void expect_accelerated_for_every_format(Kernels kernels, const char* what) {
  for (const Conversion& c : kConversions) {
    const bool nv12 = c.in == PixelFormat::NV12;
    EXPECT_NE(detail::accelerated_bilinear(nv12 ? PixelFormat::GREY : c.in, nv12 ? PixelFormat::GREY : c.out, kernels),
              nullptr)
        << what << ": " << image::name(c.in) << "->" << image::name(c.out);
  }
  EXPECT_NE(detail::accelerated_nv12_chroma(kernels), nullptr) << what;
  EXPECT_EQ(detail::accelerated_bilinear(PixelFormat::GREY, PixelFormat::GREY, Kernels::portable), nullptr);
}

// Kernels::avx2 must run the AVX2 block kernels wherever the CPU has AVX2, also on an
// AVX-512 CPU whose `fastest` kernels are others: otherwise the bit-identity tests above
// would compare the portable kernels with themselves and pass with a wrong AVX2 kernel.
TEST(Remap, ForcedAvx2RunsTheAvx2KernelsForEveryFormat) {
#if defined(__x86_64__)
  if (!__builtin_cpu_supports("avx2")) GTEST_SKIP() << "this CPU has no AVX2";
  expect_accelerated_for_every_format(Kernels::avx2, "avx2");
  EXPECT_EQ(detail::accelerated_bilinear(PixelFormat::GREY, PixelFormat::GREY, Kernels::neon), nullptr);
#else
  GTEST_SKIP() << "no x86-64 kernels on this architecture";
#endif
}

// On aarch64 (NEON is part of every aarch64 CPU) the fastest kernels are the NEON block
// kernels (kernels_neon.cpp, the only accelerated ones built there), and so are the forced
// NEON ones: the bit-identity tests then compare them with the portable kernels.
// scripts/test-aarch64 fails when this test did not run and pass.
TEST(Remap, Aarch64RunsTheNeonKernelsForEveryFormat) {
#if defined(__aarch64__)
  expect_accelerated_for_every_format(Kernels::fastest, "fastest");
  expect_accelerated_for_every_format(Kernels::neon, "neon");
  EXPECT_EQ(detail::accelerated_bilinear(PixelFormat::GREY, PixelFormat::GREY, Kernels::avx2), nullptr);
#else
  GTEST_SKIP() << "no NEON kernels on this architecture";
#endif
}

// The benchmark's case (bench/remap_bench.cpp: 1920x1080, alpha -0.25, policy center),
// where nearly every block takes the block path: each kernel family gives the portable
// kernels' output bit for bit, for every format.
TEST(Remap, EveryKernelFamilyIsBitIdenticalAt1080p) {
  const UndistortMap map(model::Normalization(1920, 1080), model::DivisionModel(-0.25));
  for (const Conversion& c : kConversions) {
    const int rows = c.in == PixelFormat::NV12 ? 1080 * 3 / 2 : 1080;
    const cv::Mat src = test::random_image(1920, rows, c.channels, 500 + static_cast<int>(c.out));
    const cv::Mat expected = run(map, src, c.in, c.out, {Interpolation::bilinear, nullptr, 9, Kernels::portable});
    for (Kernels kernels : {Kernels::fastest, Kernels::avx2})
      EXPECT_EQ(cv::norm(run(map, src, c.in, c.out, {Interpolation::bilinear, nullptr, 9, kernels}), expected, cv::NORM_INF), 0)
          << image::name(c.in) << "->" << image::name(c.out) << (kernels == Kernels::avx2 ? " (at most AVX2)" : " (fastest)");
  }
}

// The accelerated kernels start a block's window at the smaller end of its positions, as
// a radial lens that moves monotonically along a row gives them. A lens that folds back
// breaks that: x = xi (1 - 27 |xi|^2) turns round at |xi| = 0.11, 16 px from the center,
// sharply enough that a block's positions dip a whole pixel below both its ends. Those
// blocks must fail their checks and take the portable path, not read a wrong window
// (without the check of D, GREY and BGR24 differ here).
TEST(Remap, AcceleratedKernelsHandleALensThatFoldsBack) {
  const RadialMap folding{[](double s) -> std::optional<double> { return 1 - 27 * s; },
                          [](double) -> std::optional<double> { return 1.0; }};
  const UndistortMap map(model::Normalization(240, 160), folding);
  // The test is only worth its name if some row's x turns round.
  bool turns = false;
  std::vector<SourcePosition> scratch(static_cast<std::size_t>(map.width()));
  for (int v = 0; v < map.height() && !turns; ++v) {
    const SourcePosition* row = map.row(v, scratch.data());
    for (int u = map.width() / 2 + 1; u < map.width(); ++u)
      if (map.valid(row[u]) && map.valid(row[u - 1]) && row[u].x < row[u - 1].x) turns = true;
  }
  ASSERT_TRUE(turns);
  for (auto [channels, in, out] : {std::tuple{1, PixelFormat::GREY, PixelFormat::GREY},
                                   {3, PixelFormat::BGR24, PixelFormat::BGR24},
                                   {2, PixelFormat::YUYV, PixelFormat::YUYV},
                                   {2, PixelFormat::YUYV, PixelFormat::GREY},
                                   {2, PixelFormat::YUYV, PixelFormat::BGR24}}) {
    const cv::Mat src = test::random_image(240, 160, channels, 31 + channels);
    const cv::Mat expected = run(map, src, in, out, {Interpolation::bilinear, nullptr, 0, Kernels::portable});
    for (Kernels kernels : {Kernels::fastest, Kernels::avx2})
      EXPECT_EQ(cv::norm(run(map, src, in, out, {Interpolation::bilinear, nullptr, 0, kernels}), expected, cv::NORM_INF), 0)
          << image::name(in) << "->" << image::name(out) << (kernels == Kernels::avx2 ? " (at most AVX2)" : " (fastest)");
  }
}

// Source strides beyond 2^15 bytes take the portable path inside the accelerated kernels
// (their window offsets are 16-bit products); the output must not change.
TEST(Remap, AcceleratedKernelsHandleHugeSourceStrides) {
  const UndistortMap map(model::Normalization(96, 40), model::DivisionModel(-0.3));
  for (auto [channels, format] : {std::pair{1, PixelFormat::GREY}, {3, PixelFormat::BGR24}}) {
    const cv::Mat compact = test::random_image(96, 40, channels, 77);
    cv::Mat wide(40, 40000 / channels, CV_8UC(channels), cv::Scalar::all(5));
    compact.copyTo(wide(cv::Rect(0, 0, 96, 40)));
    const cv::Mat padded = wide(cv::Rect(0, 0, 96, 40));
    ASSERT_GT(padded.step, 32767u);
    EXPECT_EQ(cv::norm(run(map, padded, format, format),
                       run(map, compact, format, format, {Interpolation::bilinear, nullptr, 0, Kernels::portable}), cv::NORM_INF),
              0)
        << image::name(format);
  }
}

TEST(Remap, RejectsMismatchedOrUnsupportedInput) {
  const UndistortMap map(model::Normalization(64, 48), model::DivisionModel(-0.2));
  const cv::Mat grey = test::random_image(64, 48, 1, 11), small = test::random_image(32, 48, 1, 12);
  image::Frame out;
  EXPECT_THROW(remap(map, view_of(small, PixelFormat::GREY), PixelFormat::GREY, out), Error);
  EXPECT_THROW(remap(map, view_of(grey, PixelFormat::GREY), PixelFormat::BGR24, out), Error);
  EXPECT_THROW(remap(map, view_of(grey, PixelFormat::GREY), PixelFormat::YUYV, out), Error);
  image::FrameView truncated = view_of(grey, PixelFormat::GREY);
  truncated.data = truncated.data.first(100);
  EXPECT_THROW(remap(map, truncated, PixelFormat::GREY, out), Error);
  std::vector<std::uint8_t> buffer(64 * 48 - 1);
  EXPECT_THROW(remap(map, view_of(grey, PixelFormat::GREY), {PixelFormat::GREY, buffer, 64}), Error);
  buffer.resize(64 * 48 * 2);
  EXPECT_THROW(remap(map, view_of(grey, PixelFormat::GREY), {PixelFormat::GREY, buffer, 63}), Error);
  const UndistortMap odd(model::Normalization(63, 48), model::DivisionModel(-0.2));
  const cv::Mat yuyv = test::random_image(63, 48, 2, 13);
  EXPECT_THROW(remap(odd, view_of(yuyv, PixelFormat::YUYV), PixelFormat::YUYV, out), Error);
  // 4:2:0 shares a chroma row between two rows: an odd height is refused, naming the format.
  const UndistortMap odd_rows(model::Normalization(64, 47), model::DivisionModel(-0.2));
  const cv::Mat nv12 = test::random_image(64, 72, 1, 14);  // 47 rows of Y and 24 of UV, and a spare one
  image::FrameView odd_nv12 = view_of(nv12, PixelFormat::NV12);
  odd_nv12.height = 47;
  try {
    remap(odd_rows, odd_nv12, PixelFormat::NV12, out);
    ADD_FAILURE() << "an NV12 source of odd height was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("NV12 sources need an even height"), std::string::npos) << e.what();
  }
  try {
    remap(map, view_of(small, PixelFormat::GREY), PixelFormat::GREY, out);
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("32x48"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace divcam::remap
