// Design and scenario files: a cutter (and gripper) design in the picking pose of lab/picking.h, in TOML.
// The bundled designs are examples/designs/*.toml; `stalklab compare` runs them, `stalklab pick FILE` one.
//
// World frame (lab/picking.h): the stalk along x from the fruit end (x = 0) to the vine end (x = L, held), centred
// on y = z = 0; gravity along -x. Units are in the key names (mm, ms, g, N), as in tool files.
//
//   [design]
//   name = "straight_push"                # default: the file's stem
//   description = "..."
//
//   [stalk]                               # optional: the default stalk (calibration/stalk.toml) when absent
//   file = "../../calibration/stalk.toml" #   a stalk parameter file (lab/stalk_params.h), relative to this file
//   torque_feedback = true                #   which of its bond sets
//   seed = 2                              #   and any key of the parameter file's [stalk] table:
//   particle_radius_mm = 0.2              #   diameter_mm length_mm particle_radius_mm packing seed
//                                         #   radius_spread solid_fraction taper ovality weibull_modulus
//                                         #   weibull_seed
//   fine_zone_centre_mm = 18              #   the file's cutting zone stays here instead of following the
//                                         #   tools' paths (lab/cutting_zone.h)
//
//   [scenario]                            # optional
//   gravity = 9.81                        #   [m/s^2] along -x
//   vine_hold_mm = 1.0                    #   held length at the vine end
//   max_time_ms = 30                      #   the run ends here at the latest
//   settle_ms = 1.5                       #   the fruit's weight is brought onto the stalk first (picking.h)
//   observe_after_severance_ms = 4        #   held or dropped is judged over this window
//   local_damping = 0.3                   #   Cundall alpha on the particles
//   dt_s = 0                              #   0 = automatic
//   curve_points = 400
//
//   [fruit]                               # optional: a 100 g kiwifruit when absent
//   enabled = true                        #   false: no fruit (the stalk end is free)
//   mass_g = 100
//   semi_axes_mm = [30, 24, 24]           #   ellipsoid, x along the stalk
//   attach_mm = 0.5                       #   stalk particles this close to the end are bonded to the fruit
//   attach_stiffness_N_per_m = 0          #   per particle; 0 = the bond's k_n pi R_B^2
//   substep_us = 10                       #   Bullet step
//   friction = 0.8                        #   fruit against the gripper pads (Bullet)
//   contact_stiffness_N_per_m = 2e4       #   skin and flesh under a pad (Bullet soft contact); 0 = rigid
//
//   [gripper]                             # optional: no gripper when absent
//   centre_mm = [8.8, 0, 0]               #   midway between the pad faces
//   closing_axis = [0, 1, 0]
//   pad_mm = [10, 3, 12]                  #   along the stalk, thickness (closing axis), height
//   opening_mm = 4.1                      #   gap between the pad faces at the start
//   close_speed_mm_per_s = 100
//   force_N = 5                           #   the grip force the fingers close to and hold
//   delay_ms = 0
//   release_ms = inf
//   grips_fruit = false                   #   the pads touch the fruit too (Bullet contact)
//   drive = "independent"                 #   independent: a force loop per finger; mirrored: one loop on the
//                                         #   mean force, the fingers move together (one actuator)
//   material = "rubber"                   #   a tool material preset (effectors/tool.h)
//   [gripper.stalk_contact]               #   pad–stalk interaction (default: restitution 0.3, friction 0.8,
//   restitution = 0.3                     #   rolling friction 0.05; handbook values for rubber on plant tissue)
//   static_friction = 0.8
//   rolling_friction = 0.05
//
//   [[tools]]                             # at least one moving tool: each a tool table (effectors/tool_toml.h),
//   name = "blade"                        # mesh paths relative to this file
//   ...
//
// Errors are DesignError "FILE:table.key: ..." (with the line where known) saying what would be valid; an
// unknown key is an error listing the valid ones.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "lab/picking.h"

namespace stalklab::lab {

class DesignError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct Design {
  PickingSpec spec;
  std::string stalk_source;   // where the stalk parameters came from (printed and in summary.json)
  bool stalk_verified = true; // the stalk file's calibration says verified = "yes" (or it is built in)
};

// Changes a sweep or a command line makes to a design (`stalklab pick --wedge-deg ...`). Each applies to every tool
// it can (a scissor pair's two blades alike) and is an error naming the option when it applies to none.
struct DesignOverrides {
  std::optional<double> wedge_angle;      // [rad] blade generators' included bevel angle
  std::optional<double> edge_radius;      // [m] blade generators' edge rounding
  std::optional<double> sliding_angle;    // [rad] inclined_blade's edge inclination
  std::optional<double> blade_speed;      // [m/s] peak speed of the lead cutter where it meets the stalk; every
                                          //     moving tool's motion is run faster or slower by the same factor
  std::optional<double> grip_force;       // [N] the gripper's force limit
  std::optional<double> particle_radius;  // [m] a coarser (or finer) stalk: lab::coarsened_stalk
  std::optional<std::uint64_t> seed;      // packing seed
  // The stalk's model extensions (dem::StalkSpec: taper, ovality, bond-strength scatter).
  std::optional<double> taper;            // [-]
  std::optional<double> ovality;          // [-]
  std::optional<double> weibull_modulus;  // [-] 0: no scatter
  std::optional<std::uint64_t> weibull_seed;
  bool empty() const {
    return !wedge_angle && !edge_radius && !sliding_angle && !blade_speed && !grip_force && !particle_radius && !seed &&
           !taper && !ovality && !weibull_modulus && !weibull_seed;
  }
};
void apply_overrides(Design& design, const DesignOverrides& overrides);

Design load_design_toml(const std::filesystem::path& path);
Design parse_design_toml(std::string_view text, const std::string& source_name, const std::filesystem::path& base_dir);

// The bundled designs: examples/designs/*.toml of the source tree, or $STALKLAB_DESIGNS (a folder), sorted by name.
std::filesystem::path bundled_designs_dir();
std::vector<std::filesystem::path> bundled_designs();

}  // namespace stalklab::lab
