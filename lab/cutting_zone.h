// Where the tools cut: the fine zone placed along the moving tools' swept path through the stalk.
//
// A calibrated stalk carries its fine zone as a cutting zone (dem::StalkSpec::fine_zone_cutting_only): its particle
// radius and grading are calibrated on the blade shear protocol (lab/shear_test.h), whose blade crosses the stalk
// at mid-length. In a picking run the cutters cross it elsewhere, obliquely or along paths, so the zone is placed
// from the tools' meshes and kinematics: every moving tool's triangles are clipped to the stalk's bounding box
// (|y|, |z| <= the stalk's half-width plus a contact margin) at poses sampled over the run, and the zone spans the
// union of their extents along the stalk axis x, widened on each side by the margin the calibration's zone leaves
// around the protocol's blade: width = extent + (calibrated width - protocol blade thickness). The protocol's own
// blade, moved across the stalk, therefore gets the calibrated zone exactly. A zone with a given centre
// (fine_centre >= 0: the stalk file or the design says where) is left as it is.
#pragma once

#include <string>
#include <vector>

#include "dem/stalk_builder.h"
#include "effectors/tool.h"

namespace stalklab::lab {

// The extent along x of what a tool's mesh sweeps through the box |y| <= h, |z| <= h, 0 <= x <= length.
struct SweptExtent {
  bool touches = false;  // some triangle enters the box at some sampled pose
  double x_min = 0.0, x_max = 0.0;  // [m] valid when touches
  int poses = 0;         // poses sampled
};

// Poses at t = k t_end / (n - 1), n chosen so that no tool point within the tool's reach moves more than
// `step` [m] between two (from effectors::max_point_speed), at least 2 and at most 20 000. A fixed tool: one pose.
// Each triangle is clipped to the box exactly (Sutherland–Hodgman against its four side planes and x's range),
// so a large face crossing the stalk counts only where it is inside; allocation-free per triangle.
SweptExtent swept_extent(const effectors::Tool& tool, double half_width, double length, double t_end,
                         double step = 0.05e-3);

// The blade thickness of the shear protocol on which the zone's width is calibrated [m] (lab::ShearSpec's).
double protocol_blade_thickness();

struct ZonePlacement {
  bool placed = false;       // the zone was placed from the tools (false: none, given, or no moving tool touches)
  double x_min = 0.0, x_max = 0.0;  // [m] the tools' swept extent
  double centre = 0.0, width = 0.0;  // [m] the zone placed
  std::string note;          // what was done and why, for the run's log and summary
};

// The stalk with its cutting zone placed along the moving tools' paths over [0, t_end] (see the file comment).
// Leaves the stalk as it is (placement.placed false, note saying why) when it has no fine zone, a zone for every
// protocol, a zone with a given centre, or no moving tool that touches it. The placed zone is clipped to the stalk
// with its transitions (width + 2 transition <= length).
dem::StalkSpec place_cutting_zone(const dem::StalkSpec& stalk, const std::vector<effectors::Tool>& tools,
                                  double t_end, ZonePlacement& placement);

}  // namespace stalklab::lab
