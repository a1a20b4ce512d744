// The synthetic camera's lenses (Eq. 3/6, Brown, Eq. 34-36) and projections (Eq. 1, 2):
// forward and backward maps are inverse to each other, and each equals its closed form.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "divcam/board/board.hpp"
#include "divcam/core/error.hpp"
#include "divcam/synth/board_scene.hpp"
#include "divcam/synth/camera.hpp"

namespace divcam::synth {
namespace {

std::vector<Lens> random_lenses(std::mt19937_64& rng, int count) {
  std::uniform_real_distribution<double> alpha(-0.6, 0.4), k(-0.3, 0.3);
  std::vector<Lens> lenses;
  for (int i = 0; i < count; ++i) {
    switch (i % 3) {
      case 0: lenses.push_back(DivisionLens{alpha(rng)}); break;
      case 1: lenses.push_back(BrownLens{k(rng), k(rng)}); break;
      default: lenses.push_back(IteratedLens{0.5 * alpha(rng), 0.5 * alpha(rng)}); break;
    }
  }
  return lenses;
}

TEST(Lens, UndistortInvertsDistortOnTheDomain) {
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> coord(-1.2, 1.2);
  int checked = 0;
  for (const Lens& lens : random_lenses(rng, 300)) {
    for (int i = 0; i < 50; ++i) {
      const Vec2 xi(coord(rng), coord(rng));
      const auto x = distort(lens, xi);
      if (!x) continue;
      const auto back = undistort(lens, *x);
      ASSERT_TRUE(back.has_value()) << lens_name(lens);
      EXPECT_LT((*back - xi).norm(), 1e-10 * (1 + xi.norm())) << lens_name(lens);
      ++checked;
    }
  }
  EXPECT_GT(checked, 10000);
}

TEST(Lens, MapsEqualTheirClosedForms) {
  std::mt19937_64 rng(32);
  std::uniform_real_distribution<double> coord(-0.7, 0.7), a(-0.3, 0.3), k(-0.1, 0.3);
  for (int i = 0; i < 1000; ++i) {
    const Vec2 x(coord(rng), coord(rng));
    const double r2 = x.squaredNorm();
    const double a1 = a(rng), a2 = a(rng);
    // Eq. 3.
    EXPECT_LT((*undistort(DivisionLens{a1}, x) - x / (1 + a1 * r2)).norm(), 1e-15);
    // Eq. 36: the two-step iterated model in one fraction.
    const auto iterated = undistort(IteratedLens{a1, a2}, x);
    ASSERT_TRUE(iterated.has_value());
    EXPECT_LT((*iterated - x / (1 + a1 * r2 + a2 * r2 / (1 + a1 * r2))).norm(), 1e-14);
    // Brown: x = xi (1 + k1 r^2 + k2 r^4) for the distortion (k1 >= -0.1: no fold here).
    const double k1 = k(rng), k2 = k(rng);
    const auto brown = distort(BrownLens{k1, k2}, x);
    ASSERT_TRUE(brown.has_value());
    EXPECT_LT((*brown - x * (1 + k1 * r2 + k2 * r2 * r2)).norm(), 1e-15);
  }
}

TEST(Lens, RefusesWhereTheLensFoldsOver) {
  // alpha > 0: |x| / (1 + alpha |x|^2) peaks at |x| = 1/sqrt(alpha); beyond, no ray.
  EXPECT_TRUE(undistort(DivisionLens{0.5}, Vec2(1.4, 0)).has_value());
  EXPECT_FALSE(undistort(DivisionLens{0.5}, Vec2(1.42, 0)).has_value());
  // alpha < 0: singular on C_alpha (Sec. 4.7), radius 1/sqrt(-alpha).
  EXPECT_FALSE(undistort(DivisionLens{-1.0}, Vec2(1.0, 0.0)).has_value());
  // Brown with k1 < 0 folds where 1 + 3 k1 r^2 = 0.
  const BrownLens brown{-0.25, 0.0};
  const double fold = std::sqrt(1.0 / 0.75);
  EXPECT_TRUE(distort(brown, Vec2(0.99 * fold, 0)).has_value());
  EXPECT_FALSE(distort(brown, Vec2(1.01 * fold, 0)).has_value());
  EXPECT_THROW(validate(Lens{DivisionLens{std::nan("")}}), Error);
}

TEST(Camera, ProjectInvertsRayForRandomCamerasAndPixels) {
  std::mt19937_64 rng(33);
  std::uniform_real_distribution<double> u(0, 1), angle(-0.5, 0.5), depth(0.5, 50), c(0.5, 2.0), off(-10, 10);
  int checked = 0;
  for (const Lens& lens : random_lenses(rng, 200)) {
    Camera camera;
    camera.width = 640 + static_cast<int>(u(rng) * 1280);
    camera.height = 480 + static_cast<int>(u(rng) * 600);
    camera.c = c(rng);
    camera.lens = lens;
    camera.center_offset_px = Vec2(off(rng), off(rng));
    camera.pose = look_at(Vec3(angle(rng), angle(rng), -3), Vec3(angle(rng), angle(rng), 1), -Vec3::UnitY(),
                          angle(rng));
    for (int i = 0; i < 20; ++i) {
      const Vec2 pixel(u(rng) * camera.width, u(rng) * camera.height);
      const auto ray = camera.ray(pixel);
      if (!ray) continue;
      const Vec3 world = camera.pose.inverse().apply(depth(rng) * ray->normalized());
      const auto back = camera.project(world);
      ASSERT_TRUE(back.has_value());
      EXPECT_LT((*back - pixel).norm(), 1e-7) << lens_name(lens);
      ++checked;
    }
  }
  EXPECT_GT(checked, 3000);
}

TEST(Camera, Eq2WithoutDistortionIsThePinhole) {
  Camera camera;  // identity pose, DivisionLens{0}
  const double f = camera.c * std::hypot(1280.0, 720.0) / 2;
  EXPECT_DOUBLE_EQ(camera.focal_px(), f);
  const Vec3 X(0.3, -0.2, 2.0);
  const Vec2 expected(639.5 + f * 0.3 / 2.0, 359.5 - f * 0.2 / 2.0);
  EXPECT_LT((*camera.project(X) - expected).norm(), 1e-9);
  EXPECT_FALSE(camera.project(Vec3(0, 0, -1)).has_value());  // behind the camera
}

TEST(Camera, LookAtCentersTheTargetWithUpUpwards) {
  Camera camera;
  camera.pose = look_at(Vec3(2, 5, 1), Vec3(-1, 0, 0.5), Vec3::UnitZ());
  EXPECT_LT((*camera.project(Vec3(-1, 0, 0.5)) - Vec2(639.5, 359.5)).norm(), 1e-9);
  EXPECT_LT(camera.project(Vec3(-1, 0, 1.0))->y(), 359.5);  // higher in the world: higher in the image
  EXPECT_LT((camera.center() - Vec3(2, 5, 1)).norm(), 1e-12);
  // Positive roll turns the scene counter-clockwise: a point right of the target moves up.
  Camera rolled = camera;
  rolled.pose = look_at(Vec3(2, 5, 1), Vec3(-1, 0, 0.5), Vec3::UnitZ(), 0.3);
  const Vec3 right = Vec3(-1, 0, 0.5) + (camera.pose.R.transpose() * Vec3::UnitX());
  EXPECT_LT(rolled.project(right)->y(), camera.project(right)->y() - 10);
}

TEST(Camera, ValidateNamesTheBadField) {
  Camera camera;
  camera.c = 0;
  EXPECT_THROW(camera.validate(), Error);
  camera = Camera{};
  camera.width = 1;
  EXPECT_THROW(camera.validate(), Error);
  camera = Camera{};
  camera.pose.R(0, 0) = 2;
  EXPECT_THROW(camera.validate(), Error);
}

TEST(FrameBoard, TheSheetFillsTheAskedShareOfTheImage) {
  const board::Board board(board::parse_board_spec("tags:4x6:0.08:0.3"));
  Camera camera;
  const Pose pose = frame_board(camera, board, 0.6);
  const auto low = camera.project(pose.apply(Vec3(board.sheet_min().x(), board.sheet_min().y(), 0)));
  const auto high = camera.project(pose.apply(Vec3(board.sheet_max().x(), board.sheet_max().y(), 0)));
  // The sheet is wider than tall relative to 16:9? Its larger relative side fills 60 %.
  const double share = std::max(std::abs(high->y() - low->y()) / 720.0, std::abs(high->x() - low->x()) / 1280.0);
  EXPECT_NEAR(share, 0.6, 1e-9);
  EXPECT_LT(high->y(), low->y());  // board y up is image up
}

}  // namespace
}  // namespace divcam::synth
