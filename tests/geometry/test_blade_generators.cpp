// Cutter blades: every one a clean solid (each edge used by exactly two triangles, in opposite directions;
// outward normals), volumes against the closed-form sheared-prism volume, and the edge where the convention
// puts it (lowest point z = 0, slope tan(sliding_angle), notch apex at y = 0, tooth tips one pitch apart).
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "geometry/blade_generators.h"
#include "tests/geometry/geometry_test_util.h"
#include "common/units.h"

namespace stalklab::geometry {
namespace {

using test::signed_volume;
constexpr double kDeg = units::kDegree;

// Closed and consistently wound, checked edge by edge: every directed edge (i, j) appears once and its reverse
// (j, i) once; nothing degenerate or unreferenced (validate), and positive volume (outward normals).
void expect_clean_solid(TriangleMesh mesh, const std::string& what) {
  SCOPED_TRACE(what);
  std::map<std::pair<int, int>, int> directed;
  for (const Triangle& t : mesh.triangles()) {
    for (int c = 0; c < 3; ++c) ++directed[{t[c], t[(c + 1) % 3]}];
  }
  int bad = 0;
  for (const auto& [edge, count] : directed) {
    const auto reverse = directed.find({edge.second, edge.first});
    if (count != 1 || reverse == directed.end() || reverse->second != 1) ++bad;
  }
  EXPECT_EQ(bad, 0) << "edges not shared by exactly two oppositely oriented triangles";
  const int before = mesh.num_triangles();
  ValidateOptions refuse;
  refuse.degenerate = DegeneratePolicy::kRefuse;
  const MeshReport report = mesh.validate(refuse);
  EXPECT_EQ(report.n_triangles, before);
  EXPECT_TRUE(report.closed()) << report.summary();
  EXPECT_TRUE(report.consistently_wound()) << report.summary();
  EXPECT_EQ(report.n_unreferenced_vertices, 0) << report.summary();
  EXPECT_GT(signed_volume(mesh), 0.0) << "normals point inward";
}

void expect_relative(double got, double expected, double tolerance, const std::string& what) {
  EXPECT_LE(std::abs(got - expected), tolerance * std::abs(expected)) << what << ": " << got << " vs " << expected;
}

// Section area [m^2] of a sharp symmetric blade of `height`: rectangle above the bevel + the bevel's triangle.
double sharp_section_area(const BladeProfileParams& p, double height) {
  const double bevel = 0.5 * p.thickness / std::tan(0.5 * p.wedge_angle);
  return p.thickness * (height - bevel) + 0.5 * p.thickness * bevel;
}

// Shoelace area [m^2] of the straight blade's section (any edge radius) at the blade's height.
double section_area(const BladeProfileParams& p) {
  ShearBladeParams s;
  s.height = p.height;
  s.thickness = p.thickness;
  s.wedge_angle = p.wedge_angle;
  s.edge_radius = p.edge_radius;
  s.edge_segments = p.edge_segments;
  const std::vector<Eigen::Vector2d> q = shear_blade_section(s);
  double twice = 0.0;
  for (std::size_t i = 0; i < q.size(); ++i) {
    const Eigen::Vector2d& a = q[i];
    const Eigen::Vector2d& b = q[(i + 1) % q.size()];
    twice += a.x() * b.y() - b.x() * a.y();
  }
  return 0.5 * twice;
}

// The vertices of a sharp blade's edge line: x = 0 and below the top.
std::vector<Eigen::Vector3d> edge_vertices(const TriangleMesh& m, double height, double x = 0.0) {
  std::vector<Eigen::Vector3d> out;
  for (const Eigen::Vector3d& v : m.vertices()) {
    if (v.x() == x && v.z() < height) out.push_back(v);
  }
  return out;
}

// The MeshError message of `make`, empty if it did not throw.
std::string error_of(const std::function<void()>& make) {
  try {
    make();
  } catch (const MeshError& e) {
    return e.what();
  }
  return "";
}

void expect_error(const std::function<void()>& make, const std::vector<std::string>& parts) {
  const std::string message = error_of(make);
  SCOPED_TRACE(message);
  ASSERT_FALSE(message.empty()) << "accepted";
  for (const std::string& p : parts) EXPECT_NE(message.find(p), std::string::npos) << "missing '" << p << "'";
}

TEST(BladeGenerators, StraightBladeIsTheShearBlade) {
  BladeProfileParams p;
  p.width_segments = 4;
  const TriangleMesh m = make_straight_blade(p);
  expect_clean_solid(m, "straight");
  EXPECT_EQ(m.source(), "generated:straight_blade");
  expect_relative(signed_volume(m), sharp_section_area(p, p.height) * p.width, 1e-9, "volume");
  EXPECT_EQ(m.bounding_box().min, Eigen::Vector3d(-0.5 * p.thickness, -0.5 * p.width, 0.0));
  EXPECT_NEAR(m.bounding_box().max.z(), p.height, 1e-15);
  for (const Eigen::Vector3d& v : edge_vertices(m, p.height)) EXPECT_EQ(v.z(), 0.0);
  EXPECT_EQ(edge_vertices(m, p.height).size(), 5u);
  ShearBladeParams s;
  s.width = p.width;
  s.height = p.height;
  s.thickness = p.thickness;
  s.wedge_angle = p.wedge_angle;
  s.width_segments = p.width_segments;
  const TriangleMesh shear = make_shear_blade(s);
  EXPECT_EQ(m.vertices(), shear.vertices());
  EXPECT_EQ(m.triangles(), shear.triangles());
  EXPECT_NEAR(blade_bevel_height(p), 0.25e-3 / std::tan(15 * kDeg), 1e-18);
}

TEST(BladeGenerators, InclinedEdgeRisesAtTheSlidingAngle) {
  for (const double angle : {30 * kDeg, 75 * kDeg}) {
    InclinedBladeParams p;
    p.sliding_angle = angle;
    p.height = 45e-3;
    p.width_segments = 5;
    const TriangleMesh m = make_inclined_blade(p);
    expect_clean_solid(m, "inclined " + std::to_string(angle));
    // Volume: the straight blade's minus the thickness times the area under the edge, w^2 tan(a) / 2.
    const double expected = sharp_section_area(p, p.height) * p.width -
                            p.thickness * 0.5 * p.width * p.width * std::tan(angle);
    expect_relative(signed_volume(m), expected, 1e-9, "volume");
    EXPECT_EQ(m.bounding_box().min.z(), 0.0);
    EXPECT_EQ(m.bounding_box().max.z(), p.height);
    // Edge vertices on the line z = (y + w/2) tan(a); the lowest is the end at y = -w/2.
    const std::vector<Eigen::Vector3d> edge = edge_vertices(m, p.height - 1e-3);
    ASSERT_EQ(edge.size(), 6u);
    for (const Eigen::Vector3d& v : edge) {
      EXPECT_NEAR(v.z(), (v.y() + 0.5 * p.width) * std::tan(angle), 1e-15);
      EXPECT_NEAR(v.z(), blade_edge_z(p, v.y()), 1e-18);
      if (v.z() == 0.0) {
        EXPECT_EQ(v.y(), -0.5 * p.width);
      }
    }
    EXPECT_NEAR((edge.back().z() - edge.front().z()) / (edge.back().y() - edge.front().y()), std::tan(angle), 1e-12);
  }
  // Rounded edge, odd facet count (a flat bottom facet): still clean, the lowest line at z = 0, and the volume
  // from the section's area.
  InclinedBladeParams p;
  p.edge_radius = 0.05e-3;
  p.edge_segments = 5;
  p.width_segments = 3;
  const TriangleMesh m = make_inclined_blade(p);
  expect_clean_solid(m, "inclined, rounded");
  EXPECT_NEAR(m.bounding_box().min.z(), 0.0, 1e-18);
  expect_relative(signed_volume(m),
                  section_area(p) * p.width - p.thickness * 0.5 * p.width * p.width * std::tan(p.sliding_angle),
                  1e-9, "rounded volume");
  // Sliding angle 0 is the straight blade.
  p.sliding_angle = 0.0;
  expect_relative(signed_volume(make_inclined_blade(p)), section_area(p) * p.width, 1e-12, "angle 0");
}

TEST(BladeGenerators, VNotchApexAtTheOriginWithTheNotchAngle) {
  VNotchBladeParams p;
  p.notch_angle = 60 * kDeg;
  p.width_segments = 3;  // odd: the apex slice at y = 0 comes from the kink
  const TriangleMesh m = make_vnotch_blade(p);
  expect_clean_solid(m, "vnotch");
  const double cot_half = 1.0 / std::tan(0.5 * p.notch_angle);
  const double expected = sharp_section_area(p, p.height) * p.width - p.thickness * 0.25 * p.width * p.width * cot_half;
  expect_relative(signed_volume(m), expected, 1e-9, "volume");
  EXPECT_EQ(m.bounding_box().min.z(), 0.0);
  EXPECT_EQ(m.bounding_box().max.z(), p.height);
  // The only vertex at z = 0 is the apex (0, 0, 0); the edge rises as |y| / tan(notch / 2) on both sides.
  int at_zero = 0;
  for (const Eigen::Vector3d& v : m.vertices()) {
    if (v.z() == 0.0) {
      EXPECT_EQ(v, Eigen::Vector3d::Zero());
      ++at_zero;
    }
  }
  EXPECT_EQ(at_zero, 1);
  const std::vector<Eigen::Vector3d> edge = edge_vertices(m, p.height - 1e-3);
  ASSERT_EQ(edge.size(), 5u);  // ends, two uniform steps, apex
  for (const Eigen::Vector3d& v : edge) EXPECT_NEAR(v.z(), std::abs(v.y()) * cot_half, 1e-15);
  // The two branches from the apex to the ends make the notch angle.
  const Eigen::Vector3d left = edge.front(), right = edge.back();
  EXPECT_NEAR(std::acos(left.normalized().dot(right.normalized())), p.notch_angle, 1e-12);
  EXPECT_EQ(left.y(), -0.5 * p.width);
  EXPECT_EQ(right.y(), 0.5 * p.width);
  // Rounded edge: clean, volume from the section.
  p.edge_radius = 0.02e-3;
  p.width_segments = 4;
  const TriangleMesh r = make_vnotch_blade(p);
  expect_clean_solid(r, "vnotch, rounded");
  expect_relative(signed_volume(r), section_area(p) * p.width - p.thickness * 0.25 * p.width * p.width * cot_half,
                  1e-9, "rounded volume");
}

TEST(BladeGenerators, SerratedTipsAtZeroOnePitchApart) {
  SerratedBladeParams p;
  p.serration_pitch = 1e-3;
  p.serration_depth = 0.5e-3;
  p.width_segments = 7;
  const TriangleMesh m = make_serrated_blade(p);
  expect_clean_solid(m, "serrated");
  // Ten whole teeth: the area under the edge is width * depth / 2.
  expect_relative(signed_volume(m),
                  sharp_section_area(p, p.height) * p.width - p.thickness * 0.5 * p.width * p.serration_depth, 1e-9,
                  "volume");
  EXPECT_EQ(m.bounding_box().min.z(), 0.0);
  std::vector<double> tips, gullets;
  for (const Eigen::Vector3d& v : m.vertices()) {
    if (v.x() != 0.0 || v.z() >= p.height) continue;
    EXPECT_NEAR(v.z(), blade_edge_z(p, v.y()), 1e-15);
    if (v.z() == 0.0) tips.push_back(v.y());
    if (v.z() == p.serration_depth) gullets.push_back(v.y());
  }
  std::sort(tips.begin(), tips.end());
  ASSERT_EQ(tips.size(), 11u);  // y = -5 ... 5 mm, the ends included
  for (std::size_t i = 0; i < tips.size(); ++i) {
    EXPECT_NEAR(tips[i], (static_cast<double>(i) - 5.0) * p.serration_pitch, 1e-15);
    if (i > 0) {
      EXPECT_NEAR(tips[i] - tips[i - 1], p.serration_pitch, 1e-15);
    }
  }
  EXPECT_EQ(gullets.size(), 10u);
  for (const double y : gullets) {
    EXPECT_NEAR(std::abs(std::fmod(std::abs(y), p.serration_pitch) - 0.5 * p.serration_pitch), 0.0, 1e-15);
  }
  // A width that is not a whole number of teeth: the edge is cut off at the ends, and the area under it is the
  // trapezoid sum over its kinks (exact for a piecewise-linear edge).
  p.width = 10.3e-3;
  p.width_segments = 1;
  const TriangleMesh cut = make_serrated_blade(p);
  expect_clean_solid(cut, "serrated, cut off");
  std::vector<double> ys{-0.5 * p.width, 0.5 * p.width};
  for (int j = -20; j <= 20; ++j) {
    if (std::abs(0.5 * j * p.serration_pitch) < 0.5 * p.width) ys.push_back(0.5 * j * p.serration_pitch);
  }
  std::sort(ys.begin(), ys.end());
  double under = 0.0;
  for (std::size_t i = 1; i < ys.size(); ++i) {
    under += 0.5 * (ys[i] - ys[i - 1]) * (blade_edge_z(p, ys[i]) + blade_edge_z(p, ys[i - 1]));
  }
  expect_relative(signed_volume(cut), sharp_section_area(p, p.height) * p.width - p.thickness * under, 1e-9,
                  "cut-off volume");
  // Rounded edge.
  p.width = 10e-3;
  p.edge_radius = 0.05e-3;
  p.edge_segments = 4;
  const TriangleMesh r = make_serrated_blade(p);
  expect_clean_solid(r, "serrated, rounded");
  EXPECT_EQ(r.bounding_box().min.z(), 0.0);
  expect_relative(signed_volume(r), section_area(p) * p.width - p.thickness * 0.5 * p.width * p.serration_depth,
                  1e-9, "rounded volume");
}

TEST(BladeGenerators, ScissorBladesCloseAboutThePivot) {
  ScissorParams p;
  p.wedge_angle = 30 * kDeg;
  p.gap = 0.05e-3;
  p.opening_angle = 60 * kDeg;
  p.pivot_offset = 2e-3;
  p.width_segments = 4;
  const ScissorBlades s = make_scissor_blades(p);
  expect_clean_solid(s.lower, "lower");
  expect_clean_solid(s.upper, "upper");
  EXPECT_EQ(s.pivot, Eigen::Vector3d(0.0, -0.5 * p.width - p.pivot_offset, 0.0));
  EXPECT_EQ(s.pivot, scissor_pivot(p));
  // Single bevel: the section is the plate less the bevel's triangle.
  const double bevel = p.thickness / std::tan(p.wedge_angle);
  const double volume = p.thickness * (p.height - 0.5 * bevel) * p.width;
  expect_relative(signed_volume(s.lower), volume, 1e-9, "lower volume");
  expect_relative(signed_volume(s.upper), volume, 1e-9, "upper volume");
  // Open: each sharp edge (on its inner face) is the closed edge turned about the pivot, a line through the
  // pivot at half the opening angle (up for the upper blade, down for the lower).
  const auto has_vertex = [](const TriangleMesh& m, const Eigen::Vector3d& q) {
    for (const Eigen::Vector3d& v : m.vertices()) {
      if ((v - q).norm() < 1e-15) return true;
    }
    return false;
  };
  const double c = std::cos(0.5 * p.opening_angle), sn = std::sin(0.5 * p.opening_angle);
  for (int k = 0; k <= p.width_segments; ++k) {
    const double along = p.pivot_offset + p.width * k / p.width_segments;  // [m] from the pivot
    EXPECT_TRUE(has_vertex(s.upper, {0.5 * p.gap, s.pivot.y() + along * c, along * sn})) << k;
    EXPECT_TRUE(has_vertex(s.lower, {-0.5 * p.gap, s.pivot.y() + along * c, -along * sn})) << k;
  }
  // Closing: the upper turns by opening/2 about -x through the pivot, the lower about +x.
  const auto closed = [&](const TriangleMesh& m, double sign) {
    RigidTransform x = RigidTransform::from_axis_angle(sign * Eigen::Vector3d::UnitX(), 0.5 * p.opening_angle);
    x.translation = s.pivot - x.rotation * s.pivot;
    return transformed(m, x);
  };
  const TriangleMesh upper_closed = closed(s.upper, -1.0);
  const Aabb upper = upper_closed.bounding_box();
  const Aabb lower = closed(s.lower, 1.0).bounding_box();
  EXPECT_NEAR(upper.min.z(), 0.0, 1e-15);
  EXPECT_NEAR(upper.max.z(), p.height, 1e-15);
  EXPECT_NEAR(lower.max.z(), 0.0, 1e-15);
  EXPECT_NEAR(lower.min.z(), -p.height, 1e-15);
  EXPECT_NEAR(upper.min.x(), 0.5 * p.gap, 1e-18);  // bypass: the inner faces a gap apart
  EXPECT_NEAR(upper.max.x(), 0.5 * p.gap + p.thickness, 1e-18);
  EXPECT_NEAR(lower.max.x(), -0.5 * p.gap, 1e-18);
  EXPECT_NEAR(lower.min.x(), -0.5 * p.gap - p.thickness, 1e-18);
  for (const Aabb& b : {upper, lower}) {
    EXPECT_NEAR(b.min.y(), -0.5 * p.width, 1e-15);
    EXPECT_NEAR(b.max.y(), 0.5 * p.width, 1e-15);
  }
  // Closed, the upper blade's sharp edge is the line x = gap/2, z = 0.
  int on_edge = 0;
  for (const Eigen::Vector3d& v : upper_closed.vertices()) {
    if (std::abs(v.z()) < 1e-15) {
      EXPECT_NEAR(v.x(), 0.5 * p.gap, 1e-18);
      ++on_edge;
    }
  }
  EXPECT_EQ(on_edge, p.width_segments + 1);
  // Opening 0 is the closed pose itself; each side alone equals the pair's.
  ScissorParams shut = p;
  shut.opening_angle = 0.0;
  EXPECT_EQ(make_scissor_blade(shut, ScissorSide::kUpper).bounding_box().min.z(), 0.0);
  EXPECT_EQ(make_scissor_blade(p, ScissorSide::kUpper).vertices(), s.upper.vertices());
  EXPECT_EQ(make_scissor_blade(p, ScissorSide::kLower).source(), "generated:scissor_lower");
  // Rounded edge: clean, lowest point at z = 0 when closed.
  shut.edge_radius = 0.05e-3;
  shut.edge_segments = 7;
  const TriangleMesh r = make_scissor_blade(shut, ScissorSide::kUpper);
  expect_clean_solid(r, "scissor, rounded");
  EXPECT_EQ(r.bounding_box().min.z(), 0.0);
  EXPECT_EQ(r.bounding_box().min.x(), 0.5 * p.gap);
}

TEST(BladeGenerators, AnvilUnderTheBlade) {
  AnvilParams a;
  a.top_z = -1e-3;
  const TriangleMesh anvil = make_anvil(a);
  expect_clean_solid(anvil, "anvil");
  EXPECT_EQ(anvil.bounding_box().max.z(), -1e-3);
  EXPECT_NEAR(anvil.bounding_box().min.z(), -1e-3 - a.thickness, 1e-18);
  expect_relative(signed_volume(anvil), a.length * a.width * a.thickness, 1e-12, "anvil volume");
  const BladeAnvilParams p;
  const BladeAndAnvil pair = make_blade_and_anvil(p);
  expect_clean_solid(pair.blade, "pair blade");
  expect_clean_solid(pair.anvil, "pair anvil");
  EXPECT_EQ(pair.blade.bounding_box().min.z(), 0.0);
  EXPECT_EQ(pair.anvil.bounding_box().max.z(), p.anvil.top_z);
  EXPECT_LT(pair.anvil.bounding_box().max.z(), pair.blade.bounding_box().min.z());
  EXPECT_LE(pair.anvil.bounding_box().min.y(), pair.blade.bounding_box().min.y());
  EXPECT_GE(pair.anvil.bounding_box().max.y(), pair.blade.bounding_box().max.y());
  EXPECT_LE(pair.anvil.bounding_box().min.x(), pair.blade.bounding_box().min.x());
  EXPECT_GE(pair.anvil.bounding_box().max.x(), pair.blade.bounding_box().max.x());
}

TEST(BladeGenerators, BadParametersNameTheParameterAndTheRange) {
  const auto straight = [](auto change) {
    return [change] {
      BladeProfileParams p;
      change(p);
      (void)make_straight_blade(p);
    };
  };
  expect_error(straight([](BladeProfileParams& p) { p.width = 0.0; }), {"make_straight_blade", "width", "> 0 [m]"});
  expect_error(straight([](BladeProfileParams& p) { p.thickness = -1.0; }), {"thickness", "> 0 [m]"});
  expect_error(straight([](BladeProfileParams& p) { p.wedge_angle = std::numbers::pi; }),
               {"wedge_angle", "(0, pi)"});
  expect_error(straight([](BladeProfileParams& p) { p.edge_radius = 1e-3; }), {"edge_radius", "< thickness"});
  expect_error(straight([](BladeProfileParams& p) { p.edge_radius = -1e-6; }), {"edge_radius", ">= 0"});
  expect_error(straight([](BladeProfileParams& p) { p.edge_radius = 1e-5; p.edge_segments = 0; }),
               {"edge_segments", ">= 1"});
  expect_error(straight([](BladeProfileParams& p) { p.width_segments = 0; }), {"width_segments", ">= 1"});
  expect_error(straight([](BladeProfileParams& p) { p.height = 0.5e-3; }), {"height", "bevel height"});

  expect_error([] {
    InclinedBladeParams p;
    p.sliding_angle = 80 * kDeg;
    (void)make_inclined_blade(p);
  }, {"make_inclined_blade", "sliding_angle", "[0, 75 deg]"});
  expect_error([] {
    InclinedBladeParams p;
    p.sliding_angle = -0.1;
    (void)make_inclined_blade(p);
  }, {"sliding_angle"});
  expect_error([] {
    InclinedBladeParams p;
    p.sliding_angle = 60 * kDeg;  // rises 17.3 mm over the 10 mm edge: above the 15 mm top
    (void)make_inclined_blade(p);
  }, {"make_inclined_blade", "height", "the edge's rise"});
  expect_error([] {
    VNotchBladeParams p;
    p.notch_angle = std::numbers::pi;
    (void)make_vnotch_blade(p);
  }, {"make_vnotch_blade", "notch_angle", "(0, pi)"});
  expect_error([] {
    VNotchBladeParams p;
    p.notch_angle = 20 * kDeg;  // rises 28 mm
    (void)make_vnotch_blade(p);
  }, {"make_vnotch_blade", "height"});
  expect_error([] {
    SerratedBladeParams p;
    p.serration_pitch = 11e-3;
    (void)make_serrated_blade(p);
  }, {"make_serrated_blade", "serration_pitch", "width]"});
  expect_error([] {
    SerratedBladeParams p;
    p.serration_pitch = 1e-9;
    (void)make_serrated_blade(p);
  }, {"serration_pitch", "10000"});
  expect_error([] {
    SerratedBladeParams p;
    p.serration_depth = 0.0;
    (void)make_serrated_blade(p);
  }, {"serration_depth", "> 0"});
  const auto scissor = [](auto change) {
    return [change] {
      ScissorParams p;
      change(p);
      (void)make_scissor_blade(p, ScissorSide::kUpper);
    };
  };
  expect_error(scissor([](ScissorParams& p) { p.wedge_angle = 100 * kDeg; }),
               {"make_scissor_blade", "wedge_angle", "(0, pi/2]"});
  expect_error(scissor([](ScissorParams& p) { p.gap = -1e-6; }), {"gap", ">= 0"});
  expect_error(scissor([](ScissorParams& p) { p.opening_angle = 2.0; }), {"opening_angle", "[0, pi/2]"});
  expect_error(scissor([](ScissorParams& p) { p.pivot_offset = -1e-3; }), {"pivot_offset", ">= 0"});
  expect_error(scissor([](ScissorParams& p) { p.edge_radius = 0.3e-3; }), {"edge_radius", "1 + cos"});
  expect_error(scissor([](ScissorParams& p) { p.height = 0.5e-3; }), {"height", "bevel"});
  expect_error(scissor([](ScissorParams& p) { p.width = std::numeric_limits<double>::infinity(); }),
               {"width", "finite"});
  expect_error([] {
    AnvilParams a;
    a.thickness = 0.0;
    (void)make_anvil(a);
  }, {"make_anvil", "thickness"});
  expect_error([] {
    BladeAnvilParams p;
    p.anvil.top_z = 0.0;
    (void)make_blade_and_anvil(p);
  }, {"make_blade_and_anvil", "anvil.top_z", "< 0"});
  expect_error([] {
    BladeAnvilParams p;
    p.anvil.width = 5e-3;
    (void)make_blade_and_anvil(p);
  }, {"anvil.width", ">= blade.width"});
}

}  // namespace
}  // namespace stalklab::geometry
