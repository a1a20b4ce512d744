// The LUT's positions against the paper's formulas (Eq. 1, Eq. 6, Eq. 35), its storage
// (quadrant symmetry of Eq. 1) and the output geometry policies.
#include <gtest/gtest.h>

#include <random>

#include "divcam/core/error.hpp"
#include "divcam/model/division.hpp"
#include "divcam/model/iterated.hpp"
#include "divcam/remap/undistort_map.hpp"
#include "reference.hpp"

namespace divcam::remap {
namespace {

using test::ExactMapping;

constexpr double kStep = 1.0 / UndistortMap::kOne;  // one LUT quantum in pixels (1/256)

// Every valid LUT position is the exact one rounded to the LUT's grid, and the LUT
// marks a pixel invalid only where the exact position is out of the domain, out of the
// source, or within half a quantum of the source border.
long expect_map_matches(const UndistortMap& map, const ExactMapping& exact) {
  std::vector<SourcePosition> scratch(map.width());
  long checked = 0;
  for (int v = 0; v < map.height(); ++v) {
    const SourcePosition* row = map.row(v, scratch.data());
    for (int u = 0; u < map.width(); ++u) {
      const auto e = exact(u, v);
      if (map.valid(row[u])) {
        if (!e) {
          ADD_FAILURE() << "valid LUT pixel outside the model's domain at " << u << "," << v;
          return -1;
        }
        if (std::abs(row[u].x * kStep - e->x) > kStep / 2 + 1e-9 ||
            std::abs(row[u].y * kStep - e->y) > kStep / 2 + 1e-9) {
          ADD_FAILURE() << "LUT (" << row[u].x * kStep << ", " << row[u].y * kStep << ") vs exact ("
                        << e->x << ", " << e->y << ") at " << u << "," << v;
          return -1;
        }
        ++checked;
      } else if (e && test::border_distance(*e, map.source_width(), map.source_height()) >= kStep / 2 + 1e-9) {
        ADD_FAILURE() << "invalid LUT pixel maps inside the source at " << u << "," << v;
        return -1;
      }
    }
  }
  return checked;
}

TEST(UndistortMap, PositionsAreEq6RoundedToTheLutQuantumForRandomLenses) {
  std::mt19937 rng(41);
  std::uniform_real_distribution<double> alpha(-0.5, 0.3), scale(0.6, 1.6);
  std::uniform_int_distribution<int> size(31, 260);
  for (int trial = 0; trial < 16; ++trial) {
    const double a = alpha(rng);
    const int w = size(rng), h = size(rng);
    OutputGeometry g;
    if (trial % 2) {
      g.policy = Policy::scale;
      g.scale = scale(rng);
    }
    const UndistortMap map(model::Normalization(w, h), model::DivisionModel(a), g);
    EXPECT_TRUE(map.symmetric());
    SCOPED_TRACE("alpha " + std::to_string(a) + " size " + std::to_string(w) + "x" + std::to_string(h));
    EXPECT_GT(expect_map_matches(map, {w, h, w, h, map.scale(), {0, 0}, [a](double r2) { return test::eq6_factor(a, r2); }}),
              w * h / 4);
  }
}

// A decentered model mirrors about its distortion center, taken to 1/512 px, with the
// output image centered on the whole or half pixel nearest it (undistort_map.hpp): every
// pixel of the map, stored or mirrored, is then the exact position rounded to the LUT's
// quantum, and the stored quadrant is the larger one.
TEST(UndistortMap, DecenteredModelMirrorsAboutItsCenterAndFollowsEq6) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> alpha(-0.5, 0.3), offset(-6, 6);
  const auto to_grid = [](double value, double per_pixel) { return std::round(value * per_pixel) / per_pixel; };
  for (int trial = 0; trial < 12; ++trial) {
    const double a = alpha(rng);
    const model::Vec2 c(offset(rng), offset(rng));
    const UndistortMap map(model::Normalization(120, 90, c), model::DivisionModel(a));
    EXPECT_TRUE(map.symmetric());
    // The larger quadrant: (60 + |2 dx| / 2) x (45 + |2 dy| / 2) of 120 x 90 pixels.
    const double stored = (60 + std::abs(to_grid(c.x(), 2)) + 1) * (45 + std::abs(to_grid(c.y(), 2)) + 1);
    EXPECT_LE(map.bytes_per_pixel(), 8.0 * stored / (120 * 90));
    test::ExactMapping exact{120, 90, 120, 90, 1.0, {to_grid(c.x(), 512), to_grid(c.y(), 512)},
                             [a](double r2) { return test::eq6_factor(a, r2); }};
    exact.output_offset = test::Point{to_grid(c.x(), 2), to_grid(c.y(), 2)};
    EXPECT_GT(expect_map_matches(map, exact), 120 * 90 / 4) << "center offset " << c.transpose();
  }
}

// The principal point is the output pixel that shows xi = 0: the output pixels on either
// side of it (point-mirrored about it) sample source positions whose mean is the
// distortion center, and it lies where the formula of output_geometry.hpp puts xi = 0.
TEST(UndistortMap, PrincipalPointShowsTheDistortionCenter) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> alpha(-0.5, 0.3), offset(-6, 6), scale(0.6, 1.5);
  for (int trial = 0; trial < 12; ++trial) {
    const model::Vec2 c(offset(rng), offset(rng));
    const UndistortMap map(model::Normalization(120, 90, c), model::DivisionModel(alpha(rng)),
                           {Policy::scale, scale(rng)});
    const model::Vec2 pp = map.principal_point();
    EXPECT_DOUBLE_EQ(pp.x(), 59.5 + std::round(2 * c.x()) / 2);
    EXPECT_DOUBLE_EQ(pp.y(), 44.5 + std::round(2 * c.y()) / 2);
    const int u0 = static_cast<int>(std::floor(pp.x())), v0 = static_cast<int>(std::floor(pp.y()));
    const int u1 = static_cast<int>(2 * pp.x()) - u0, v1 = static_cast<int>(2 * pp.y()) - v0;
    std::vector<SourcePosition> scratch0(map.width()), scratch1(map.width());
    const SourcePosition a = map.row(v0, scratch0.data())[u0], b = map.row(v1, scratch1.data())[u1];
    EXPECT_NEAR((a.x + b.x) * kStep / 2, 59.5 + c.x(), kStep) << "center offset " << c.transpose();
    EXPECT_NEAR((a.y + b.y) * kStep / 2, 44.5 + c.y(), kStep) << "center offset " << c.transpose();
  }
}

// A center less than 1/4 px off the middle leaves the output centered, while the source's
// center is off: a stored position just outside the source must still mirror to one
// outside, and one inside to one inside.
TEST(UndistortMap, ACenterJustOffTheMiddleMirrorsExactly) {
  for (const model::Vec2& c : {model::Vec2(-0.2, 0.1), model::Vec2(0.2, -0.24), model::Vec2(-0.1, -0.1)})
    for (double a : {-0.3, 0.2}) {
      const UndistortMap map(model::Normalization(64, 48, c), model::DivisionModel(a), {Policy::scale, 1.1});
      const auto to_quantum = [](double value) { return std::round(value * 512) / 512; };
      test::ExactMapping exact{64, 48, 64, 48, 1.1, {to_quantum(c.x()), to_quantum(c.y())},
                               [a](double r2) { return test::eq6_factor(a, r2); }};
      exact.output_offset = test::Point{0, 0};
      EXPECT_GT(expect_map_matches(map, exact), 64 * 48 / 4) << "center offset " << c.transpose() << " alpha " << a;
    }
}

TEST(UndistortMap, DecenteredFullHdMapTakesAboutTwoBytesPerPixel) {
  for (const model::Vec2& c : {model::Vec2(3.5, -2.0), model::Vec2(-17.3, 8.9), model::Vec2(40.2, 25.7)}) {
    const UndistortMap map(model::Normalization(1920, 1080, c), model::DivisionModel(-0.2));
    EXPECT_LT(map.bytes_per_pixel(), 2.0 * (1 + 2 * std::abs(c.x()) / 1920) * (1 + 2 * std::abs(c.y()) / 1080) + 0.01)
        << c.transpose();
  }
}

TEST(UndistortMap, IteratedModelFollowsEq35) {
  std::mt19937 rng(43);
  std::uniform_real_distribution<double> alpha(-0.3, 0.2);
  for (int trial = 0; trial < 8; ++trial) {
    const std::vector<double> alphas{alpha(rng), alpha(rng)};
    const UndistortMap map(model::Normalization(150, 100), model::IteratedDivisionModel(alphas));
    EXPECT_GT(expect_map_matches(map, {150, 100, 150, 100, 1.0, {0, 0}, [alphas](double r2) { return test::eq35_factor(alphas, r2); }}),
              150 * 100 / 4);
  }
}

TEST(UndistortMap, PincushionOutsideTheDomainOfEq6IsInvalid) {
  // alpha > 0: Eq. 6 needs |xi|^2 <= 1/(4 alpha); at scale 3 the output corners leave it.
  const double a = 0.3;
  OutputGeometry g{Policy::scale, 3.0};
  const UndistortMap map(model::Normalization(100, 80), model::DivisionModel(a), g);
  const cv::Mat mask = map.validity_mask();
  EXPECT_EQ(mask.at<std::uint8_t>(0, 0), 0);
  EXPECT_EQ(mask.at<std::uint8_t>(40, 50), 255);
  EXPECT_GT(expect_map_matches(map, {100, 80, 100, 80, 3.0, {0, 0}, [a](double r2) { return test::eq6_factor(a, r2); }}), 0);
}

TEST(UndistortMap, QuadrantStorageTakesTwoBytesPerPixel) {
  // Eq. 1 is symmetric about the sensor center: one quadrant of int32 pairs, 8 bytes per
  // four pixels.
  for (auto [w, h] : {std::pair{1920, 1080}, {1280, 720}, {640, 480}}) {
    const UndistortMap map(model::Normalization(w, h), model::DivisionModel(-0.2));
    EXPECT_DOUBLE_EQ(map.bytes_per_pixel(), 2.0);
  }
  // Odd sizes store the middle row and column once.
  const UndistortMap odd(model::Normalization(101, 51), model::DivisionModel(-0.2));
  EXPECT_EQ(odd.lut_bytes(), 8u * 51 * 26);
}

TEST(UndistortMap, ValidityMaskMarksExactlyTheInvalidPositions) {
  const UndistortMap map(model::Normalization(90, 60), model::DivisionModel(0.25),
                         {Policy::scale, 1.5});
  const cv::Mat mask = map.validity_mask();
  std::vector<SourcePosition> scratch(90);
  int invalid = 0;
  for (int v = 0; v < 60; ++v) {
    const SourcePosition* row = map.row(v, scratch.data());
    for (int u = 0; u < 90; ++u) {
      EXPECT_EQ(mask.at<std::uint8_t>(v, u), map.valid(row[u]) ? 255 : 0);
      invalid += !map.valid(row[u]);
    }
  }
  EXPECT_GT(invalid, 0);
}

TEST(UndistortMap, RejectsTinySources) {
  EXPECT_THROW(UndistortMap(model::Normalization(1, 10), model::DivisionModel(0.1)), Error);
  EXPECT_THROW(UndistortMap(model::Normalization(10, 1), model::DivisionModel(0.1)), Error);
}

// --- output geometry -----------------------------------------------------------------

TEST(OutputGeometry, ParsesPoliciesAndRejectsOthers) {
  EXPECT_EQ(parse_output_geometry("center").policy, Policy::center);
  EXPECT_EQ(parse_output_geometry("fit").policy, Policy::fit);
  EXPECT_EQ(parse_output_geometry("crop").policy, Policy::crop);
  const auto s = parse_output_geometry("scale:1.25");
  EXPECT_EQ(s.policy, Policy::scale);
  EXPECT_DOUBLE_EQ(s.scale, 1.25);
  for (const char* bad : {"", "Center", "scale:", "scale:0", "scale:-1", "scale:1x", "scale:nan", "zoom"})
    EXPECT_THROW(parse_output_geometry(bad), Error) << bad;
}

TEST(OutputGeometry, CenterKeepsScaleOne) {
  const UndistortMap map(model::Normalization(64, 48), model::DivisionModel(-0.3));
  EXPECT_EQ(map.scale(), 1.0);
}

// fit: the undistorted source border (Eq. 3) lies inside the output and touches its
// border, so no smaller scale would do.
TEST(OutputGeometry, FitShowsEverySourcePixelTightly) {
  std::mt19937 rng(44);
  std::uniform_real_distribution<double> alpha(-0.5, 0.3);
  for (int trial = 0; trial < 10; ++trial) {
    const double a = alpha(rng);
    const int w = 160, h = 100;
    const model::Normalization norm(w, h);
    const UndistortMap map(norm, model::DivisionModel(a), {Policy::fit});
    double extent = 0;
    const auto visit = [&](int pu, int pv) {
      const double d = std::hypot(w, h);
      const double x = (2.0 * pu + 1 - w) / d, y = (2.0 * pv + 1 - h) / d;  // Eq. 1
      const double f = 1.0 / (1 + a * (x * x + y * y));                       // Eq. 3
      const double ou = x * f / map.scale() * d / 2, ov = y * f / map.scale() * d / 2;
      extent = std::max({extent, std::abs(ou) / ((w - 1) / 2.0), std::abs(ov) / ((h - 1) / 2.0)});
    };
    for (int u = 0; u < w; ++u) {
      visit(u, 0);
      visit(u, h - 1);
    }
    for (int v = 0; v < h; ++v) {
      visit(0, v);
      visit(w - 1, v);
    }
    EXPECT_LE(extent, 1 + 1e-9) << a;
    EXPECT_GE(extent, 1 - 1e-9) << a;
  }
}

TEST(OutputGeometry, CropLeavesNoInvalidPixelTightly) {
  std::mt19937 rng(45);
  std::uniform_real_distribution<double> alpha(-0.5, 0.3);
  for (int trial = 0; trial < 10; ++trial) {
    const double a = alpha(rng);
    const model::Normalization norm(160, 100);
    const UndistortMap map(norm, model::DivisionModel(a), {Policy::crop});
    EXPECT_EQ(cv::countNonZero(map.validity_mask()), 160 * 100) << a;
    const UndistortMap larger(norm, model::DivisionModel(a), {Policy::scale, map.scale() * 1.01});
    EXPECT_LT(cv::countNonZero(larger.validity_mask()), 160 * 100) << a;
  }
}

TEST(OutputGeometry, FitFailsWhenTheSourceCrossesTheSingularCircle) {
  // alpha = -1.5: the corners (|x| = 1) lie beyond C_alpha (|x|^2 = 1/1.5), Sec. 4.7.
  EXPECT_THROW(UndistortMap(model::Normalization(80, 60), model::DivisionModel(-1.5), {Policy::fit}), Error);
}

TEST(OutputGeometry, ExplicitOutputSizeKeepsThePixelScale) {
  // At scale 1 an output pixel is a source pixel at the center: with alpha = 0 a larger
  // output shows the source centered with a border of invalid pixels.
  const UndistortMap map(model::Normalization(40, 30), model::DivisionModel(0.0), {Policy::center, 1.0, 60, 50});
  EXPECT_EQ(map.width(), 60);
  EXPECT_EQ(map.height(), 50);
  EXPECT_EQ(cv::countNonZero(map.validity_mask()), 40 * 30);
  std::vector<SourcePosition> scratch(60);
  EXPECT_EQ(map.row(10, scratch.data())[10].x, 0);
  EXPECT_EQ(map.row(10, scratch.data())[10].y, 0);
}

}  // namespace
}  // namespace divcam::remap
