// Test-rig meshes: closed and consistently wound solids with the requested dimensions (bounding boxes, the
// blade's wedge angle measured from its face normals, its edge radius from the arc vertices), and the
// committed meshes/ files equal to what the generator makes from the documented parameters.
#include <algorithm>
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "effectors/rig_meshes.h"
#include "geometry/mesh_loader.h"
#include "tests/effectors/effectors_test_util.h"
#include "common/units.h"

namespace stalklab::effectors {
namespace {

namespace fs = std::filesystem;
constexpr double kDeg = units::kDegree;

double signed_volume(const geometry::TriangleMesh& mesh) {
  double six_v = 0.0;
  for (int t = 0; t < mesh.num_triangles(); ++t) {
    six_v += mesh.vertex(t, 0).dot(mesh.vertex(t, 1).cross(mesh.vertex(t, 2)));
  }
  return six_v / 6.0;
}

void expect_clean_solid(const RigMesh& m) {
  SCOPED_TRACE(m.name);
  EXPECT_TRUE(m.report.closed()) << m.report.summary();
  EXPECT_TRUE(m.report.consistently_wound()) << m.report.summary();
  EXPECT_EQ(m.report.n_degenerate, 0) << m.report.summary();
  EXPECT_EQ(m.report.n_unreferenced_vertices, 0) << m.report.summary();
  EXPECT_GT(signed_volume(m.mesh), 0.0) << "normals point inward";
}

void expect_box(const geometry::Aabb& b, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double tol) {
  EXPECT_LE((b.min - lo).cwiseAbs().maxCoeff(), tol) << "min " << b.min.transpose() << " expected " << lo.transpose();
  EXPECT_LE((b.max - hi).cwiseAbs().maxCoeff(), tol) << "max " << b.max.transpose() << " expected " << hi.transpose();
}

const RigMesh& find(const std::vector<RigMesh>& meshes, const std::string& name) {
  const auto it = std::find_if(meshes.begin(), meshes.end(), [&](const RigMesh& m) { return m.name == name; });
  if (it == meshes.end()) throw std::runtime_error("no rig mesh " + name);
  return *it;
}

// Included wedge angle of a blade [rad] from the normals of its two largest bevel faces (normals pointing down
// and to either side): pi minus the angle between the normals.
double measured_wedge_angle(const geometry::TriangleMesh& mesh) {
  Eigen::Vector3d left = Eigen::Vector3d::Zero(), right = Eigen::Vector3d::Zero();
  double left_area = 0.0, right_area = 0.0;
  for (int t = 0; t < mesh.num_triangles(); ++t) {
    const Eigen::Vector3d& n = mesh.normals()[t];
    if (!(n.z() < -1e-6) || std::abs(n.y()) > 1e-9) continue;  // the bevels and the edge arc face down
    const double a = mesh.triangle_area(t);
    if (n.x() > 0 && a > right_area) {
      right_area = a;
      right = n;
    } else if (n.x() < 0 && a > left_area) {
      left_area = a;
      left = n;
    }
  }
  return std::numbers::pi - std::acos(std::clamp(left.dot(right), -1.0, 1.0));
}

TEST(RigMeshes, AreCleanSolidsWithTheRequestedDimensions) {
  RigMeshParams p;  // the committed meshes' parameters
  const std::vector<RigMesh> meshes = make_rig_meshes(p);
  ASSERT_EQ(meshes.size(), rig_mesh_names().size());
  for (const RigMesh& m : meshes) expect_clean_solid(m);

  const RigMesh& indenter = find(meshes, "bend_indenter");
  expect_box(indenter.mesh.bounding_box(), {-2e-3, -4e-3, 0.0}, {2e-3, 4e-3, 10e-3}, 1e-15);
  // The nose is a half circle of radius 2 mm about (0, 2 mm): every vertex below the centre lies on it.
  for (const Eigen::Vector3d& v : indenter.mesh.vertices()) {
    if (v.z() < 2e-3 - 1e-12) {
      EXPECT_NEAR(std::hypot(v.x(), v.z() - 2e-3), 2e-3, 1e-15);
    }
  }

  const RigMesh& supports = find(meshes, "bend_supports");
  expect_box(supports.mesh.bounding_box(), {-17e-3, -4e-3, -4e-3}, {17e-3, 4e-3, 0.0}, 1e-15);
  // Support axes 30 mm apart: vertices lie at 2 mm from (+-15 mm, z = -2 mm).
  for (const Eigen::Vector3d& v : supports.mesh.vertices()) {
    const double cx = v.x() < 0 ? -15e-3 : 15e-3;
    EXPECT_NEAR(std::hypot(v.x() - cx, v.z() + 2e-3), 2e-3, 1e-15);
  }

  const RigMesh& blade = find(meshes, "shear_blade_pmors");
  expect_box(blade.mesh.bounding_box(), {-0.15e-3, -10e-3, 0.0}, {0.15e-3, 10e-3, 15e-3}, 1e-15);
  EXPECT_NEAR(measured_wedge_angle(blade.mesh), 20 * kDeg, 1e-12);
  // Edge radius: the arc vertices (within the radius of the edge) lie 0.01 mm from (0, z = 0.01 mm).
  int arc_vertices = 0;
  for (const Eigen::Vector3d& v : blade.mesh.vertices()) {
    if (v.z() < 0.01e-3) {
      ++arc_vertices;
      EXPECT_NEAR(std::hypot(v.x(), v.z() - 0.01e-3), 0.01e-3, 1e-17);
    }
  }
  EXPECT_EQ(arc_vertices, (p.edge_segments + 1) * 21);  // 9 arc points in each of the 21 slices along y

  const RigMesh& support = find(meshes, "shear_support");
  expect_box(support.mesh.bounding_box(), {-20e-3, -10e-3, -5e-3}, {20e-3, 10e-3, 0.0}, 1e-15);
  for (const Eigen::Vector3d& v : support.mesh.vertices()) EXPECT_GE(std::abs(v.x()), 0.5e-3 - 1e-18);  // the slot
  EXPECT_NEAR(signed_volume(support.mesh), (40e-3 - 1e-3) * 20e-3 * 5e-3, 1e-15);
}

// The bundled cutter blades (meshes/blades/): the convention's edge at z = 0 on the y axis, and each design's
// feature where its name says.
TEST(RigMeshes, BundledCutterBladesHaveTheirFeatures) {
  const std::vector<RigMesh> all = make_rig_meshes(RigMeshParams{});
  std::vector<std::string> blade_names;
  for (const std::string& n : rig_mesh_names()) {
    if (n.rfind("blades/", 0) == 0) blade_names.push_back(n);
  }
  ASSERT_EQ(blade_names.size(), 8u);
  const std::vector<RigMesh> blades = make_rig_meshes(RigMeshParams{}, blade_names);
  ASSERT_EQ(blades.size(), 8u);
  for (const RigMesh& m : blades) {
    expect_clean_solid(m);
    EXPECT_EQ(m.mesh.vertices(), find(all, m.name).mesh.vertices()) << m.name;
  }
  const double h = 15e-3, t = 0.5e-3, w = 10e-3;
  const RigMesh& straight = find(blades, "blades/straight_30deg");
  expect_box(straight.mesh.bounding_box(), {-0.5 * t, -0.5 * w, 0.0}, {0.5 * t, 0.5 * w, h}, 1e-15);
  EXPECT_NEAR(measured_wedge_angle(straight.mesh), 30 * kDeg, 1e-12);
  const RigMesh& blunt = find(blades, "blades/straight_blunt_r0.1mm");
  expect_box(blunt.mesh.bounding_box(), {-0.5 * t, -0.5 * w, 0.0}, {0.5 * t, 0.5 * w, h}, 1e-15);
  int arc_vertices = 0;
  for (const Eigen::Vector3d& v : blunt.mesh.vertices()) {
    if (v.z() < 0.1e-3) {  // the arc about (0, z = 0.1 mm), below its centre
      ++arc_vertices;
      EXPECT_NEAR(std::hypot(v.x(), v.z() - 0.1e-3), 0.1e-3, 1e-15);
    }
  }
  EXPECT_GT(arc_vertices, 0);
  // Inclined: the edge line (x = 0) rises at tan 30 deg from z = 0 at y = -5 mm.
  const RigMesh& inclined = find(blades, "blades/inclined_30deg");
  expect_box(inclined.mesh.bounding_box(), {-0.5 * t, -0.5 * w, 0.0}, {0.5 * t, 0.5 * w, h}, 1e-15);
  int on_edge = 0;
  for (const Eigen::Vector3d& v : inclined.mesh.vertices()) {
    if (v.x() == 0.0 && v.z() < h) {
      ++on_edge;
      EXPECT_NEAR(v.z(), (v.y() + 0.5 * w) * std::tan(30 * kDeg), 1e-15);
    }
  }
  EXPECT_EQ(on_edge, 11);
  // V-notch: the apex at the origin, the edge at |y| / tan 30 deg.
  const RigMesh& vnotch = find(blades, "blades/vnotch_60deg");
  bool apex = false;
  for (const Eigen::Vector3d& v : vnotch.mesh.vertices()) {
    apex |= v == Eigen::Vector3d::Zero();
    if (v.x() == 0.0 && v.z() < h) {
      EXPECT_NEAR(v.z(), std::abs(v.y()) / std::tan(30 * kDeg), 1e-15);
    }
  }
  EXPECT_TRUE(apex);
  // Serrated: tips at z = 0 every 1 mm from -5 to 5 mm.
  const RigMesh& serrated = find(blades, "blades/serrated_1mm");
  int tips = 0;
  for (const Eigen::Vector3d& v : serrated.mesh.vertices()) {
    if (v.z() == 0.0) {
      ++tips;
      EXPECT_EQ(v.x(), 0.0);
      EXPECT_NEAR(v.y() * 1e3, std::round(v.y() * 1e3), 1e-12);
    }
  }
  EXPECT_EQ(tips, 11);
  // Scissors: side by side across the 0.05 mm gap, open 60 deg about the pivot (0, -5 mm, 0).
  const RigMesh& lower = find(blades, "blades/scissor_lower");
  const RigMesh& upper = find(blades, "blades/scissor_upper");
  EXPECT_NEAR(lower.mesh.bounding_box().max.x(), -0.025e-3, 1e-18);
  EXPECT_NEAR(upper.mesh.bounding_box().min.x(), 0.025e-3, 1e-18);
  const Eigen::Vector3d pivot(0.0, -5e-3, 0.0);
  const Eigen::Vector3d tip = pivot + w * Eigen::Vector3d(0.0, std::cos(30 * kDeg), std::sin(30 * kDeg));
  bool upper_tip = false, lower_tip = false;
  for (const Eigen::Vector3d& v : upper.mesh.vertices()) {
    upper_tip |= (v - Eigen::Vector3d(0.025e-3, tip.y(), tip.z())).norm() < 1e-15;
  }
  for (const Eigen::Vector3d& v : lower.mesh.vertices()) {
    lower_tip |= (v - Eigen::Vector3d(-0.025e-3, tip.y(), -tip.z())).norm() < 1e-15;
  }
  EXPECT_TRUE(upper_tip) << "the upper edge's far end, 10 mm from the pivot at +30 deg";
  EXPECT_TRUE(lower_tip) << "the lower edge's far end, at -30 deg";
  // Anvil: under the whole straight blade, its top 4 mm below the edge.
  const RigMesh& anvil = find(blades, "blades/anvil");
  expect_box(anvil.mesh.bounding_box(), {-10e-3, -8e-3, -9e-3}, {10e-3, 8e-3, -4e-3}, 1e-15);
}

TEST(RigMeshes, FollowTheirParameters) {
  RigMeshParams p;
  p.blade_width = 12e-3;
  p.blade_thickness = 1e-3;
  p.wedge_angle = 35 * kDeg;
  p.edge_radius = 0.05e-3;
  p.edge_segments = 5;
  p.indenter_radius = 3e-3;
  p.indenter_thickness = 4e-3;  // narrower than the nose: a partial arc
  p.span = 40e-3;
  p.shear_support.slot_width = 2e-3;
  const std::vector<RigMesh> meshes = make_rig_meshes(p);
  for (const RigMesh& m : meshes) expect_clean_solid(m);
  const RigMesh& blade = find(meshes, "shear_blade_pmors");
  EXPECT_NEAR(measured_wedge_angle(blade.mesh), 35 * kDeg, 1e-12);
  const geometry::Aabb b = blade.mesh.bounding_box();
  EXPECT_NEAR(b.extent().x(), 1e-3, 1e-15);
  EXPECT_NEAR(b.extent().y(), 12e-3, 1e-15);
  EXPECT_NEAR(b.min.z(), 0.0, 1e-18);  // odd facet count: the flat bottom facet sits at z = 0
  EXPECT_NEAR(find(meshes, "bend_supports").mesh.bounding_box().extent().x(), 40e-3 + 4e-3, 1e-15);
  EXPECT_NEAR(find(meshes, "bend_indenter").mesh.bounding_box().extent().x(), 4e-3, 1e-15);
  for (const Eigen::Vector3d& v : find(meshes, "shear_support").mesh.vertices()) EXPECT_GE(std::abs(v.x()), 1e-3 - 1e-18);
  // Facets along y are at most kRigFacetLength long.
  for (int t = 0; t < blade.mesh.num_triangles(); ++t) {
    for (int c = 0; c < 3; ++c) {
      EXPECT_LE(std::abs(blade.mesh.vertex(t, c).y() - blade.mesh.vertex(t, (c + 1) % 3).y()), kRigFacetLength + 1e-15);
    }
  }
}

TEST(RigMeshes, RefuseBadParametersAndNames) {
  RigMeshParams p;
  p.edge_radius = 1e-3;  // larger than the blade is thick
  EXPECT_THROW(make_rig_meshes(p), geometry::MeshError);
  p = RigMeshParams{};
  p.span = 3e-3;  // supports would overlap
  EXPECT_THROW(make_rig_meshes(p), geometry::MeshError);
  p = RigMeshParams{};
  p.shear_support.slot_width = 50e-3;
  EXPECT_THROW(make_rig_meshes(p), geometry::MeshError);
  EXPECT_THROW(make_rig_meshes(RigMeshParams{}, {"bend_indenter", "anvil"}), std::invalid_argument);
  EXPECT_EQ(make_rig_meshes(RigMeshParams{}, {"shear_support"}).size(), 1u);
}

TEST(RigMeshes, WrittenFilesReadBack) {
  test::TempDir dir("rig");
  for (const StlFormat format : {StlFormat::kBinary, StlFormat::kAscii}) {
    const std::vector<RigMesh> meshes = make_rig_meshes(RigMeshParams{});
    const std::vector<fs::path> paths = write_rig_meshes(meshes, dir.path(), format);
    ASSERT_EQ(paths.size(), meshes.size());
    for (std::size_t i = 0; i < meshes.size(); ++i) {
      const geometry::LoadedMesh loaded = geometry::load_mesh(paths[i]);
      EXPECT_EQ(loaded.mesh.num_triangles(), meshes[i].mesh.num_triangles()) << paths[i];
      EXPECT_TRUE(loaded.report.closed()) << loaded.report.summary();
      EXPECT_TRUE(loaded.report.consistently_wound()) << loaded.report.summary();
    }
  }
}

// meshes/*.stl are what `stalklab mesh` writes with the defaults (meshes/README.md gives the command): same
// triangle counts and vertices within float32 rounding. Regenerate the files if a generator changes.
TEST(RigMeshes, CommittedFilesMatchTheGenerator) {
  const std::vector<RigMesh> meshes = make_rig_meshes(RigMeshParams{});
  std::uintmax_t total_bytes = 0;
  for (const RigMesh& m : meshes) {
    const fs::path path = test::source_dir() / "meshes" / (m.name + ".stl");
    SCOPED_TRACE(path.string());
    ASSERT_TRUE(fs::exists(path)) << "regenerate with: stalklab mesh --out meshes";
    total_bytes += fs::file_size(path);
    const geometry::LoadedMesh loaded = geometry::load_mesh(path);
    ASSERT_EQ(loaded.mesh.num_triangles(), m.mesh.num_triangles());
    ASSERT_EQ(loaded.mesh.num_vertices(), m.mesh.num_vertices());
    EXPECT_TRUE(loaded.report.closed() && loaded.report.consistently_wound()) << loaded.report.summary();
    // Every generated vertex has a loaded vertex within float rounding (~1e-9 m at 20 mm).
    std::vector<Eigen::Vector3d> got = loaded.mesh.vertices();
    const auto less = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
      return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
    };
    std::sort(got.begin(), got.end(), less);
    for (const Eigen::Vector3d& v : m.mesh.vertices()) {
      double best = 1e300;
      for (const Eigen::Vector3d& g : got) best = std::min(best, (g - v).norm());
      ASSERT_LE(best, 4e-9) << v.transpose();
    }
  }
  EXPECT_LT(total_bytes, 1u << 20);
}

TEST(RigMeshes, CommandOptionsReproduceTheParameters) {
  const std::string o = rig_mesh_command_options(RigMeshParams{});
  for (const char* part : {"--span-mm 30 ", "--wedge-angle-deg 20 ", "--edge-radius-mm 0.01 ",
                           "--blade-thickness-mm 0.3 ", "--slot-width-mm 1"}) {
    EXPECT_NE(o.find(part), std::string::npos) << part << " in " << o;
  }
}

}  // namespace
}  // namespace stalklab::effectors
