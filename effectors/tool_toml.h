// Tool descriptions in TOML: the schema, and the entry point for a tool table embedded in a larger file
// (a scenario's [[tools]]). load_tool_toml / parse_tool_toml in tool.h read whole files.
//
// Units: SI unless the key says otherwise. Every quantity key has an SI spelling and unit-carrying ones,
// converted once here: lengths `x` [m] or `x_mm`; speeds `speed` [m/s] or `speed_mm_per_s`; accelerations
// `acceleration` [m/s^2] or `acceleration_mm_per_s2`; angles `angle` [rad] or `angle_deg`; angular speeds
// `angular_speed` [rad/s] or `angular_speed_deg_per_s`; angular accelerations [rad/s^2] or `_deg_per_s2`;
// moduli `youngs_modulus` [Pa], `_MPa` or `_GPa`; times [s]. Give one spelling per key. Vectors are arrays of
// three numbers. `inf` is a valid TOML float (an infinite acceleration = a step start).
//
// Schema (every key optional unless marked required):
//
//   name = "blade"                      # default: the file's stem
//   reference_point_mm = [0, 0, 0]      # tool frame: torque reference (scissor pivot, finger hinge)
//
//   [mesh]                              # required; either a file ...
//   file = "../../meshes/x.stl"         #   required for a file; relative to this TOML file's folder
//   units = "m"                         #   m | cm | mm | um | in: the file's length unit
//   scale = 1.0                         #   extra factor (> 0) on top of `units`
//   axes = ["+x", "+y", "+z"]           #   the file axes that become StalkLab x, y and z (each once, signed)
//   # ... or a generator and its parameters (geometry/mesh_generators.h, geometry/blade_generators.h; lengths
//   # with _mm, angles with _deg; each generator's defaults where a key is left out):
//   generator = "shear_blade"           #   shear_blade | bending_indenter | bending_supports | support_plate |
//                                       #   slotted_support | cylinder | box | straight_blade | inclined_blade |
//                                       #   vnotch_blade | serrated_blade | scissor_blade | anvil
//   width_mm = 20                       #   e.g. shear_blade: width height thickness wedge_angle edge_radius
//                                       #   edge_segments width_segments
//   # the cutter blades take shear_blade's keys (height = the top face's z) and:
//   #   straight_blade  (nothing more)
//   #   inclined_blade  sliding_angle_deg (0 to 75; the edge rises along +y from z = 0 at y = -width/2)
//   #   vnotch_blade    notch_angle_deg (0 to 180, exclusive; the apex at y = 0, z = 0)
//   #   serrated_blade  serration_pitch_mm (tip to tip, <= width), serration_depth_mm (tips at z = 0, y = k pitch)
//   #   scissor_blade   which = "lower" | "upper" (required), gap_mm, opening_angle_deg, pivot_offset_mm: one
//   #                   open blade of a bypass pair; pivot at (0, -width/2 - pivot_offset, 0), axis x; the upper
//   #                   closes turning opening_angle/2 about -x, the lower about +x (single bevel: wedge <= 90)
//   #   anvil           length_mm (x), width_mm (y), thickness_mm (z), top_z_mm (the top face's z; any sign)
//
//   material = "steel"                  # a preset (steel | aluminium | rubber | pla), or a table:
//   [material]
//   preset = "steel"                    #   start from a preset; without one, density, youngs_modulus and
//   name = "hardened_steel"             #   poisson_ratio are required
//   density = 7850                      #   [kg/m^3]
//   youngs_modulus_GPa = 206
//   poisson_ratio = 0.3
//   [material.stalk_contact]            #   tool–stalk interaction
//   restitution = 0.365
//   static_friction = 0.268
//   rolling_friction = 0.08
//   rolling_model = "edem_standard"     #   edem_standard | type_a
//
//   [tool_from_mesh]                    # where the mesh sits in the tool frame
//   translation_mm = [0, 0, 0]
//   axis = [0, 0, 1]                    # rotation axis (required with angle)
//   angle_deg = 0
//
//   [world_from_tool]                   # the tool frame in the world at t = 0 (same keys)
//
//   [motion]                            # default: fixed
//   type = "linear"                     # required: fixed | linear | rotation | keyframes | sequence
//   duration = 1.5                      # [s] any type: cut off (or hold) after this time; required for a
//                                       #   sequence segment that would never end by itself
//   travel_direction = [0, 0, -1]       # top-level motion only: the direction tool travel is reported along
//   # linear:    direction = [0, 0, -1], frame = "world" | "tool", speed_mm_per_s (required),
//   #            acceleration_mm_per_s2, deceleration_mm_per_s2 (default: the acceleration), distance_mm, delay
//   # rotation:  pivot_mm (required), axis (required), frame, angular_speed_deg_per_s (required),
//   #            angular_acceleration_deg_per_s2, angular_deceleration_deg_per_s2, angle_deg (limit), delay
//   # keyframes: axis, frame, [[motion.keys]] with time (required), offset_mm, angle_deg
//   # sequence:  [[motion.segments]], each a motion table as above
//   # `frame = "tool"`: directions, pivots, axes and offsets in the tool's axes at that motion's start.
#pragma once

#include <filesystem>
#include <string>

#include <toml++/toml.h>

#include "effectors/tool.h"

namespace stalklab::effectors {

// Parses one tool table. Messages read "SOURCE:KEY_PREFIX.key: ..." (key_prefix e.g. "tools[2]"; empty for a
// whole file). Relative mesh paths resolve against `base_dir`. Throws ToolError.
ToolSpec parse_tool_table(const toml::table& table, const std::string& source_name,
                          const std::filesystem::path& base_dir, const std::string& key_prefix = "");

}  // namespace stalklab::effectors
