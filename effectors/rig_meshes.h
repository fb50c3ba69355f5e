// The test-rig meshes of the source paper's two texture-analyser tests, generated from their parameters:
//   three-point bending (P/3PB): a round-nosed indenter and its two cylindrical supports;
//   shear (P/MORS): a razor shear blade and the slotted plate the stalk rests on;
// and the bundled cutter designs (geometry/blade_generators.h), named "blades/NAME" and written to
// meshes/blades/NAME.stl: straight, blunt, inclined, V-notch and serrated blades, a bypass scissor pair and an
// anvil for the straight blade.
// `stalklab mesh` (apps/cmd_mesh.cpp) writes them; meshes/ holds the committed STL files and a README with
// the command and parameters that made them.
//
// Axes (geometry/mesh_generators.h): x along the stalk, y along the blade edge / indenter nose / support axes,
// z up; tools move along -z. Each mesh's working feature sits at its origin: the indenter's nose line and the
// blade's edge on the y axis with the body above (z > 0); the bending supports' tops and the shear support's
// top face at z = 0 with the body below. Units: metres.
//
// The paper names the probes (P/3PB, P/MORS) but gives no dimensions; the defaults below are illustrative
// except the support span L3 = 30 mm (implied by its Table 1) and the 2 mm radii of the lab's bending rig
// (lab/three_point_rig.h).
#pragma once

#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include "geometry/blade_generators.h"
#include "geometry/mesh_generators.h"
#include "geometry/triangle_mesh.h"
#include "common/units.h"

namespace stalklab::effectors {

// Shear-test support: a plate with a through slot along y under the blade, so the blade can pass the stalk's
// full section (the paper's 6 mm stroke is longer than the 3.68 mm stalk). Two boxes, top faces at z = 0.
struct SlottedSupportParams {
  double length = 40e-3;     // [m] > slot_width, overall along x (both blocks and the slot)
  double width = 20e-3;      // [m] > 0, along y
  double thickness = 5e-3;   // [m] > 0, along z below z = 0
  double slot_width = 1e-3;  // [m] > 0, along x, centred on x = 0
};
// Closed (two closed parts), outward normals. Throws geometry::MeshError naming the parameter.
geometry::TriangleMesh make_slotted_support(const SlottedSupportParams& params);

// Facet length [m] along y that the rig meshes keep below by subdividing their width (long thin triangles give
// the BVH loose boxes).
inline constexpr double kRigFacetLength = 1e-3;

// The bundled cutter designs (meshes/blades/), sized for the paper's 3.68 mm kiwifruit stalk: a 10 mm edge
// (the stalk with margin), 0.5 mm thick, 30 deg wedge; the file names describe these defaults. Illustrative
// designs, not measured tools.
struct CutterBladeParams {
  double width = 10e-3;                                            // [m] > 0, edge length along y
  double height = 15e-3;                                           // [m] top face above the edge's lowest point
  double thickness = 0.5e-3;                                       // [m] > 0, along x
  double wedge_angle = units::radians(30.0);            // [rad] included bevel angle (the scissors':
                                                                   //     single bevel, inner face to bevel)
  double blunt_edge_radius = 0.1e-3;                               // [m] straight_blunt_r0.1mm's edge radius
  int edge_segments = 8;                                           // [-] >= 1, facets across the rounded edge
  double sliding_angle = units::radians(30.0);          // [rad] inclined_30deg, in [0, 75 deg]
  double notch_angle = units::radians(60.0);            // [rad] vnotch_60deg, in (0, pi)
  double serration_pitch = 1e-3;                                   // [m] serrated_1mm, tip to tip
  double serration_depth = 0.5e-3;                                 // [m] serrated_1mm, gullet above the tips
  double scissor_gap = 0.05e-3;                                    // [m] >= 0, between the scissor inner faces
  double scissor_opening_angle = units::radians(60.0);  // [rad] the pair as written (open); pivot at
                                                                   //     the edges' end (0, -width/2, 0)
  geometry::AnvilParams anvil{20e-3, 16e-3, 5e-3, -4e-3};          // under straight_30deg: top 4 mm below the
                                                                   //     edge (the 3.68 mm stalk fits)
};

// Everything `stalklab mesh` takes. The defaults are the committed meshes' parameters (meshes/README.md).
// Segment counts along y follow from the widths and kRigFacetLength.
struct RigMeshParams {
  // Three-point bending indenter (P/3PB-like): fully rounded nose of radius nose_radius when
  // thickness = 2 * nose_radius.
  double indenter_radius = 2e-3;      // [m] > 0, nose radius
  double indenter_thickness = 4e-3;   // [m] in (0, 2 * indenter_radius], along x
  double indenter_width = 8e-3;       // [m] > 0, along y
  double indenter_height = 10e-3;     // [m] along z, above the nose arc
  int indenter_segments = 24;         // [-] >= 2, facets across the nose arc
  // Bending supports: two cylinders along y.
  double span = 30e-3;                // [m] L3, distance between the support axes; > 2 * support_radius
  double support_radius = 2e-3;       // [m] > 0
  double support_length = 8e-3;       // [m] > 0, along y
  int support_segments = 48;          // [-] >= 3, facets around each cylinder
  // Razor shear blade (P/MORS-like).
  double blade_width = 20e-3;         // [m] > 0, edge length along y
  double blade_height = 15e-3;        // [m] along z, above the bevel
  double blade_thickness = 0.3e-3;    // [m] > 0, along x
  double wedge_angle = units::radians(20.0);  // [rad] in (0, pi), included bevel angle
  double edge_radius = 0.01e-3;       // [m] >= 0, edge rounding (0 = sharp)
  int edge_segments = 8;              // [-] >= 1, facets across the edge arc
  // Shear support.
  SlottedSupportParams shear_support;
  // The bundled cutter blades (no command-line options: the defaults are the committed files).
  CutterBladeParams blades;
};

// The generator parameters one rig mesh is made from.
geometry::BendingIndenterParams indenter_params(const RigMeshParams& p);
geometry::BendingSupportsParams bending_supports_params(const RigMeshParams& p);
geometry::ShearBladeParams shear_blade_params(const RigMeshParams& p);

struct RigMesh {
  std::string name;           // "bend_indenter", ..., "blades/straight_30deg", ... (rig_mesh_names())
  std::string description;    // one line: what it is and its main dimensions
  geometry::TriangleMesh mesh;  // [m], rig axes (above)
  geometry::MeshReport report;  // validation counts (closed, wound, no degenerate triangles)
};

// The rig mesh names, in the order make_rig_meshes returns them: "bend_indenter", "bend_supports",
// "shear_blade_pmors", "shear_support", then the cutter blades "blades/straight_30deg",
// "blades/straight_blunt_r0.1mm", "blades/inclined_30deg", "blades/vnotch_60deg", "blades/serrated_1mm",
// "blades/scissor_lower", "blades/scissor_upper", "blades/anvil". A name is the file's path under the output
// folder, less ".stl".
std::vector<std::string> rig_mesh_names();

// Generates and validates the meshes named in `only` (all when empty). Throws geometry::MeshError naming the
// parameter for invalid parameters, std::invalid_argument for an unknown name (listing the valid ones).
std::vector<RigMesh> make_rig_meshes(const RigMeshParams& params, const std::vector<std::string>& only = {});

enum class StlFormat { kBinary, kAscii };

// Writes each mesh to `directory`/NAME.stl (the folder must exist; subfolders a NAME has, e.g. blades/, are
// created). Returns the paths written.
// Throws geometry::MeshError naming the path when a file cannot be written.
std::vector<std::filesystem::path> write_rig_meshes(const std::vector<RigMesh>& meshes,
                                                    const std::filesystem::path& directory,
                                                    StlFormat format = StlFormat::kBinary);

// The `stalklab mesh` options that reproduce `params` (lengths in mm, angles in degrees), for provenance.
std::string rig_mesh_command_options(const RigMeshParams& params);

}  // namespace stalklab::effectors
