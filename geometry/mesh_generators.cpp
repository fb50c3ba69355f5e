#include "geometry/mesh_generators.h"

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace stalklab::geometry {
namespace {

using Profile = std::vector<Eigen::Vector2d>;  // [m] (x, z) points of a strictly convex section, in order

void require(bool ok, const char* generator, const char* parameter, double value, const char* valid) {
  if (ok) return;
  std::ostringstream s;
  s << generator << ": " << parameter << " = " << value << "; valid is " << valid;
  throw MeshError(s.str());
}

// Makes every triangle's normal point away from `inside` (valid for convex parts).
void orient_outward(std::vector<Triangle>& triangles, const std::vector<Eigen::Vector3d>& v,
                    const Eigen::Vector3d& inside) {
  for (Triangle& t : triangles) {
    const Eigen::Vector3d n = (v[t[1]] - v[t[0]]).cross(v[t[2]] - v[t[0]]);
    const Eigen::Vector3d centroid = (v[t[0]] + v[t[1]] + v[t[2]]) / 3.0;
    if (n.dot(centroid - inside) < 0.0) std::swap(t[1], t[2]);
  }
}

// Extrudes a strictly convex (x, z) profile along y over [y0, y1] in `n_y` slices, caps both ends with a fan
// from the profile's first point, and orients every triangle outward.
TriangleMesh extrude_convex_profile(const Profile& profile, double y0, double y1, int n_y, std::string source) {
  const int m = static_cast<int>(profile.size());
  std::vector<Eigen::Vector3d> vertices;
  vertices.reserve(static_cast<std::size_t>(m) * (n_y + 1));
  for (int k = 0; k <= n_y; ++k) {
    const double y = y0 + (y1 - y0) * static_cast<double>(k) / n_y;
    for (const Eigen::Vector2d& p : profile) vertices.emplace_back(p.x(), y, p.y());
  }
  std::vector<Triangle> triangles;
  triangles.reserve(2 * static_cast<std::size_t>(m) * n_y + 2 * (m - 2));
  for (int k = 0; k < n_y; ++k) {
    for (int i = 0; i < m; ++i) {
      const int i1 = (i + 1) % m;
      const int a = k * m + i, b = k * m + i1, c = (k + 1) * m + i1, d = (k + 1) * m + i;
      triangles.push_back({a, b, c});
      triangles.push_back({a, c, d});
    }
  }
  for (int i = 1; i + 1 < m; ++i) {
    triangles.push_back({0, i, i + 1});
    triangles.push_back({n_y * m, n_y * m + i, n_y * m + i + 1});
  }
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& p : profile) centroid += p;
  centroid /= m;
  orient_outward(triangles, vertices, Eigen::Vector3d(centroid.x(), 0.5 * (y0 + y1), centroid.y()));
  return TriangleMesh(std::move(vertices), std::move(triangles), std::move(source));
}

// Arc of `radius` about (0, radius) through the origin, from angle -phi_max to +phi_max measured from -z,
// in `segments` facets: segments + 1 points, left (x < 0) to right.
void append_arc(Profile& profile, double radius, double phi_max, int segments) {
  for (int i = 0; i <= segments; ++i) {
    const double phi = -phi_max + 2.0 * phi_max * static_cast<double>(i) / segments;
    profile.emplace_back(radius * std::sin(phi), radius * (1.0 - std::cos(phi)));
  }
}

// Height of the lowest point of append_arc's polygon above the origin: 0 for an even number of facets (a vertex
// at phi = 0), the flat bottom facet's height otherwise.
double arc_lowest_z(double radius, double phi_max, int segments) {
  if (segments < 1) return 0.0;
  double phi_lowest = phi_max;
  for (int i = 0; i <= segments; ++i) {
    phi_lowest = std::min(phi_lowest, std::abs(-phi_max + 2.0 * phi_max * static_cast<double>(i) / segments));
  }
  return radius * (1.0 - std::cos(phi_lowest));
}

// Moves the profile so that its lowest point is at z = 0.
void drop_to_zero(Profile& profile, double lowest_z) {
  for (Eigen::Vector2d& q : profile) q.y() -= lowest_z;
}

}  // namespace

TriangleMesh make_box(const Eigen::Vector3d& min_corner, const Eigen::Vector3d& max_corner) {
  for (int k = 0; k < 3; ++k) {
    require(max_corner[k] > min_corner[k], "make_box", "max_corner - min_corner (per axis)",
            max_corner[k] - min_corner[k], "> 0 [m] on every axis");
  }
  const Profile rectangle{{min_corner.x(), min_corner.z()},
                          {max_corner.x(), min_corner.z()},
                          {max_corner.x(), max_corner.z()},
                          {min_corner.x(), max_corner.z()}};
  return extrude_convex_profile(rectangle, min_corner.y(), max_corner.y(), 1, "generated:box");
}

TriangleMesh make_flat_grid(double size_x, double size_y, int nx, int ny) {
  require(size_x > 0.0, "make_flat_grid", "size_x", size_x, "> 0 [m]");
  require(size_y > 0.0, "make_flat_grid", "size_y", size_y, "> 0 [m]");
  require(nx >= 1, "make_flat_grid", "nx", nx, ">= 1");
  require(ny >= 1, "make_flat_grid", "ny", ny, ">= 1");
  std::vector<Eigen::Vector3d> vertices;
  for (int j = 0; j <= ny; ++j) {
    for (int i = 0; i <= nx; ++i) {
      vertices.emplace_back(size_x * (static_cast<double>(i) / nx - 0.5), size_y * (static_cast<double>(j) / ny - 0.5),
                            0.0);
    }
  }
  std::vector<Triangle> triangles;
  const auto id = [nx](int i, int j) { return j * (nx + 1) + i; };
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  return TriangleMesh(std::move(vertices), std::move(triangles), "generated:flat_grid");
}

TriangleMesh make_cylinder(const CylinderParams& p) {
  require(p.radius > 0.0, "make_cylinder", "radius", p.radius, "> 0 [m]");
  require(p.length > 0.0, "make_cylinder", "length", p.length, "> 0 [m]");
  require(p.segments >= 3, "make_cylinder", "segments", p.segments, ">= 3");
  require(p.length_segments >= 1, "make_cylinder", "length_segments", p.length_segments, ">= 1");
  const double axis_norm = p.axis.norm();
  require(axis_norm > 0.0 && std::isfinite(axis_norm), "make_cylinder", "|axis|", axis_norm, "finite and > 0");
  Profile polygon;
  for (int i = 0; i < p.segments; ++i) {
    // Vertex 0 at the top of the section (+z before the axis rotation).
    const double theta = 0.5 * std::numbers::pi + 2.0 * std::numbers::pi * static_cast<double>(i) / p.segments;
    polygon.emplace_back(p.radius * std::cos(theta), p.radius * std::sin(theta));
  }
  TriangleMesh mesh =
      extrude_convex_profile(polygon, -0.5 * p.length, 0.5 * p.length, p.length_segments, "generated:cylinder");
  RigidTransform world_from_local;
  // Rotation taking +y onto the axis: about y x axis by the angle between them (a half turn about x when the
  // axis is -y).
  const Eigen::Vector3d y = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d a = p.axis / axis_norm;
  const Eigen::Vector3d k = y.cross(a);
  const double sin_angle = k.norm();
  const double angle = std::atan2(sin_angle, y.dot(a));
  const Eigen::Vector3d about = sin_angle > 0.0 ? Eigen::Vector3d(k / sin_angle) : Eigen::Vector3d::UnitX();
  world_from_local.rotation = Eigen::AngleAxisd(angle, about).toRotationMatrix();
  world_from_local.translation = p.center;
  mesh.transform(world_from_local);
  return mesh;
}

TriangleMesh make_bending_indenter(const BendingIndenterParams& p) {
  constexpr const char* kName = "make_bending_indenter";
  require(p.thickness > 0.0, kName, "thickness", p.thickness, "> 0 [m]");
  require(p.nose_radius >= 0.5 * p.thickness, kName, "nose_radius", p.nose_radius, ">= thickness / 2 [m]");
  require(p.width > 0.0, kName, "width", p.width, "> 0 [m]");
  require(p.nose_segments >= 2, kName, "nose_segments", p.nose_segments, ">= 2");
  require(p.width_segments >= 1, kName, "width_segments", p.width_segments, ">= 1");
  const double phi_max = std::asin(std::min(1.0, 0.5 * p.thickness / p.nose_radius));
  // With an odd number of facets the bottom is a flat facet: build the top at height + lowest, then move the
  // profile down so that the lowest line is at z = 0 and the top at `height`.
  const double lowest = arc_lowest_z(p.nose_radius, phi_max, p.nose_segments);
  const double arc_top = p.nose_radius * (1.0 - std::cos(phi_max)) - lowest;  // [m] where arc meets the sides
  require(p.height > arc_top, kName, "height", p.height, "> the nose arc's height R (1 - cos(asin(t / 2R))) [m]");
  Profile profile{{-0.5 * p.thickness, p.height + lowest}};
  append_arc(profile, p.nose_radius, phi_max, p.nose_segments);
  profile.emplace_back(0.5 * p.thickness, p.height + lowest);
  drop_to_zero(profile, lowest);
  return extrude_convex_profile(profile, -0.5 * p.width, 0.5 * p.width, p.width_segments,
                                "generated:bending_indenter");
}

TriangleMesh make_bending_supports(const BendingSupportsParams& p) {
  constexpr const char* kName = "make_bending_supports";
  require(p.radius > 0.0, kName, "radius", p.radius, "> 0 [m]");
  require(p.span > 2.0 * p.radius, kName, "span", p.span, "> 2 * radius [m] (the supports must not overlap)");
  CylinderParams c;
  c.axis = Eigen::Vector3d::UnitY();
  c.radius = p.radius;
  c.length = p.length;
  c.segments = p.segments;
  c.length_segments = p.length_segments;
  // make_cylinder puts a polygon vertex at the section's top (+z for an axis along y), so with the axis at
  // z = -radius the supports' highest lines are exactly at z = 0.
  c.center = {-0.5 * p.span, 0.0, -p.radius};
  TriangleMesh mesh = make_cylinder(c);
  c.center = {0.5 * p.span, 0.0, -p.radius};
  mesh.append(make_cylinder(c));
  mesh.set_source("generated:bending_supports");
  return mesh;
}

namespace {
// Bevel-top height measured from the arc circle's lowest point (the sharp apex when edge_radius = 0).
double bevel_top_from_circle(const ShearBladeParams& p) {
  const double half = 0.5 * p.wedge_angle;
  const double r = p.edge_radius;
  const double flank = (0.5 * p.thickness - r * std::cos(half)) / std::sin(half);  // [m] bevel face length
  return r * (1.0 - std::sin(half)) + flank * std::cos(half);
}
double blade_lowest_z(const ShearBladeParams& p) {
  return p.edge_radius > 0.0
             ? arc_lowest_z(p.edge_radius, 0.5 * std::numbers::pi - 0.5 * p.wedge_angle, p.edge_segments)
             : 0.0;
}
}  // namespace

double shear_blade_bevel_height(const ShearBladeParams& p) { return bevel_top_from_circle(p) - blade_lowest_z(p); }

std::vector<Eigen::Vector2d> shear_blade_section(const ShearBladeParams& p) {
  constexpr const char* kName = "make_shear_blade";
  require(p.thickness > 0.0, kName, "thickness", p.thickness, "> 0 [m]");
  require(p.wedge_angle > 0.0 && p.wedge_angle < std::numbers::pi, kName, "wedge_angle", p.wedge_angle,
          "in (0, pi) [rad]");
  require(p.edge_radius >= 0.0, kName, "edge_radius", p.edge_radius, ">= 0 [m]");
  const double half = 0.5 * p.wedge_angle;
  const double r = p.edge_radius;
  require(r * std::cos(half) < 0.5 * p.thickness, kName, "edge_radius", r,
          "< thickness / (2 cos(wedge_angle / 2)) [m] (larger arcs leave no bevel face)");
  require(p.edge_radius == 0.0 || p.edge_segments >= 1, kName, "edge_segments", p.edge_segments, ">= 1");
  const double bevel_top = bevel_top_from_circle(p);
  require(p.height > shear_blade_bevel_height(p), kName, "height", p.height,
          "> the bevel height (see shear_blade_bevel_height) [m]");

  // Built about the arc circle's lowest point; odd edge_segments leave a flat bottom facet, moved to z = 0.
  const double lowest = blade_lowest_z(p);
  const double top = p.height + lowest;
  Profile profile{{-0.5 * p.thickness, top}, {-0.5 * p.thickness, bevel_top}};
  if (r > 0.0) {
    append_arc(profile, r, 0.5 * std::numbers::pi - half, p.edge_segments);
  } else {
    profile.emplace_back(0.0, 0.0);  // sharp apex
  }
  profile.emplace_back(0.5 * p.thickness, bevel_top);
  profile.emplace_back(0.5 * p.thickness, top);
  drop_to_zero(profile, lowest);
  return profile;
}

TriangleMesh make_shear_blade(const ShearBladeParams& p) {
  constexpr const char* kName = "make_shear_blade";
  require(p.width > 0.0, kName, "width", p.width, "> 0 [m]");
  require(p.width_segments >= 1, kName, "width_segments", p.width_segments, ">= 1");
  return extrude_convex_profile(shear_blade_section(p), -0.5 * p.width, 0.5 * p.width, p.width_segments,
                                "generated:shear_blade");
}

TriangleMesh make_support_plate(const SupportPlateParams& p) {
  constexpr const char* kName = "make_support_plate";
  require(p.length > 0.0, kName, "length", p.length, "> 0 [m]");
  require(p.width > 0.0, kName, "width", p.width, "> 0 [m]");
  require(p.thickness > 0.0, kName, "thickness", p.thickness, "> 0 [m]");
  TriangleMesh mesh = make_box({-0.5 * p.length, -0.5 * p.width, -p.thickness}, {0.5 * p.length, 0.5 * p.width, 0.0});
  mesh.set_source("generated:support_plate");
  return mesh;
}

}  // namespace stalklab::geometry
