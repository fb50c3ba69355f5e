// The three-point bending rig shared by the lab protocol, the benchmarks and the tests: two cylindrical supports
// below the stalk (axes along y) at x = x_mid -+ span/2 and a cylindrical probe above at x_mid, each placed so that
// the nearest particle just touches it. The stalk lies along x (dem/stalk_builder.h).
#pragma once

#include "dem/simulation.h"
#include "lab/loading.h"

namespace stalklab::lab {

struct ThreePointRigSpec {
  double span = 30e-3;            // L3 [m], support axis distance (paper: implied by Table 1)
  double support_radius = 2e-3;   // [m]
  double probe_radius = 2e-3;     // [m]
  double width = 8e-3;            // [m] length of the cylinders along y
  dem::MaterialIndex material = 1;
};

// Which geometry the rig is made of: triangle meshes (geometry/mesh_generators.h; the default) or analytic
// cylinders (dem/wall.h; the cross-check).
enum class RigGeometry { kMesh, kWalls };
const char* to_string(RigGeometry g);

struct ThreePointRig {
  RigGeometry geometry = RigGeometry::kMesh;
  int support_a = -1, support_b = -1, probe = -1;  // wall or mesh-body indices
  double x_mid = 0.0;             // [m]
  StrokeDriver driver;            // moves the probe and reads its reaction and work
};

// Facets around each mesh cylinder and across the probe's nose: the polygon departs from the circle by
// r (1 - cos(pi / n)), 0.04 um for r = 2 mm, well below the particle overlaps at the supports (~1 um).
inline constexpr int kRigMeshSegments = 512;

// Walls: the probe's speed follows `profile` (set at each step's mid-point). Mesh: the probe's pose follows it.
ThreePointRig make_three_point_rig(dem::Simulation& sim, const ThreePointRigSpec& spec, const LoadProfile& profile,
                                   RigGeometry geometry = RigGeometry::kMesh);
// The same, placed against the particles of `start`, the state the stroke starts from, and moving from its time:
// a run restarted from a checkpoint (sim.state()) rebuilds the rig of the stroke's start (lab/checkpoint.h).
ThreePointRig make_three_point_rig(dem::Simulation& sim, const ThreePointRigSpec& spec, const LoadProfile& profile,
                                   RigGeometry geometry, const dem::State& start);

}  // namespace stalklab::lab
