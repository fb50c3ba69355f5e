// Parametric cutter blades for the picking robot's cutters, in metres: a straight push blade, an inclined blade
// for a sliding cut, a V-notch blade, a serrated blade, a bypass scissor pair and a blade with its anvil.
//
// Tool frame (the convention of geometry/mesh_generators.h):
//   x : along the stalk; the blade's thickness, centred on x = 0;
//   y : along the cutting edge, centred on y = 0 (the edge spans y in [-width/2, width/2]);
//   z : up; tools move along -z. The edge's lowest point is at z = 0, the body above it, and the flat top face
//       at z = height.
// Profiled blades (straight, inclined, V-notch, serrated): the section in every x-z plane (the plane of motion)
// is the straight blade's (make_shear_blade: a plate of `thickness` with a symmetric bevel of included
// `wedge_angle`, its apex rounded by `edge_radius`) lifted by the edge's height e(y) (blade_edge_z), with the
// flat sides running up to the top. Measured square to a sloped edge the bevel is sharper than wedge_angle.
// Volume = width * A(height) - thickness * (integral of e(y) over the width), A(h) being the straight blade's
// section area at height h.
//
// Every mesh is closed, consistently wound with outward normals, welded, and has no degenerate triangles.
// Invalid parameters throw MeshError naming the generator, the parameter and the valid range.
//
// Default dimensions: a cutter for the 3.68 mm kiwifruit stalk (10 mm edge, 0.5 mm thick, 30 deg wedge);
// illustrative, not from a drawing.
#pragma once

#include <cstdint>
#include <numbers>

#include <Eigen/Core>

#include "geometry/mesh_generators.h"
#include "geometry/triangle_mesh.h"
#include "common/units.h"

namespace stalklab::geometry {

// Shared by every blade here.
struct BladeProfileParams {
  double width = 10e-3;                                // [m] > 0, the edge's extent along y
  double height = 15e-3;                               // [m] z of the flat top face (the edge's lowest point is
                                                       //     z = 0); > the edge's rise + the bevel height
  double thickness = 0.5e-3;                           // [m] > 0, along x
  double wedge_angle = units::radians(30.0);  // [rad] included angle of the bevel: in (0, pi) for the
                                                       //     symmetric bevel, (0, pi/2] for a scissor's single one
  double edge_radius = 0.0;                            // [m] >= 0, rounding of the edge (0 = sharp), tangent to
                                                       //     the bevel faces; below the size that leaves no bevel
  int edge_segments = 8;                               // [-] >= 1, facets across the edge arc (if edge_radius > 0)
  int width_segments = 1;                              // [-] >= 1, uniform slices along y (the edge's kinks add
                                                       //     their own)
};

// Height [m] of the bevel above the edge: where the bevel faces meet the flat sides (symmetric bevel).
double blade_bevel_height(const BladeProfileParams& params);

// Straight push blade: the edge on the y axis. The same mesh as make_shear_blade with these parameters.
TriangleMesh make_straight_blade(const BladeProfileParams& params);

// Inclined blade for a sliding (slicing) cut: the edge rises along +y at `sliding_angle` to the y axis in the
// y-z plane, e(y) = (y + width/2) tan(sliding_angle); its lowest point is the end at y = -width/2. Pushed along
// -z, each point of the edge meets the stalk while the edge slides across it along its own direction.
struct InclinedBladeParams : BladeProfileParams {
  double sliding_angle = units::radians(30.0);  // [rad] in [0, 75 deg]; 0 is the straight blade
};
TriangleMesh make_inclined_blade(const InclinedBladeParams& params);

// V-notch blade: the edge is a V of included `notch_angle` with its apex at y = 0, z = 0, rising
// symmetrically to both ends, e(y) = |y| / tan(notch_angle / 2); the stalk is caught in the V.
struct VNotchBladeParams : BladeProfileParams {
  double notch_angle = units::radians(60.0);  // [rad] in (0, pi)
};
TriangleMesh make_vnotch_blade(const VNotchBladeParams& params);

// Serrated blade: a straight edge cut into triangular teeth along y, their tips at z = 0 on y = k pitch (one at
// y = 0), the gullets between them at z = serration_depth; e(y) is that triangle wave, cut off at the ends.
struct SerratedBladeParams : BladeProfileParams {
  double serration_pitch = 1e-3;    // [m] in (0, width], tip to tip along y
  double serration_depth = 0.5e-3;  // [m] > 0, gullet height above the tips
};
TriangleMesh make_serrated_blade(const SerratedBladeParams& params);

// The edge's height e(y) [m] above z = 0 at y (the lowest line of the section there).
double blade_edge_z(const InclinedBladeParams& params, double y);
double blade_edge_z(const VNotchBladeParams& params, double y);
double blade_edge_z(const SerratedBladeParams& params, double y);

// Bypass scissors: two single-bevel blades side by side in x, their flat inner faces facing each other across
// `gap`: the lower blade in x in [-gap/2 - thickness, -gap/2], its edge up (body below z = 0), the upper in
// x in [gap/2, gap/2 + thickness], its edge down (body above z = 0). `wedge_angle` is the angle between the
// inner face and the bevel, and the edge (lowest point) sits on the inner face when sharp.
// Closed, the two edges lie along y in [-width/2, width/2] on z = 0; the pivot is on that line at
// y = -width/2 - pivot_offset (scissor_pivot), axis along x. The meshes come open by `opening_angle`: the upper
// blade turned by +opening_angle/2 about +x through the pivot (its far end up), the lower by -opening_angle/2.
// A turn of the upper blade by opening_angle/2 about -x through the pivot (the lower's about +x) closes them.
struct ScissorParams : BladeProfileParams {
  double gap = 0.05e-3;                                  // [m] >= 0, between the inner faces (along x)
  double opening_angle = units::radians(60.0);  // [rad] in [0, pi/2], between the two edges
  double pivot_offset = 0.0;                             // [m] >= 0, from the edge's end (y = -width/2) to the
                                                         //     pivot, along -y
};

enum class ScissorSide : std::uint8_t {
  kLower,  // x < 0, edge up
  kUpper,  // x > 0, edge down
};

// One blade of the pair, open (above).
TriangleMesh make_scissor_blade(const ScissorParams& params, ScissorSide side);
// [m] (3) the pivot: (0, -width/2 - pivot_offset, 0).
Eigen::Vector3d scissor_pivot(const ScissorParams& params);

struct ScissorBlades {
  TriangleMesh lower;                             // [m] open
  TriangleMesh upper;                             // [m] open
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();  // [m] (3) on the closing axis (along x)
};
ScissorBlades make_scissor_blades(const ScissorParams& params);

// Anvil block: a box centred on x = 0 and y = 0 with its top face at z = top_z and the body below.
struct AnvilParams {
  double length = 20e-3;    // [m] > 0, along x (along the stalk)
  double width = 16e-3;     // [m] > 0, along y
  double thickness = 5e-3;  // [m] > 0, along z below the top face
  double top_z = 0.0;       // [m] finite, height of the top face
};
TriangleMesh make_anvil(const AnvilParams& params);

// Blade against anvil: a straight blade (edge on the y axis) and an anvil under it that covers the edge.
struct BladeAnvilParams {
  BladeProfileParams blade;
  // top_z < 0 (below the edge: the stalk lies on it), width >= blade.width, length >= blade.thickness.
  AnvilParams anvil{20e-3, 16e-3, 5e-3, -4e-3};
};
struct BladeAndAnvil {
  TriangleMesh blade;  // [m]
  TriangleMesh anvil;  // [m]
};
BladeAndAnvil make_blade_and_anvil(const BladeAnvilParams& params);

}  // namespace stalklab::geometry
