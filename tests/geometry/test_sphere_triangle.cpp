#include <cmath>
#include <numbers>
#include <numeric>
#include <random>

#include <gtest/gtest.h>

#include "geometry/mesh_generators.h"
#include "geometry/sphere_triangle.h"
#include "geometry/triangle_bvh.h"
#include "common/units.h"

namespace stalklab::geometry {
namespace {

constexpr FeatureKind kFace = FeatureKind::kFace;
constexpr FeatureKind kEdge = FeatureKind::kEdge;
constexpr FeatureKind kVertex = FeatureKind::kVertex;

// ---------------------------------------------------------------- closest point, hand-computed answers

struct ClosestCase {
  Eigen::Vector3d p;
  Eigen::Vector3d expected_point;
  TriangleFeature expected_feature;
};

TEST(ClosestPoint, RightTriangleAllRegions) {
  const Eigen::Vector3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  const ClosestCase cases[] = {
      {{0.2, 0.2, 0.5}, {0.2, 0.2, 0.0}, {kFace, 0}},
      {{0.2, 0.2, -0.5}, {0.2, 0.2, 0.0}, {kFace, 0}},   // below: same point (two-sided)
      {{0.5, -0.3, 0.1}, {0.5, 0.0, 0.0}, {kEdge, 0}},   // edge ab
      {{0.8, 0.8, 0.0}, {0.5, 0.5, 0.0}, {kEdge, 1}},    // edge bc
      {{-0.2, 0.5, 0.3}, {0.0, 0.5, 0.0}, {kEdge, 2}},   // edge ca
      {{-1.0, -1.0, 0.2}, {0.0, 0.0, 0.0}, {kVertex, 0}},
      {{2.0, -0.5, 0.0}, {1.0, 0.0, 0.0}, {kVertex, 1}},
      {{-0.1, 1.5, -0.4}, {0.0, 1.0, 0.0}, {kVertex, 2}},
  };
  for (const ClosestCase& k : cases) {
    const ClosestPoint r = closest_point_on_triangle(k.p, a, b, c);
    EXPECT_NEAR((r.point - k.expected_point).norm(), 0.0, 1e-15) << k.p.transpose();
    EXPECT_EQ(r.feature, k.expected_feature) << k.p.transpose();
    EXPECT_NEAR(r.barycentric.sum(), 1.0, 1e-15);
    EXPECT_NEAR((r.barycentric[0] * a + r.barycentric[1] * b + r.barycentric[2] * c - r.point).norm(), 0.0, 1e-15);
  }
  // Face barycentric weights: (0.2, 0.2) -> (0.6, 0.2, 0.2).
  const ClosestPoint f = closest_point_on_triangle({0.2, 0.2, 0.5}, a, b, c);
  EXPECT_NEAR((f.barycentric - Eigen::Vector3d(0.6, 0.2, 0.2)).norm(), 0.0, 1e-15);
}

TEST(ClosestPoint, TiltedTriangle) {
  // Triangle in the plane x + y + z = 1.
  const Eigen::Vector3d a(1, 0, 0), b(0, 1, 0), c(0, 0, 1);
  const ClosestPoint face = closest_point_on_triangle({1, 1, 1}, a, b, c);
  EXPECT_EQ(face.feature, (TriangleFeature{kFace, 0}));
  EXPECT_NEAR((face.point - Eigen::Vector3d::Constant(1.0 / 3.0)).norm(), 0.0, 1e-15);
  // (1, 1, -1) lies in the plane, beyond edge ab: projects to its midpoint.
  const ClosestPoint edge = closest_point_on_triangle({1, 1, -1}, a, b, c);
  EXPECT_EQ(edge.feature, (TriangleFeature{kEdge, 0}));
  EXPECT_NEAR((edge.point - Eigen::Vector3d(0.5, 0.5, 0.0)).norm(), 0.0, 1e-15);
  // Far beyond corner c along its outward bisector.
  const ClosestPoint vertex = closest_point_on_triangle({-1, -1, 3}, a, b, c);
  EXPECT_EQ(vertex.feature, (TriangleFeature{kVertex, 2}));
  EXPECT_NEAR((vertex.point - c).norm(), 0.0, 1e-15);
}

TEST(ClosestPoint, NeverFartherThanAnySampleOfTheTriangle) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng)), c(u(rng), u(rng), u(rng));
    const Eigen::Vector3d p = 2.0 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    const ClosestPoint r = closest_point_on_triangle(p, a, b, c);
    EXPECT_GE(r.barycentric.minCoeff(), 0.0);
    const double d = (r.point - p).norm();
    constexpr int kN = 60;
    for (int i = 0; i <= kN; ++i) {
      for (int j = 0; i + j <= kN; ++j) {
        const Eigen::Vector3d s = a + (static_cast<double>(i) / kN) * (b - a) + (static_cast<double>(j) / kN) * (c - a);
        ASSERT_LE(d, (s - p).norm() + 1e-12) << "trial " << trial;
      }
    }
    // The feature agrees with the barycentric weights.
    const int zeros = static_cast<int>((r.barycentric.array() == 0.0).count());
    if (r.feature.kind == kFace) {
      EXPECT_EQ(zeros, 0);
    } else if (r.feature.kind == kEdge) {
      EXPECT_EQ(r.barycentric[(r.feature.index + 2) % 3], 0.0);
    } else {
      EXPECT_EQ(r.barycentric[r.feature.index], 1.0);
    }
  }
}

// ---------------------------------------------------------------- contacts

struct World {
  std::shared_ptr<const TriangleMesh> mesh;
  TriangleBvh bvh;
  explicit World(TriangleMesh m)
      : mesh(std::make_shared<const TriangleMesh>(std::move(m))), bvh(mesh) {}
  std::vector<MeshContact> contacts(const Eigen::Vector3d& c, double r) {
    std::vector<MeshContact> out;
    collect_contacts(*mesh, bvh, c, r, scratch, out);
    return out;
  }
  std::vector<MeshContact> brute_force(const Eigen::Vector3d& c, double r) {
    std::vector<int> all(mesh->num_triangles());
    std::iota(all.begin(), all.end(), 0);
    std::vector<MeshContact> out;
    collect_contacts_from_candidates(*mesh, all, c, r, scratch, out);
    return out;
  }
  ContactScratch scratch;
};

void expect_single_plane_contact(const std::vector<MeshContact>& contacts, const Eigen::Vector3d& center, double r,
                                 const Eigen::Vector3d& plane_point, const Eigen::Vector3d& plane_normal,
                                 const std::string& where) {
  ASSERT_EQ(contacts.size(), 1u) << where;
  const MeshContact& k = contacts[0];
  const double height = (center - plane_point).dot(plane_normal);
  EXPECT_NEAR((k.normal - plane_normal).norm(), 0.0, 1e-12) << where;
  EXPECT_NEAR(k.overlap, r - height, 1e-12 * r) << where;
  EXPECT_NEAR((k.point - (center - height * plane_normal)).norm(), 0.0, 1e-12 * r) << where;
  EXPECT_GT(k.overlap, 0.0);
}

TEST(Contacts, SphereOnAFlatGridHasOneContactWherever) {
  // 20 x 20 squares of 1 mm (800 triangles), plane z = 0, normal +z.
  World w(make_flat_grid(20e-3, 20e-3, 20, 20));
  const double cell = 1e-3;
  const Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  struct Spot {
    double x, y;
    const char* name;
  };
  const Spot spots[] = {
      {0.3 * cell, 0.1 * cell, "face interior"},
      {0.5 * cell, 0.5 * cell, "diagonal shared edge"},
      {0.0, 0.37 * cell, "axis-parallel shared edge"},
      {0.37 * cell, 0.0, "other axis-parallel shared edge"},
      {0.0, 0.0, "shared vertex (6 triangles)"},
      {cell, -2.0 * cell, "another shared vertex"},
  };
  for (const double r : {0.3e-3, 0.9e-3, 3.1e-3}) {  // from a few triangles to dozens inside the sphere
    for (const Spot& s : spots) {
      for (const double overlap_fraction : {0.01, 0.3}) {
        const Eigen::Vector3d c(s.x, s.y, r * (1.0 - overlap_fraction));
        const std::string where =
            std::string(s.name) + " r=" + std::to_string(r) + " f=" + std::to_string(overlap_fraction);
        expect_single_plane_contact(w.contacts(c, r), c, r, Eigen::Vector3d::Zero(), n, where);
        // From below, the two-sided surface pushes down.
        const Eigen::Vector3d below(s.x, s.y, -c.z());
        expect_single_plane_contact(w.contacts(below, r), below, r, Eigen::Vector3d::Zero(), -n, where + " below");
      }
    }
  }
  // Random positions over the interior.
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> xy(-8e-3, 8e-3);
  std::uniform_real_distribution<double> radius_of(0.1e-3, 2e-3);
  for (int i = 0; i < 2000; ++i) {
    const double r = radius_of(rng);
    const Eigen::Vector3d c(xy(rng), xy(rng), 0.9 * r);
    expect_single_plane_contact(w.contacts(c, r), c, r, Eigen::Vector3d::Zero(), n, "random " + std::to_string(i));
  }
  EXPECT_TRUE(w.contacts({0, 0, 1.01e-3}, 1e-3).empty());  // just out of reach
}

TEST(Contacts, SphereOnAFanVertexHasOneContact) {
  // Seven irregular triangles around a centre vertex, in a tilted plane.
  std::vector<Eigen::Vector3d> v{{0, 0, 0}};
  const double angles[] = {0.0, 0.8, 1.5, 2.6, 3.3, 4.4, 5.5};
  const double radii[] = {2e-3, 3e-3, 2.5e-3, 2e-3, 3.5e-3, 2.2e-3, 2.8e-3};
  for (int i = 0; i < 7; ++i) v.emplace_back(radii[i] * std::cos(angles[i]), radii[i] * std::sin(angles[i]), 0.0);
  std::vector<Triangle> t;
  for (int i = 0; i < 7; ++i) t.push_back({0, 1 + i, 1 + (i + 1) % 7});
  TriangleMesh fan(v, t, "fan");
  const RigidTransform tilt = RigidTransform::from_axis_angle(Eigen::Vector3d(1, 1, 0), 0.4, {2e-3, -1e-3, 3e-3});
  fan.transform(tilt);
  World w(std::move(fan));
  const Eigen::Vector3d n = tilt.apply_vector(Eigen::Vector3d::UnitZ());
  const Eigen::Vector3d origin = tilt.apply_point(Eigen::Vector3d::Zero());
  const double r = 0.5e-3;
  // On the vertex, on a spoke edge, in a face; small and large spheres.
  for (const Eigen::Vector3d& in_plane : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.4e-3, 0, 0),
                                          Eigen::Vector3d(0.3e-3, 0.2e-3, 0), Eigen::Vector3d(-0.2e-3, 0.05e-3, 0)}) {
    for (const double radius : {r, 1.5e-3}) {
      const Eigen::Vector3d c = tilt.apply_point(in_plane + Eigen::Vector3d(0, 0, 0.8 * radius));
      expect_single_plane_contact(w.contacts(c, radius), c, radius, origin, n, "fan");
    }
  }
  const auto on_vertex = w.contacts(tilt.apply_point({0, 0, 0.8 * r}), r);
  ASSERT_EQ(on_vertex.size(), 1u);
  EXPECT_NEAR((on_vertex[0].point - origin).norm(), 0.0, 1e-15);
}

TEST(Contacts, UnweldedGridStillHasOneContact) {
  // The same grid as a triangle soup (no shared indices): only the geometric rules can merge.
  const TriangleMesh grid = make_flat_grid(10e-3, 10e-3, 10, 10);
  std::vector<Eigen::Vector3d> v;
  std::vector<Triangle> t;
  for (int i = 0; i < grid.num_triangles(); ++i) {
    for (int k = 0; k < 3; ++k) v.push_back(grid.vertex(i, k));
    t.push_back({3 * i, 3 * i + 1, 3 * i + 2});
  }
  World w(TriangleMesh(v, t, "soup"));
  for (const Eigen::Vector3d& xy : {Eigen::Vector3d(0.3e-3, 0.1e-3, 0), Eigen::Vector3d(0.5e-3, 0.5e-3, 0),
                                    Eigen::Vector3d(0, 0.3e-3, 0), Eigen::Vector3d(0, 0, 0)}) {
    for (const double r : {0.4e-3, 2.5e-3}) {
      const Eigen::Vector3d c = xy + Eigen::Vector3d(0, 0, 0.7 * r);
      expect_single_plane_contact(w.contacts(c, r), c, r, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ(), "soup");
    }
  }
}

// Two planar faces (each two triangles) meeting at a sharp edge along y at z = 0, opening upward: a wedge
// like a blade's bevel. half_angle is each face's angle from the vertical.
TriangleMesh wedge(double half_angle, double width, double face_length) {
  const double sx = face_length * std::sin(half_angle), sz = face_length * std::cos(half_angle);
  const double hw = 0.5 * width;
  std::vector<Eigen::Vector3d> v{{0, -hw, 0}, {0, hw, 0}, {-sx, -hw, sz}, {-sx, hw, sz}, {sx, -hw, sz}, {sx, hw, sz}};
  std::vector<Triangle> t{{0, 2, 3}, {0, 3, 1}, {0, 1, 5}, {0, 5, 4}};  // outward (away from the inside, +z)
  return TriangleMesh(v, t, "wedge");
}

TEST(Contacts, SpherePressedOnAWedgeEdgeHasOneContact) {
  const double half = units::radians(10.0);
  World w(wedge(half, 10e-3, 3e-3));
  const double r = 0.5e-3, depth = 0.05e-3;
  // Straight below the edge, at several places along it (the edge is one mesh edge shared by two triangles,
  // one of each face).
  for (const double y : {-4e-3, -1e-3, 0.0, 2.5e-3, 4.9e-3}) {
    const Eigen::Vector3d c(0, y, -(r - depth));
    const auto k = w.contacts(c, r);
    ASSERT_EQ(k.size(), 1u) << "y = " << y;
    EXPECT_EQ(k[0].feature.kind, kEdge);
    EXPECT_NEAR((k[0].normal - Eigen::Vector3d(0, 0, -1)).norm(), 0.0, 1e-12);
    EXPECT_NEAR(k[0].overlap, depth, 1e-12 * r);
    EXPECT_NEAR((k[0].point - Eigen::Vector3d(0, y, 0)).norm(), 0.0, 1e-12 * r);
  }
  // Beside the edge, in the edge's Voronoi wedge (normal tilted but within the faces' normals): still one.
  const Eigen::Vector3d tilted_dir = Eigen::Vector3d(std::sin(0.5), 0, -std::cos(0.5));  // 0.5 rad < 80 deg
  const Eigen::Vector3d c = (r - depth) * tilted_dir;
  const auto k = w.contacts(c, r);
  ASSERT_EQ(k.size(), 1u);
  EXPECT_NEAR((k[0].normal - tilted_dir).norm(), 0.0, 1e-12);
  // Against a bevel face: one face contact with the face's outward normal.
  const Eigen::Vector3d face_normal(std::cos(half), 0, -std::sin(half));  // right face, outward
  const Eigen::Vector3d on_face(1.5e-3 * std::sin(half), 0.3e-3, 1.5e-3 * std::cos(half));
  const Eigen::Vector3d cf = on_face + (r - depth) * face_normal;
  const auto kf = w.contacts(cf, r);
  ASSERT_EQ(kf.size(), 1u);
  EXPECT_EQ(kf[0].feature.kind, kFace);
  EXPECT_NEAR((kf[0].normal - face_normal).norm(), 0.0, 1e-12);
  EXPECT_NEAR(kf[0].overlap, depth, 1e-12 * r);
}

TEST(Contacts, SpherePressedOnABladeEdgeHasOneContact) {
  // Generated blades, sharp and rounded, with the edge split along y so that it has interior vertices.
  for (const double edge_radius : {0.0, 40e-6}) {
    ShearBladeParams p;
    p.thickness = 1e-3;
    p.edge_radius = edge_radius;
    p.edge_segments = 6;
    p.width_segments = 5;
    World w(make_shear_blade(p));
    const double r = 0.2e-3, depth = 5e-6;
    // Mid-slice, off-centre, and on a ring of vertices between two width slices.
    for (const double y : {0.0, 0.3e-3, -0.5 * p.width + 2.0 * p.width / 5.0}) {
      for (const double angle : {0.0, 0.3, -0.6}) {  // radial directions below the edge
        // Centre along a ray from the edge arc's centre, so the exact contact normal is that ray.
        const Eigen::Vector3d dir(std::sin(angle), 0, -std::cos(angle));
        const Eigen::Vector3d arc_center(0, y, edge_radius);
        const Eigen::Vector3d c = arc_center + (edge_radius + r - depth) * dir;
        const auto k = w.contacts(c, r);
        ASSERT_EQ(k.size(), 1u) << "edge_radius " << edge_radius << " y " << y << " angle " << angle;
        EXPECT_GT(k[0].overlap, 0.0);
        // Faceted arc: the contact normal is within the facet angle of the exact ray.
        // (6 facets over 160 degrees: up to 13.3 degrees, a chord of 0.232.)
        EXPECT_LT((k[0].normal - dir).norm(), edge_radius > 0 ? 0.24 : 1e-12);
        if (edge_radius == 0.0) {
          EXPECT_NEAR(k[0].overlap, depth, 1e-12 * r);
        }
      }
    }
  }
}

TEST(Contacts, ConcaveGrooveKeepsTwoContacts) {
  // A V-groove (two faces meeting at a concave edge) holds a sphere touching both faces: two contacts, and
  // the merge rules must not swallow one.
  const double half = units::radians(30.0);
  TriangleMesh groove = wedge(half, 10e-3, 3e-3);
  groove.flip_winding();  // inside of the wedge is now "outside": a groove seen from +z
  World w(std::move(groove));
  const double r = 0.5e-3;
  // Centre on the groove's axis at the height where it is r * 0.95 from each face.
  const double height = 0.95 * r / std::sin(half);
  const auto k = w.contacts({0, 0.2e-3, height}, r);
  ASSERT_EQ(k.size(), 2u);
  EXPECT_EQ(k[0].feature.kind, kFace);
  EXPECT_EQ(k[1].feature.kind, kFace);
  EXPECT_NEAR(k[0].overlap, 0.05 * r, 1e-12 * r);
  EXPECT_NEAR(k[1].overlap, 0.05 * r, 1e-12 * r);
  EXPECT_NEAR(k[0].normal.x(), -k[1].normal.x(), 1e-12);
}

TEST(Contacts, BoxCornerAndEdgeGiveOneContact) {
  World w(make_box({0, 0, 0}, {2e-3, 2e-3, 2e-3}));
  const double r = 0.3e-3, d = 0.2e-3;
  // Beyond the corner (2,2,2) mm along the diagonal: one vertex contact.
  const Eigen::Vector3d diag = Eigen::Vector3d::Ones().normalized();
  const auto kc = w.contacts(Eigen::Vector3d::Constant(2e-3) + d * diag, r);
  ASSERT_EQ(kc.size(), 1u);
  EXPECT_EQ(kc[0].feature.kind, kVertex);
  EXPECT_NEAR((kc[0].normal - diag).norm(), 0.0, 1e-12);
  EXPECT_NEAR(kc[0].overlap, r - d, 1e-12 * r);
  // Beyond the top edge x = 2 mm, z = 2 mm, along it and at its end vertices.
  const Eigen::Vector3d e = Eigen::Vector3d(1, 0, 1).normalized();
  for (const double y : {0.0, 0.7e-3, 2e-3}) {
    const auto ke = w.contacts(Eigen::Vector3d(2e-3, y, 2e-3) + d * e, r);
    ASSERT_EQ(ke.size(), 1u) << y;
    EXPECT_NEAR((ke[0].normal - e).norm(), 0.0, 1e-12);
  }
  // Resting on the top face right over the diagonal that splits it: one contact.
  const auto kf = w.contacts({1e-3, 1e-3, 2e-3 + d}, r);
  ASSERT_EQ(kf.size(), 1u);
  EXPECT_NEAR((kf[0].normal - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-12);
}

TEST(Contacts, BvhAndBruteForceAgree) {
  ShearBladeParams p;
  p.thickness = 1e-3;
  p.edge_radius = 50e-6;
  p.width_segments = 4;
  TriangleMesh mesh = make_shear_blade(p);
  mesh.append(make_flat_grid(20e-3, 20e-3, 12, 12));
  World w(std::move(mesh));
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int non_empty = 0;
  for (int i = 0; i < 3000; ++i) {
    const Eigen::Vector3d c(1.5e-3 * u(rng), 12e-3 * u(rng), 2e-3 * u(rng));
    const double r = 0.05e-3 + 0.6e-3 * (0.5 + 0.5 * u(rng));
    const auto a = w.contacts(c, r);
    const auto b = w.brute_force(c, r);
    ASSERT_EQ(a.size(), b.size()) << i;
    for (std::size_t j = 0; j < a.size(); ++j) {
      EXPECT_EQ(a[j].triangle, b[j].triangle);
      EXPECT_EQ(a[j].feature, b[j].feature);
      EXPECT_EQ(a[j].overlap, b[j].overlap);
      EXPECT_GT(a[j].overlap, 0.0);
      EXPECT_NEAR(a[j].normal.norm(), 1.0, 1e-14);
      EXPECT_NEAR(a[j].distance + a[j].overlap, r, 1e-15);
    }
    non_empty += a.empty() ? 0 : 1;
  }
  EXPECT_GT(non_empty, 300);
}

// The same contact: a face by its triangle, a shared edge or vertex by its mesh vertices (which of the
// triangles sharing it reports it may differ by rounding when the frames differ).
bool same_identity(const MeshContact& a, const MeshContact& b) {
  if (a.feature.kind != b.feature.kind) return false;
  return a.feature.kind == kFace ? a.triangle == b.triangle : a.feature_vertices == b.feature_vertices;
}

// Coordinates on a 2^-30 m grid (~0.93 nm): adding 1 m is exact, so an algorithm that works relative to the
// triangle loses nothing and must give the same contacts bit for bit; one computing with absolute
// coordinates (n.p - n.a) would lose ~1e-16 m, i.e. ~1e-11 of a 10 um overlap.
double on_dyadic_grid(double x) { return std::ldexp(std::round(std::ldexp(x, 30)), -30); }

TriangleMesh dyadic(TriangleMesh m) {
  std::vector<Eigen::Vector3d> v = m.vertices();
  for (Eigen::Vector3d& p : v) p = p.unaryExpr(&on_dyadic_grid);
  return TriangleMesh(v, m.triangles(), m.source());
}

void expect_same_contacts(const std::vector<MeshContact>& a, const std::vector<MeshContact>& b,
                          const Eigen::Vector3d& offset, double length_scale, const std::string& where) {
  ASSERT_EQ(a.size(), b.size()) << where;
  for (std::size_t j = 0; j < a.size(); ++j) {
    EXPECT_EQ(a[j].triangle, b[j].triangle) << where;
    EXPECT_EQ(a[j].feature, b[j].feature) << where;
    EXPECT_LE(std::abs(a[j].overlap - b[j].overlap), 1e-12 * a[j].overlap) << where;
    EXPECT_LE((a[j].normal - b[j].normal).norm(), 1e-12) << where;
    EXPECT_LE(((b[j].point - offset) - a[j].point).norm(), 1e-12 * length_scale) << where;
  }
}

TEST(Contacts, MeshOneMetreFromOriginGivesIdenticalContacts) {
  ShearBladeParams p;
  p.thickness = 1e-3;
  p.edge_radius = 50e-6;
  p.width_segments = 3;
  TriangleMesh near = make_shear_blade(p);
  near.append(make_flat_grid(20e-3, 20e-3, 8, 8));
  near = dyadic(std::move(near));
  const Eigen::Vector3d offset(1.0, 1.0, 1.0);
  World w0(near);
  World w1(transformed(near, RigidTransform::from_translation(offset)));
  ASSERT_TRUE(w1.mesh->vertices()[5] - offset == near.vertices()[5]);  // the translation itself was exact
  std::mt19937 rng(29);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double length_scale = 20e-3;  // [m] mesh size
  int compared = 0;
  for (int i = 0; i < 3000; ++i) {
    const Eigen::Vector3d c =
        Eigen::Vector3d(1.2e-3 * u(rng), 10e-3 * u(rng), 1.0e-3 * u(rng)).unaryExpr(&on_dyadic_grid);
    const double r = 0.2e-3;
    const auto a = w0.contacts(c, r);
    const auto b = w1.contacts(c + offset, r);
    expect_same_contacts(a, b, offset, length_scale, "query " + std::to_string(i));
    compared += static_cast<int>(a.size());
  }
  EXPECT_GT(compared, 200);
}

TEST(Contacts, MeshOneMetreFromOriginArbitraryCoordinates) {
  // Without the dyadic grid the translation itself rounds every coordinate (~1e-16 m), so the two meshes are
  // not the same mesh; this is a sanity check that nothing is lost beyond what that perturbation moves. The
  // blade's edge facets are 17 um wide: 1e-16 m tilts one by ~6e-12 rad, which moves the foot point of a
  // centre 1 mm away by ~6e-15 m. Hence 2e-11 r (2e-14 m) on the point, the overlap and the centre-to-point
  // vector d * n. (The unit normal alone moves by ~1e-16 m / d, unbounded as the centre nears the surface.)
  // The exactness claim itself is MeshOneMetreFromOriginGivesIdenticalContacts.
  constexpr double kTol = 2e-11;
  ShearBladeParams p;
  p.thickness = 1e-3;
  p.edge_radius = 50e-6;
  TriangleMesh near = make_shear_blade(p);
  near.append(make_flat_grid(20e-3, 20e-3, 7, 9));
  const Eigen::Vector3d offset(0.7, -0.9, 1.1);
  World w0(near);
  World w1(transformed(near, RigidTransform::from_translation(offset)));
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int compared = 0;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d c(1.2e-3 * u(rng), 10e-3 * u(rng), 1.0e-3 * u(rng));
    const double r = 1e-3;
    const auto a = w0.contacts(c, r);
    const auto b = w1.contacts(c + offset, r);
    ASSERT_EQ(a.size(), b.size()) << i;
    for (std::size_t j = 0; j < a.size(); ++j) {
      EXPECT_TRUE(same_identity(a[j], b[j])) << i;
      EXPECT_LE(std::abs(a[j].overlap - b[j].overlap), kTol * r) << i;
      EXPECT_LE((a[j].distance * a[j].normal - b[j].distance * b[j].normal).norm(), kTol * r) << i;
      EXPECT_LE(((b[j].point - offset) - a[j].point).norm(), kTol * r) << i;
    }
    compared += static_cast<int>(a.size());
  }
  EXPECT_GT(compared, 1000);
}

TEST(Contacts, WorldFrameOverloadMatchesAMovedMesh) {
  const TriangleMesh local = make_shear_blade({});
  const RigidTransform world_from_tool =
      RigidTransform::from_axis_angle(Eigen::Vector3d(0.2, 1.0, -0.3), 0.9, {0.02, -0.01, 0.05});
  World in_tool(local);
  World in_world(transformed(local, world_from_tool));
  std::mt19937 rng(37);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int compared = 0;
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Vector3d c_tool(0.5e-3 * u(rng), 14e-3 * u(rng), 1e-3 + 1e-3 * u(rng));
    const Eigen::Vector3d c_world = world_from_tool.apply_point(c_tool);
    const double r = 0.3e-3;
    std::vector<MeshContact> a;
    collect_contacts(*in_tool.mesh, in_tool.bvh, world_from_tool, c_world, r, in_tool.scratch, a);
    const auto b = in_world.contacts(c_world, r);
    ASSERT_EQ(a.size(), b.size()) << i;
    for (std::size_t j = 0; j < a.size(); ++j) {
      EXPECT_TRUE(same_identity(a[j], b[j])) << i;
      EXPECT_NEAR(a[j].overlap, b[j].overlap, 1e-12 * r);
      EXPECT_NEAR((a[j].normal - b[j].normal).norm(), 0.0, 1e-11);
      EXPECT_NEAR((a[j].point - b[j].point).norm(), 0.0, 1e-12 * 0.05);
    }
    compared += static_cast<int>(a.size());
  }
  EXPECT_GT(compared, 100);
}

TEST(Contacts, FeatureIdentityNamesMeshVertices) {
  // A box's corner and edge have Voronoi regions of their own, so the feature there is not a rounding choice.
  World w(make_box({0, 0, 0}, {2e-3, 2e-3, 2e-3}));
  const auto& v = w.mesh->vertices();
  const double r = 0.3e-3, d = 0.2e-3;
  const auto corner = w.contacts(Eigen::Vector3d::Constant(2e-3) + d * Eigen::Vector3d::Ones().normalized(), r);
  ASSERT_EQ(corner.size(), 1u);
  EXPECT_EQ(corner[0].feature.kind, kVertex);
  ASSERT_GE(corner[0].feature_vertices[0], 0);
  EXPECT_EQ(v[corner[0].feature_vertices[0]], Eigen::Vector3d::Constant(2e-3));
  EXPECT_EQ(corner[0].feature_vertices[1], -1);
  // Beyond the middle of the edge from (2, 0, 2) mm to (2, 2, 2) mm.
  const auto edge = w.contacts(Eigen::Vector3d(2e-3, 1e-3, 2e-3) + d * Eigen::Vector3d(1, 0, 1).normalized(), r);
  ASSERT_EQ(edge.size(), 1u);
  EXPECT_EQ(edge[0].feature.kind, kEdge);
  const auto [i, j] = edge[0].feature_vertices;
  ASSERT_LT(i, j);
  ASSERT_GE(i, 0);
  const Eigen::Vector3d lo = v[i].cwiseMin(v[j]), hi = v[i].cwiseMax(v[j]);
  EXPECT_EQ(lo, Eigen::Vector3d(2e-3, 0, 2e-3));
  EXPECT_EQ(hi, Eigen::Vector3d(2e-3, 2e-3, 2e-3));
  // Over a node of a flat grid the feature is whichever the rounding picks (vertex, or an edge or face
  // containing it), but there is one contact, at the node.
  World grid(make_flat_grid(4e-3, 4e-3, 4, 4));
  const auto node = grid.contacts({0, 0, 0.1e-3}, 0.2e-3);
  ASSERT_EQ(node.size(), 1u);
  EXPECT_NEAR(node[0].point.norm(), 0.0, 1e-18);
}

TEST(Contacts, ZeroOrNegativeRadiusGivesNothing) {
  World w(make_flat_grid(4e-3, 4e-3, 2, 2));
  EXPECT_TRUE(w.contacts({0, 0, 0}, 0.0).empty());
  EXPECT_TRUE(w.contacts({0, 0, 0}, -1.0).empty());
}

TEST(Contacts, CentreExactlyOnTheSurfaceUsesTheFaceNormal) {
  World w(make_flat_grid(4e-3, 4e-3, 2, 2));
  const auto k = w.contacts({0.3e-3, 0.1e-3, 0.0}, 0.2e-3);
  ASSERT_EQ(k.size(), 1u);
  EXPECT_NEAR((k[0].normal - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-15);
  EXPECT_NEAR(k[0].overlap, 0.2e-3, 1e-18);
}

}  // namespace
}  // namespace stalklab::geometry
