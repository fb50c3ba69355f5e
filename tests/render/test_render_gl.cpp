// Frames through OSMesa: a golden image of a fixed scene (with a tolerance, and a check that an altered scene
// fails it), a sphere landing on the pixel the camera matrices predict, depth order, cut-away, empty and very
// large scenes, determinism. Built without OSMesa, rendering must say why it cannot.
#include <cstdlib>
#include <numbers>

#include <gtest/gtest.h>

#include "render/camera.h"
#include "render/colormap.h"
#include "render/demo_scene.h"
#include "render/renderer.h"
#include "tests/render/render_test_util.h"
#include "common/units.h"

namespace stalklab::render {
namespace {

namespace fs = std::filesystem;
using test::count_not;

#define REQUIRE_RENDERING()                                                                           \
  do {                                                                                                \
    if (!rendering_available()) GTEST_SKIP() << "rendering unavailable: " << rendering_unavailable_reason(); \
  } while (0)

TEST(RenderGl, AvailableOrSaysWhyNot) {
  if (rendering_available()) {
    EXPECT_TRUE(rendering_unavailable_reason().empty());
    Renderer r;
    RenderSettings st;
    st.width = 32;
    st.height = 16;
    const Image img = r.render(Snapshot{}, st);
    EXPECT_EQ(img.width, 32);
    EXPECT_NE(r.describe().find("llvmpipe"), std::string::npos) << r.describe();
  } else {
    const std::string why = rendering_unavailable_reason();
    EXPECT_FALSE(why.empty());
    test::expect_throw_containing<std::runtime_error>([] { render(Snapshot{}, RenderSettings{}); }, {"OSMesa"});
#if !STALKLAB_TEST_HAVE_OSMESA
    EXPECT_NE(why.find("STALKLAB_WITH_OSMESA=OFF"), std::string::npos) << why;
    EXPECT_NE(why.find("libosmesa6-dev"), std::string::npos) << why;
#endif
  }
}

TEST(RenderGl, BadSettingsAreRejectedBeforeAnythingIsDrawn) {
  RenderSettings st;
  st.width = 0;
  test::expect_throw_containing<std::invalid_argument>([&] { render(Snapshot{}, st); }, {"width = 0"});
  st = {};
  st.camera = CameraPreset::kFree;
  st.target = st.eye;
  test::expect_throw_containing<std::invalid_argument>([&] { render(Snapshot{}, st); }, {"coincide"});
}

// The fixed scene of the golden image: 2500 particles of the demo stalk, iso view, colour by damage, stamp and
// legend on, 400 x 225 px.
Snapshot golden_snapshot(double travel_m = 2.2e-3) {
  DemoSceneSpec spec;
  spec.particles = 2500;
  spec.length = 10e-3;
  spec.tool_travel_m = travel_m;
  return make_demo_snapshot(spec);
}

RenderSettings golden_settings() {
  RenderSettings st;
  st.width = 400;
  st.height = 225;
  st.camera = CameraPreset::kIso;
  st.color_by = ColorBy::kDamage;
  return st;
}

// Tolerances: llvmpipe's output may differ in the last bits between CPUs (vector width, FMA), and by a pixel or
// two along edges. A real change of the scene or the shading moves far more.
constexpr double kMaxMeanAbs = 1.5;          // mean channel difference [0..255]
constexpr double kMaxFractionDiffering = 0.01;  // pixels off by more than 24 in some channel

TEST(RenderGl, GoldenImageOfAFixedScene) {
  REQUIRE_RENDERING();
  const fs::path golden = fs::path(STALKLAB_RENDER_GOLDEN_DIR) / "demo_iso_damage_400x225.png";
  const Image img = render(golden_snapshot(), golden_settings());
  if (const char* update = std::getenv("STALKLAB_UPDATE_GOLDEN"); update && std::string(update) == "1") {
    write_png(img, golden, 9);
    GTEST_SKIP() << "golden image regenerated: " << golden;
  }
  ASSERT_TRUE(fs::exists(golden)) << golden << " is missing; regenerate it with STALKLAB_UPDATE_GOLDEN=1";
  const Image ref = read_png(golden);
  const ImageDifference d = compare_images(img, ref);
  EXPECT_LE(d.mean_abs, kMaxMeanAbs) << "mean |difference| " << d.mean_abs;
  EXPECT_LE(d.fraction_differing, kMaxFractionDiffering) << "fraction of differing pixels " << d.fraction_differing;
  if (d.mean_abs > kMaxMeanAbs || d.fraction_differing > kMaxFractionDiffering) {
    const fs::path got = fs::temp_directory_path() / "stalklab_golden_actual.png";
    write_png(img, got);
    ADD_FAILURE() << "this run's frame: " << got << " (regenerate with STALKLAB_UPDATE_GOLDEN=1 if the change is meant)";
  }
  // The golden image is not a blank frame: the stalk, blade and plate cover a good part of it.
  const Rgb8 bg = golden_settings().background;
  EXPECT_GT(count_not(ref, bg), ref.width * ref.height / 10);
}

TEST(RenderGl, GoldenComparisonCatchesAChangedScene) {
  REQUIRE_RENDERING();
  const Image ref = render(golden_snapshot(), golden_settings());
  // The blade 0.6 mm lower (more damage, markers, a moved blade).
  ImageDifference d = compare_images(render(golden_snapshot(2.8e-3), golden_settings()), ref);
  EXPECT_TRUE(d.mean_abs > kMaxMeanAbs || d.fraction_differing > kMaxFractionDiffering)
      << d.mean_abs << " " << d.fraction_differing;
  // Another colouring of the same scene.
  RenderSettings st = golden_settings();
  st.color_by = ColorBy::kGroup;
  d = compare_images(render(golden_snapshot(), st), ref);
  EXPECT_TRUE(d.mean_abs > kMaxMeanAbs && d.fraction_differing > kMaxFractionDiffering)
      << d.mean_abs << " " << d.fraction_differing;
  // The camera turned by 2 degrees of field of view.
  st = golden_settings();
  st.fov_deg += 2.0;
  d = compare_images(render(golden_snapshot(), st), ref);
  EXPECT_GT(d.fraction_differing, kMaxFractionDiffering) << d.fraction_differing;
}

TEST(RenderGl, IsDeterministic) {
  REQUIRE_RENDERING();
  const Image a = render(golden_snapshot(), golden_settings());
  Renderer other;
  const Image b = other.render(golden_snapshot(), golden_settings());
  EXPECT_EQ(a.rgba, b.rgba);
}

Snapshot one_sphere(const Eigen::Vector3f& p, float r, std::uint16_t group = 0) {
  Snapshot s;
  s.position = {p};
  s.radius = {r};
  s.group = {group};
  s.speed = {0.0f};
  s.damage = {0.0f};
  return s;
}

RenderSettings bare(int w, int h) {
  RenderSettings st;
  st.width = w;
  st.height = h;
  st.legend = false;
  st.stamp = false;
  st.background = {0, 0, 0};
  return st;
}

// Centroid and count of the pixels that are not background.
Eigen::Vector2d centroid(const Image& img, int& count) {
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  count = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      if (test::channel_distance(img.pixel(x, y), {0, 0, 0}) > 8) {
        sum += Eigen::Vector2d(x + 0.5, y + 0.5);
        ++count;
      }
  return count ? Eigen::Vector2d(sum / count) : sum;
}

TEST(RenderGl, ASphereLandsOnItsProjectedPixel) {
  REQUIRE_RENDERING();
  RenderSettings st = bare(640, 480);
  st.camera = CameraPreset::kFree;
  st.eye = {0.01, -0.06, 0.02};
  st.target = {0.0, 0.0, 0.0};
  st.up = {0, 0, 1};
  st.fov_deg = 40.0;
  for (const Eigen::Vector3f& p : {Eigen::Vector3f(0.003f, 0.002f, -0.001f), Eigen::Vector3f(-0.008f, 0.01f, 0.006f)}) {
    const float r = 0.25e-3f;
    const Snapshot s = one_sphere(p, r);
    const CameraView cam = resolve_camera(s, st);
    Eigen::Vector2d expected;
    ASSERT_TRUE(cam.project(p.cast<double>(), expected));

    // The same pixel from the matrices written out by hand (gluLookAt, gluPerspective, viewport).
    const Eigen::Vector3d e = st.eye, f = (st.target - st.eye).normalized();
    const Eigen::Vector3d side = f.cross(st.up).normalized(), u = side.cross(f);
    const Eigen::Vector3d d = p.cast<double>() - e;
    const double depth = d.dot(f), t = std::tan(0.5 * units::radians(st.fov_deg));
    const double ndc_x = d.dot(side) / depth / (t * 640.0 / 480.0), ndc_y = d.dot(u) / depth / t;
    EXPECT_NEAR(expected.x(), (ndc_x + 1) * 320.0, 1e-9);
    EXPECT_NEAR(expected.y(), (1 - ndc_y) * 240.0, 1e-9);

    const Image img = render(s, st);
    int n = 0;
    const Eigen::Vector2d c = centroid(img, n);
    // Its disc: radius r f / depth in pixels (f = 240 / tan(fov/2)), about 4.5 px here.
    const double r_px = r / depth * 240.0 / t;
    EXPECT_NEAR(n, std::numbers::pi * r_px * r_px, 0.25 * std::numbers::pi * r_px * r_px);
    EXPECT_NEAR(c.x(), expected.x(), 0.5) << "sphere at " << p.transpose();
    EXPECT_NEAR(c.y(), expected.y(), 0.5) << "sphere at " << p.transpose();
    // The pixel under the projected centre is the sphere's colour family (group 0), not background.
    const Rgba8 at = img.pixel(static_cast<int>(expected.x()), static_cast<int>(expected.y()));
    EXPECT_GT(test::channel_distance(at, {0, 0, 0}), 40);
  }
}

TEST(RenderGl, NearerSpheresHideFartherOnesAndIntersectionsAreExact) {
  REQUIRE_RENDERING();
  RenderSettings st = bare(200, 200);
  st.camera = CameraPreset::kFree;
  st.eye = {0, -0.02, 0};
  st.target = {0, 0, 0};
  st.fov_deg = 20;
  // Group 1 sphere in front (y = -1 mm), group 0 behind (y = +1 mm), both on the axis: the front one shows.
  Snapshot s = one_sphere({0, 1e-3f, 0}, 1e-3f, 0);
  s.position.push_back({0, -1e-3f, 0});
  s.radius.push_back(0.6e-3f);
  s.group.push_back(1);
  s.speed.push_back(0);
  s.damage.push_back(0);
  Image img = render(s, st);
  const Rgb8 front = group_color(1), back = group_color(0);
  auto closer_to = [](Rgba8 px, Rgb8 a, Rgb8 b) { return test::channel_distance(px, a) < test::channel_distance(px, b); };
  EXPECT_TRUE(closer_to(img.pixel(100, 100), front, back));
  // Drawn in the other order, the same.
  std::swap(s.position[0], s.position[1]);
  std::swap(s.radius[0], s.radius[1]);
  std::swap(s.group[0], s.group[1]);
  img = render(s, st);
  EXPECT_TRUE(closer_to(img.pixel(100, 100), front, back));
  // Two equal spheres side by side overlapping in depth: the boundary between them is where the surfaces meet
  // (true per-pixel depth), so each covers its own half of the image.
  Snapshot t = one_sphere({-0.5e-3f, 0.0f, 0}, 0.8e-3f, 0);
  t.position.push_back({0.5e-3f, 0.0f, 0});
  t.radius.push_back(0.8e-3f);
  t.group.push_back(1);
  t.speed.push_back(0);
  t.damage.push_back(0);
  img = render(t, st);
  EXPECT_TRUE(closer_to(img.pixel(90, 100), back, front));
  EXPECT_TRUE(closer_to(img.pixel(110, 100), front, back));
}

TEST(RenderGl, CutAwayShowsTheInside) {
  REQUIRE_RENDERING();
  DemoSceneSpec spec;
  spec.particles = 6000;
  spec.length = 12e-3;
  spec.rind_thickness = 0.7e-3;  // two to three particle layers: an opaque rind in the side view
  spec.meshes = false;
  const Snapshot s = make_demo_snapshot(spec);
  RenderSettings st = bare(320, 180);
  st.background = {236, 238, 241};
  st.show_broken_bonds = false;
  st.camera = CameraPreset::kSide;
  const Rgb8 pith = group_color(0), rind = group_color(1);
  // The centre of the side view: rind on the outside, pith once the near half is cut away.
  auto count_near = [](const Image& img, Rgb8 c) {
    int n = 0;
    for (int y = 80; y < 100; ++y)
      for (int x = 140; x < 180; ++x) {
        const Rgba8 p = img.pixel(x, y);
        const double m = std::max({p[0], p[1], p[2], std::uint8_t{1}}) / static_cast<double>(std::max({c[0], c[1], c[2]}));
        int d = 0;  // compare hue: scale the shaded pixel to the base colour's brightness
        for (int k = 0; k < 3; ++k) d = std::max(d, std::abs(static_cast<int>(p[k] / m) - c[k]));
        n += d < 40;
      }
    return n;
  };
  const Image whole = render(s, st);
  st.cutaway = true;
  const Image cut = render(s, st);
  EXPECT_GT(count_near(whole, rind), 10 * std::max(1, count_near(whole, pith)));
  EXPECT_GT(count_near(cut, pith), 10 * std::max(1, count_near(cut, rind)));
}

TEST(RenderGl, EmptySceneIsJustTheBackground) {
  REQUIRE_RENDERING();
  const RenderSettings st = bare(64, 48);
  const Image img = render(Snapshot{}, st);
  EXPECT_EQ(count_not(img, st.background, 0), 0);
  // With the overlay: text and legend, nothing else, no crash.
  RenderSettings with_text = st;
  with_text.legend = true;
  with_text.stamp = true;
  EXPECT_GT(count_not(render(Snapshot{}, with_text), st.background, 0), 0);
  // Meshes only (no particles).
  Snapshot tools;
  tools.meshes.push_back(ellipsoid_snapshot("fruit", {0, 0, 0}, {0.02, 0.02, 0.03}));
  EXPECT_GT(count_not(render(tools, st), st.background), 64 * 48 / 8);
}

TEST(RenderGl, VeryLargeSceneDoesNotCrash) {
  REQUIRE_RENDERING();
  DemoSceneSpec spec;
  spec.particles = 200000;
  spec.length = 43.84e-3;
  const Snapshot s = make_demo_snapshot(spec);
  ASSERT_EQ(s.n_particles(), 200000);
  RenderSettings st = bare(160, 90);
  st.camera = CameraPreset::kEnd;  // every particle behind every other: the most overdraw
  Renderer r;
  const Image img = r.render(s, st);
  EXPECT_GT(count_not(img, st.background), 160 * 90 / 5);
  st.camera = CameraPreset::kIso;
  st.color_by = ColorBy::kSpeed;
  st.supersample = 2;
  EXPECT_GT(count_not(r.render(s, st), st.background), 160 * 90 / 10);
}

TEST(RenderGl, SupersampleKeepsTheSizeAndSmoothsEdges) {
  REQUIRE_RENDERING();
  RenderSettings st = bare(120, 80);
  st.camera = CameraPreset::kFree;
  st.eye = {0, -0.02, 0};
  st.target = {0, 0, 0};
  const Snapshot s = one_sphere({0, 0, 0}, 1e-3f);
  const Image a = render(s, st);
  st.supersample = 3;
  const Image b = render(s, st);
  EXPECT_EQ(b.width, 120);
  EXPECT_EQ(b.height, 80);
  // Edge pixels take intermediate values only with supersampling: count distinct grey levels of red.
  auto levels = [](const Image& img) {
    std::vector<int> seen(256, 0);
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x) seen[img.pixel(x, y)[1]] = 1;
    return std::count(seen.begin(), seen.end(), 1);
  };
  EXPECT_GT(levels(b), levels(a));
  EXPECT_LT(compare_images(a, b).mean_abs, 3.0);  // the same picture
}

}  // namespace
}  // namespace stalklab::render
