// Parametric tool meshes, in metres.
//
// Tool frame convention (every generator here):
//   x : along the stalk axis;
//   y : along the blade's cutting edge, the indenter's nose and the supports' axes (across the stalk);
//   z : up; tools move along -z (downward) onto the stalk.
// Each tool's working feature sits at the origin:
//   shear blade     cutting edge (its lowest line) on the y axis (x = 0, z = 0), centred in y, body in z > 0;
//   bending indenter nose tip line on the y axis, centred in y, body in z > 0;
//   bending supports two cylinders along y at x = -span/2 and x = +span/2, their tops touching z = 0
//                    (a stalk of diameter D lying on them has its axis at z = D/2);
//   support plate   top face at z = 0, centred in x and y, body in z < 0.
// Place a tool in the world with a RigidTransform `world_from_tool`.
//
// Every mesh is closed, consistently wound with outward normals and welded (shared vertices stored once), so
// validate() reports no open edges and no winding problems. Invalid parameters throw MeshError naming the
// generator, the parameter and the valid range.
//
// Default dimensions are illustrative, not from the source paper (it names the probes, P/3PB and P/MORS, but
// gives no drawings), except the support span L3 = 30 mm (DESIGN.md, implied by its Table 1).
#pragma once

#include <numbers>
#include <vector>

#include <Eigen/Core>

#include "geometry/triangle_mesh.h"
#include "common/units.h"

namespace stalklab::geometry {

// Axis-aligned box, 8 vertices, 12 triangles.
TriangleMesh make_box(const Eigen::Vector3d& min_corner, const Eigen::Vector3d& max_corner);

// Open flat sheet in the plane z = 0, centred at the origin, normals +z: nx * ny squares of two triangles.
// For tests and floors; not closed (validate() reports its boundary edges as open).
TriangleMesh make_flat_grid(double size_x, double size_y, int nx, int ny);

struct CylinderParams {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // [m] (3) midpoint of the axis
  Eigen::Vector3d axis = Eigen::Vector3d::UnitY();   // [-] (3) axis direction, normalised here; non-zero
  double radius = 1.5e-3;                            // [m] > 0
  double length = 40e-3;                             // [m] > 0
  int segments = 32;                                 // [-] >= 3, facets around the circumference
  int length_segments = 1;                           // [-] >= 1, rings along the axis
};
// Capped prism with a regular `segments`-gon section inscribed in the circle of `radius`.
TriangleMesh make_cylinder(const CylinderParams& params);

// Round-nosed three-point-bending probe (P/3PB-like): a plate of `thickness` along x and `width` along y whose
// lower end is a cylindrical arc of `nose_radius` (>= thickness/2; = thickness/2 is a fully rounded end).
struct BendingIndenterParams {
  double nose_radius = 1.5e-3;  // [m] >= thickness / 2
  double thickness = 3.0e-3;    // [m] > 0, along x
  double width = 40e-3;         // [m] > 0, along y
  double height = 20e-3;        // [m] along z from the nose tip to the top; above the arc
  int nose_segments = 16;       // [-] >= 2, facets across the nose arc
  int width_segments = 1;       // [-] >= 1, subdivisions along y
};
TriangleMesh make_bending_indenter(const BendingIndenterParams& params);

// The two cylindrical supports of the three-point-bending rig, as one mesh (two closed parts).
struct BendingSupportsParams {
  double span = 30e-3;     // [m] L3, distance between the support axes along x; > 2 * radius
  double radius = 1.5e-3;  // [m] > 0
  double length = 40e-3;   // [m] > 0, along y
  int segments = 32;       // [-] >= 3, facets around each cylinder
  int length_segments = 1;  // [-] >= 1
};
TriangleMesh make_bending_supports(const BendingSupportsParams& params);

// Razor shear blade (P/MORS-like): a plate of `thickness` (x) and `width` (y) whose lower end is a symmetric
// wedge of included angle `wedge_angle`, its apex rounded by an arc of `edge_radius` (tangent to both bevel
// faces) made of `edge_segments` facets. edge_radius = 0 gives a sharp edge (one apex line).
struct ShearBladeParams {
  double width = 30e-3;                                // [m] > 0, edge length along y
  double height = 15e-3;                               // [m] along z from the edge to the top; above the bevel
  double thickness = 0.3e-3;                           // [m] > 0, along x
  double wedge_angle = units::radians(20.0);  // [rad] in (0, pi), included angle of the bevel faces
  double edge_radius = 0.0;                            // [m] >= 0, below the point where the arc fills the wedge
  int edge_segments = 8;                               // [-] >= 1, facets across the edge arc (if edge_radius > 0)
  int width_segments = 1;                              // [-] >= 1, subdivisions along y
};
TriangleMesh make_shear_blade(const ShearBladeParams& params);

// Height [m] above the edge at which the bevel faces meet the blade's flat sides.
double shear_blade_bevel_height(const ShearBladeParams& params);

// The section in the (x, z) plane that make_shear_blade extrudes along y [m]: strictly convex and
// counter-clockwise (x right, z up), from the top-left corner (-thickness/2, height) down the left side, across
// the edge (lowest point at z = 0), up the right side to the top-right corner (thickness/2, height). The blade
// generators (geometry/blade_generators.h) lift it along sloped edges. Checks what make_shear_blade checks
// except width and width_segments; messages name make_shear_blade.
std::vector<Eigen::Vector2d> shear_blade_section(const ShearBladeParams& params);

// Flat support plate for the shear test: a box with its top face at z = 0.
struct SupportPlateParams {
  double length = 60e-3;    // [m] > 0, along x
  double width = 40e-3;     // [m] > 0, along y
  double thickness = 5e-3;  // [m] > 0, along z (below z = 0)
};
TriangleMesh make_support_plate(const SupportPlateParams& params);

}  // namespace stalklab::geometry
