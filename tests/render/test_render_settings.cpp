// Render settings are validated at the boundary with messages naming the setting; the camera math (look-at,
// perspective, pixel mapping, preset framing) is checked against hand-derived values.
#include <cmath>
#include <limits>
#include <numbers>

#include <gtest/gtest.h>

#include "render/camera.h"
#include "render/demo_scene.h"
#include "render/render_settings.h"
#include "render/snapshot.h"
#include "tests/render/render_test_util.h"
#include "common/units.h"

namespace stalklab::render {
namespace {

using test::expect_throw_containing;

TEST(RenderSettings, DefaultsAreValid) { EXPECT_NO_THROW(RenderSettings{}.validate()); }

TEST(RenderSettings, BadSizesAreRejectedNamingTheSetting) {
  for (const int w : {0, -5, kMaxImageSide + 1}) {
    RenderSettings s;
    s.width = w;
    expect_throw_containing<std::invalid_argument>([&] { s.validate(); }, {"width", std::to_string(w).c_str(), "1..8192"});
  }
  RenderSettings s;
  s.height = 0;
  expect_throw_containing<std::invalid_argument>([&] { s.validate(); }, {"height = 0"});
  s = {};
  s.supersample = 0;
  expect_throw_containing<std::invalid_argument>([&] { s.validate(); }, {"supersample"});
  s = {};
  s.width = 8000;
  s.supersample = 3;  // 24000 px framebuffer
  expect_throw_containing<std::invalid_argument>([&] { s.validate(); }, {"supersample", "16384"});
}

TEST(RenderSettings, BadFieldOfViewIsRejected) {
  for (const double fov : {0.0, -10.0, 180.0, 200.0, std::numeric_limits<double>::quiet_NaN()}) {
    RenderSettings s;
    s.fov_deg = fov;
    expect_throw_containing<std::invalid_argument>([&] { s.validate(); }, {"fov_deg", "(0, 180)"});
  }
  RenderSettings s;
  s.fov_deg = 179.0;
  EXPECT_NO_THROW(s.validate());
}

TEST(RenderSettings, BadFreeCamerasAreRejected) {
  RenderSettings s;
  s.camera = CameraPreset::kFree;
  s.eye = {0.01, 0.02, 0.03};
  s.target = s.eye;
  expect_throw_containing<std::invalid_argument>([&] { s.validate(); }, {"eye", "target", "coincide"});
  s.target = {0.01, 0.02, 0.0};  // looking straight down -z
  s.up = {0, 0, 1};
  expect_throw_containing<std::invalid_argument>([&] { s.validate(); }, {"up", "parallel"});
  s.up = {0, 0, 0};
  expect_throw_containing<std::invalid_argument>([&] { s.validate(); }, {"zero vector"});
  s.up = {0, 1, 0};
  EXPECT_NO_THROW(s.validate());
  s.eye.x() = std::numeric_limits<double>::infinity();
  expect_throw_containing<std::invalid_argument>([&] { s.validate(); }, {"finite"});
  // A preset ignores eye/target/up, so the same values do not matter there.
  s.camera = CameraPreset::kSide;
  EXPECT_NO_THROW(s.validate());
}

TEST(RenderSettings, OtherRangesAreChecked) {
  RenderSettings s;
  s.color_min = 2.0;
  s.color_max = 1.0;
  expect_throw_containing<std::invalid_argument>([&] { s.validate(); }, {"color_min", "below"});
  s = {};
  s.frame_margin = 0.5;
  expect_throw_containing<std::invalid_argument>([&] { s.validate(); }, {"frame_margin"});
  s = {};
  s.follow_window_m = 0.0;
  expect_throw_containing<std::invalid_argument>([&] { s.validate(); }, {"follow_window_m"});
  s = {};
  s.broken_bond_marker_scale = 0.0;
  expect_throw_containing<std::invalid_argument>([&] { s.validate(); }, {"broken_bond_marker_scale"});
}

TEST(RenderSettings, NamesRoundTripAndUnknownNamesListTheValidOnes) {
  for (const ColorBy c : {ColorBy::kGroup, ColorBy::kDamage, ColorBy::kStress, ColorBy::kSpeed})
    EXPECT_EQ(parse_color_by(to_string(c)), c);
  for (const CameraPreset c :
       {CameraPreset::kSide, CameraPreset::kEnd, CameraPreset::kIso, CameraPreset::kFollow, CameraPreset::kFree})
    EXPECT_EQ(parse_camera_preset(to_string(c)), c);
  expect_throw_containing<std::invalid_argument>([] { parse_color_by("velocity"); }, {"velocity", "speed", "damage"});
  expect_throw_containing<std::invalid_argument>([] { parse_camera_preset("top"); }, {"top", "side", "iso", "free"});
  RenderSettings s;
  s.camera = CameraPreset::kIso;
  s.color_by = ColorBy::kDamage;
  s.cutaway = true;
  EXPECT_EQ(settings_tag(s), "iso_damage_cut");
}

// gluLookAt / gluPerspective written out by hand for one case.
TEST(RenderCamera, MatricesMatchTheClosedForm) {
  const Eigen::Vector3d eye(0.0, -0.1, 0.0), target(0.0, 0.0, 0.0), up(0.0, 0.0, 1.0);
  const Eigen::Matrix4d v = look_at(eye, target, up);
  // Looking along +y with z up: view x = world x, view y = world z, view z = -world y, eye at the origin.
  Eigen::Matrix4d expected;
  expected << 1, 0, 0, 0,  //
      0, 0, 1, 0,          //
      0, -1, 0, -0.1,      //
      0, 0, 0, 1;
  EXPECT_LT((v - expected).cwiseAbs().maxCoeff(), 1e-15) << v;
  const double fov = units::radians(60.0), f = 1.0 / std::tan(fov / 2);
  const Eigen::Matrix4d p = perspective(fov, 2.0, 0.01, 1.0);
  EXPECT_NEAR(p(0, 0), f / 2.0, 1e-15);
  EXPECT_NEAR(p(1, 1), f, 1e-15);
  EXPECT_NEAR(p(2, 2), -1.01 / 0.99, 1e-15);
  EXPECT_NEAR(p(2, 3), -0.02 / 0.99, 1e-15);
  EXPECT_EQ(p(3, 2), -1.0);
}

TEST(RenderCamera, ProjectMapsTheTargetToTheImageCentreAndUpToUp) {
  CameraView c;
  c.eye = {0.02, -0.1, 0.01};
  c.target = {0.02, 0.0, 0.01};
  c.up = {0, 0, 1};
  c.width = 640;
  c.height = 480;
  c.fov_y_deg = 40.0;
  c.near_m = 0.01;
  c.far_m = 1.0;
  Eigen::Vector2d px;
  double depth = -1;
  ASSERT_TRUE(c.project(c.target, px, &depth));
  EXPECT_NEAR(px.x(), 320.0, 1e-9);
  EXPECT_NEAR(px.y(), 240.0, 1e-9);
  EXPECT_GT(depth, 0.0);
  EXPECT_LT(depth, 1.0);
  // A point 1 cm above the target at distance 0.1 m: tan = 0.1, pixels = 0.1 / tan(20 deg) * 240 above centre.
  ASSERT_TRUE(c.project(c.target + Eigen::Vector3d(0, 0, 0.01), px));
  EXPECT_NEAR(px.y(), 240.0 - 0.1 / std::tan(units::radians(20.0)) * 240.0, 1e-6);
  // +x appears to the right in this view.
  ASSERT_TRUE(c.project(c.target + Eigen::Vector3d(0.01, 0, 0), px));
  EXPECT_GT(px.x(), 320.0);
  // Behind the eye: not projected.
  EXPECT_FALSE(c.project(c.eye - Eigen::Vector3d(0, 0.05, 0), px));
}

TEST(RenderCamera, PresetsFrameEveryParticleTightly) {
  DemoSceneSpec spec;
  spec.particles = 3000;
  spec.length = 20e-3;
  const Snapshot s = make_demo_snapshot(spec);
  const Box3 box = particle_bounds(s);
  for (const CameraPreset preset : {CameraPreset::kSide, CameraPreset::kEnd, CameraPreset::kIso}) {
    RenderSettings st;
    st.camera = preset;
    const CameraView c = resolve_camera(s, st);
    double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d corner((k & 1) ? box.max.x() : box.min.x(), (k & 2) ? box.max.y() : box.min.y(),
                                   (k & 4) ? box.max.z() : box.min.z());
      Eigen::Vector2d px;
      double depth = 0;
      ASSERT_TRUE(c.project(corner, px, &depth)) << to_string(preset);
      EXPECT_GT(depth, 0.0);
      EXPECT_LT(depth, 1.0);  // inside the clip planes
      x0 = std::min(x0, px.x());
      x1 = std::max(x1, px.x());
      y0 = std::min(y0, px.y());
      y1 = std::max(y1, px.y());
    }
    EXPECT_GE(x0, 0.0) << to_string(preset);
    EXPECT_LE(x1, st.width) << to_string(preset);
    EXPECT_GE(y0, 0.0) << to_string(preset);
    EXPECT_LE(y1, st.height) << to_string(preset);
    // Tight: the box spans the image but for the margin in at least one direction.
    const double fill = std::max((x1 - x0) / st.width, (y1 - y0) / st.height);
    EXPECT_GT(fill, 0.8) << to_string(preset);
  }
}

TEST(RenderCamera, SideViewLooksAlongYWithZUpAndFollowCentresOnTheFocus) {
  DemoSceneSpec spec;
  spec.particles = 2000;
  spec.length = 15e-3;
  const Snapshot s = make_demo_snapshot(spec);
  RenderSettings st;
  const CameraView side = resolve_camera(s, st);
  EXPECT_NEAR((side.forward() - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((side.up - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-12);
  st.camera = CameraPreset::kFollow;
  st.follow_window_m = 5e-3;
  const CameraView follow = resolve_camera(s, st);
  Eigen::Vector2d px;
  ASSERT_TRUE(s.has_focus);
  ASSERT_TRUE(follow.project(s.focus.cast<double>(), px));
  EXPECT_NEAR(px.x(), st.width / 2.0, 1e-6);
  EXPECT_NEAR(px.y(), st.height / 2.0, 1e-6);
  // 5 mm of height at the focus fill the image's height.
  Eigen::Vector2d top;
  ASSERT_TRUE(follow.project(s.focus.cast<double>() + Eigen::Vector3d(0, 0, 2.5e-3), top));
  EXPECT_NEAR(top.y(), 0.0, 1e-6);
}

TEST(RenderCamera, LockFramingKeepsTheCameraWhenTheStalkMoves) {
  DemoSceneSpec spec;
  spec.particles = 1000;
  spec.length = 10e-3;
  Snapshot a = make_demo_snapshot(spec);
  RenderSettings st;
  st.camera = CameraPreset::kIso;
  const RenderSettings locked = lock_framing(st, a);
  EXPECT_FALSE(locked.frame_box.empty());
  Snapshot b = a;
  for (auto& p : b.position) p.z() -= 1e-3f;  // the stalk sags
  const CameraView ca = resolve_camera(a, locked), cb = resolve_camera(b, locked);
  EXPECT_LT((ca.eye - cb.eye).norm(), 1e-15);
  EXPECT_LT((ca.target - cb.target).norm(), 1e-15);
  // Unlocked, the camera follows the stalk.
  EXPECT_GT((resolve_camera(a, st).target - resolve_camera(b, st).target).norm(), 1e-4);
  // A free camera is never locked.
  st.camera = CameraPreset::kFree;
  EXPECT_TRUE(lock_framing(st, a).frame_box.empty());
}

TEST(RenderCamera, EmptySceneGetsADefaultView) {
  const Snapshot empty;
  const CameraView c = resolve_camera(empty, RenderSettings{});
  EXPECT_TRUE(c.eye.allFinite());
  EXPECT_GT(c.far_m, c.near_m);
  EXPECT_GT(c.near_m, 0.0);
}

}  // namespace
}  // namespace stalklab::render
