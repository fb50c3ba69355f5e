#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "geometry/mesh_generators.h"
#include "geometry/mesh_loader.h"
#include "geometry/sphere_triangle.h"
#include "geometry/triangle_bvh.h"
#include "tests/geometry/geometry_test_util.h"
#include "common/units.h"

namespace stalklab::geometry {
namespace {

using test::signed_volume;

// Closed, consistently wound, nothing degenerate, normals outward (positive volume).
void expect_clean_solid(TriangleMesh mesh, const std::string& what) {
  SCOPED_TRACE(what);
  const int before = mesh.num_triangles();
  ValidateOptions refuse;
  refuse.degenerate = DegeneratePolicy::kRefuse;
  const MeshReport report = mesh.validate(refuse);
  EXPECT_EQ(report.n_triangles, before);
  EXPECT_EQ(report.n_open_edges, 0) << report.summary();
  EXPECT_EQ(report.n_nonmanifold_edges, 0) << report.summary();
  EXPECT_EQ(report.n_inconsistent_winding_edges, 0) << report.summary();
  EXPECT_EQ(report.n_unreferenced_vertices, 0) << report.summary();
  EXPECT_GT(signed_volume(mesh), 0.0);
}

// Volumes of extrusions are section area * width: tests compare them with closed-form section areas.

TEST(MeshGenerators, BoxIsExact) {
  const TriangleMesh box = make_box({-1e-3, 2e-3, 0}, {3e-3, 5e-3, 0.5e-3});
  expect_clean_solid(box, "box");
  EXPECT_EQ(box.num_vertices(), 8);
  EXPECT_EQ(box.num_triangles(), 12);
  EXPECT_NEAR(signed_volume(box), 4e-3 * 3e-3 * 0.5e-3, 1e-20);
  EXPECT_EQ(box.bounding_box().min, Eigen::Vector3d(-1e-3, 2e-3, 0));
  EXPECT_EQ(box.bounding_box().max, Eigen::Vector3d(3e-3, 5e-3, 0.5e-3));
  EXPECT_THROW(make_box({0, 0, 0}, {1, 0, 1}), MeshError);
}

TEST(MeshGenerators, FlatGridIsAnOpenSheet) {
  TriangleMesh grid = make_flat_grid(20e-3, 10e-3, 20, 10);
  EXPECT_EQ(grid.num_triangles(), 400);
  EXPECT_NEAR(grid.area(), 2e-4, 1e-12 * 2e-4);
  for (const Eigen::Vector3d& n : grid.normals()) EXPECT_EQ(n, Eigen::Vector3d::UnitZ());
  const MeshReport report = grid.validate();
  EXPECT_EQ(report.n_open_edges, 2 * (20 + 10));
  EXPECT_EQ(report.n_inconsistent_winding_edges, 0);
}

TEST(MeshGenerators, CylinderVolumeAndAxis) {
  CylinderParams p;
  p.center = {1e-3, 2e-3, 3e-3};
  p.axis = {1, 1, 0};
  p.radius = 2e-3;
  p.length = 10e-3;
  p.segments = 24;
  p.length_segments = 3;
  const TriangleMesh c = make_cylinder(p);
  expect_clean_solid(c, "cylinder");
  // Regular n-gon section: (n / 2) r^2 sin(2 pi / n).
  const double section = 0.5 * p.segments * p.radius * p.radius * std::sin(2.0 * std::numbers::pi / p.segments);
  EXPECT_NEAR(signed_volume(c), section * p.length, 1e-12 * section * p.length);
  // Every vertex at radius r from the axis, within length/2 along it.
  const Eigen::Vector3d axis = p.axis.normalized();
  for (const Eigen::Vector3d& v : c.vertices()) {
    const Eigen::Vector3d rel = v - p.center;
    const double along = rel.dot(axis);
    EXPECT_LE(std::abs(along), 0.5 * p.length + 1e-15);
    EXPECT_NEAR((rel - along * axis).norm(), p.radius, 1e-15);
  }
  p.segments = 2;
  EXPECT_THROW(make_cylinder(p), MeshError);
}

TEST(MeshGenerators, BendingSupportsTopsAtZeroAndSpan) {
  BendingSupportsParams p;
  p.span = 30e-3;
  p.radius = 2e-3;
  p.length = 20e-3;
  p.segments = 30;
  const TriangleMesh s = make_bending_supports(p);
  expect_clean_solid(s, "supports");
  EXPECT_NEAR(s.bounding_box().max.z(), 0.0, 1e-18);  // stalk rests on z = 0
  EXPECT_NEAR(s.bounding_box().min.z(), -2.0 * p.radius, 1e-6 * p.radius);
  EXPECT_NEAR(s.bounding_box().min.y(), -0.5 * p.length, 1e-15);
  EXPECT_NEAR(s.bounding_box().max.y(), 0.5 * p.length, 1e-15);
  // Vertices on one of the two circles about (+-span/2, *, -radius).
  for (const Eigen::Vector3d& v : s.vertices()) {
    const double cx = v.x() < 0 ? -0.5 * p.span : 0.5 * p.span;
    EXPECT_NEAR(std::hypot(v.x() - cx, v.z() + p.radius), p.radius, 1e-15);
  }
  // A stalk sphere lying on top of the right support has one contact pushing it up.
  const auto mesh = std::make_shared<const TriangleMesh>(s);
  const TriangleBvh bvh(mesh);
  ContactScratch scratch;
  std::vector<MeshContact> contacts;
  collect_contacts(*mesh, bvh, {0.5 * p.span, 1e-3, 0.9e-3}, 1e-3, scratch, contacts);
  ASSERT_EQ(contacts.size(), 1u);
  EXPECT_NEAR((contacts[0].normal - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-12);
  EXPECT_NEAR(contacts[0].overlap, 0.1e-3, 1e-15);
  p.span = 3e-3;
  EXPECT_THROW(make_bending_supports(p), MeshError);
}

TEST(MeshGenerators, BendingIndenterNoseAtOrigin) {
  for (const int segments : {16, 7}) {
    BendingIndenterParams p;
    p.nose_radius = 2e-3;
    p.thickness = 3e-3;
    p.width = 30e-3;
    p.height = 15e-3;
    p.nose_segments = segments;
    p.width_segments = 2;
    const TriangleMesh m = make_bending_indenter(p);
    expect_clean_solid(m, "indenter " + std::to_string(segments));
    EXPECT_NEAR(m.bounding_box().min.z(), 0.0, 1e-18);
    EXPECT_NEAR(m.bounding_box().max.z(), p.height, 1e-15);
    EXPECT_NEAR(m.bounding_box().min.x(), -0.5 * p.thickness, 1e-15);
    EXPECT_NEAR(m.bounding_box().max.x(), 0.5 * p.thickness, 1e-15);
    // Nose vertices lie on the circle of nose_radius about (0, *, R - lowest); with an even count the tip
    // vertex is on the y axis.
    if (segments % 2 == 0) {
      bool tip = false;
      for (const Eigen::Vector3d& v : m.vertices()) tip |= (v.x() == 0.0 && v.z() == 0.0);
      EXPECT_TRUE(tip);
    }
    int on_arc = 0;
    const double phi_max = std::asin(0.5 * p.thickness / p.nose_radius);
    const double shift = segments % 2 == 0 ? 0.0 : p.nose_radius * (1.0 - std::cos(phi_max / segments));
    for (const Eigen::Vector3d& v : m.vertices()) {
      if (v.z() < p.height - 1e-9) {
        EXPECT_NEAR(std::hypot(v.x(), v.z() + shift - p.nose_radius), p.nose_radius, 1e-15);
        ++on_arc;
      }
    }
    EXPECT_EQ(on_arc, (segments + 1) * (p.width_segments + 1));
  }
  BendingIndenterParams bad;
  bad.nose_radius = 1e-3;  // < thickness / 2
  EXPECT_THROW(make_bending_indenter(bad), MeshError);
}

TEST(MeshGenerators, SharpShearBladeGeometry) {
  ShearBladeParams p;
  p.width = 24e-3;
  p.height = 10e-3;
  p.thickness = 0.4e-3;
  p.wedge_angle = units::radians(25.0);
  p.edge_radius = 0.0;
  const TriangleMesh m = make_shear_blade(p);
  expect_clean_solid(m, "sharp blade");
  const double bevel = 0.5 * p.thickness / std::tan(0.5 * p.wedge_angle);
  EXPECT_NEAR(shear_blade_bevel_height(p), bevel, 1e-15);
  // Section = rectangle above the bevel + triangle of the bevel.
  const double section = p.thickness * (p.height - bevel) + 0.5 * p.thickness * bevel;
  EXPECT_NEAR(signed_volume(m), section * p.width, 1e-12 * section * p.width);
  EXPECT_EQ(m.bounding_box().min, Eigen::Vector3d(-0.5 * p.thickness, -0.5 * p.width, 0.0));
  EXPECT_NEAR((m.bounding_box().max - Eigen::Vector3d(0.5 * p.thickness, 0.5 * p.width, p.height)).norm(), 0, 1e-15);
  // The only vertices at z = 0 are the edge's ends, on the y axis.
  int at_edge = 0;
  for (const Eigen::Vector3d& v : m.vertices()) {
    if (v.z() == 0.0) {
      EXPECT_EQ(v.x(), 0.0);
      ++at_edge;
    }
  }
  EXPECT_EQ(at_edge, 2);
  // Bevel faces make the wedge angle: the two faces' normals at the edge are 180 deg - wedge apart.
  double min_nz = 0.0;
  for (const Eigen::Vector3d& n : m.normals()) min_nz = std::min(min_nz, n.z());
  EXPECT_NEAR(min_nz, -std::sin(0.5 * p.wedge_angle), 1e-12);
}

TEST(MeshGenerators, RoundedShearBladeGeometry) {
  for (const int segments : {8, 5}) {
    ShearBladeParams p;
    p.thickness = 0.5e-3;
    p.height = 8e-3;
    p.wedge_angle = units::radians(30.0);
    p.edge_radius = 20e-6;
    p.edge_segments = segments;
    p.width_segments = 3;
    const TriangleMesh m = make_shear_blade(p);
    expect_clean_solid(m, "rounded blade " + std::to_string(segments));
    EXPECT_NEAR(m.bounding_box().min.z(), 0.0, 1e-18);
    EXPECT_NEAR(m.bounding_box().max.z(), p.height, 1e-15);
    // Arc vertices: on the circle of edge_radius, angles within +-(90 deg - wedge/2) of straight down.
    const double half = 0.5 * p.wedge_angle;
    const double phi_max = 0.5 * std::numbers::pi - half;
    const double shift = segments % 2 == 0 ? 0.0 : p.edge_radius * (1.0 - std::cos(phi_max / segments));
    int on_arc = 0;
    for (const Eigen::Vector3d& v : m.vertices()) {
      const double dz = v.z() + shift - p.edge_radius;
      if (std::hypot(v.x(), dz) < 1.5 * p.edge_radius) {
        EXPECT_NEAR(std::hypot(v.x(), dz), p.edge_radius, 1e-15);
        ++on_arc;
      }
    }
    EXPECT_EQ(on_arc, (segments + 1) * (p.width_segments + 1));
    // The flanks meet the sides where the closed-form bevel height says.
    const double bevel = shear_blade_bevel_height(p);
    int at_bevel_top = 0;
    for (const Eigen::Vector3d& v : m.vertices()) {
      if (std::abs(std::abs(v.x()) - 0.5 * p.thickness) < 1e-15 && std::abs(v.z() - bevel) < 1e-15) ++at_bevel_top;
    }
    EXPECT_EQ(at_bevel_top, 2 * (p.width_segments + 1));
  }
  ShearBladeParams bad;
  bad.edge_radius = 1e-3;  // larger than the blade can hold
  EXPECT_THROW(make_shear_blade(bad), MeshError);
  bad = {};
  bad.wedge_angle = 0.0;
  try {
    make_shear_blade(bad);
    FAIL();
  } catch (const MeshError& e) {
    EXPECT_NE(std::string(e.what()).find("wedge_angle"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("(0, pi)"), std::string::npos) << e.what();
  }
}

TEST(MeshGenerators, SupportPlateTopAtZero) {
  SupportPlateParams p;
  const TriangleMesh m = make_support_plate(p);
  expect_clean_solid(m, "plate");
  EXPECT_EQ(m.bounding_box().max.z(), 0.0);
  EXPECT_EQ(m.bounding_box().min.z(), -p.thickness);
  EXPECT_NEAR(m.bounding_box().center().x(), 0.0, 1e-18);
  EXPECT_NEAR(m.bounding_box().center().y(), 0.0, 1e-18);
}

TEST(MeshGenerators, GeneratedBladeRoundTripsThroughStl) {
  // A 10 um edge radius in 8 facets of ~3.4 um, written in metres: below assimp's JoinIdenticalVertices
  // tolerance (1e-5 file units): with that step on, assimp 5.2.5 merges two corners of one facet here and
  // the mesh comes back with 2 triangles fewer and open edges. So this also checks the loader's default.
  const test::TempDir dir("roundtrip");
  ShearBladeParams p;
  p.edge_radius = 10e-6;
  p.edge_segments = 8;
  const TriangleMesh blade = make_shear_blade(p);
  write_stl_ascii(blade, dir / "blade.stl");
  write_stl_binary(blade, dir / "blade_bin.stl");
  for (const char* name : {"blade.stl", "blade_bin.stl"}) {
    const LoadedMesh loaded = load_mesh(dir / name);
    EXPECT_EQ(loaded.mesh.num_triangles(), blade.num_triangles()) << name;
    EXPECT_EQ(loaded.mesh.num_vertices(), blade.num_vertices()) << name;
    EXPECT_TRUE(loaded.report.closed()) << loaded.report.summary();
    EXPECT_TRUE(loaded.report.consistently_wound()) << loaded.report.summary();
    EXPECT_NEAR(signed_volume(loaded.mesh), signed_volume(blade), 1e-5 * signed_volume(blade)) << name;
  }
}

}  // namespace
}  // namespace stalklab::geometry
