// The picking pose: a cutter design against the calibrated stalk as a robot meets it in the orchard.
//
// World frame: the stalk along x (dem::build_stalk: x in [0, L], centred on y = z = 0) hangs from the vine,
// gravity along -x. The vine end (x > L - vine_hold_length) is held fixed; the fruit end (x = 0) carries the
// kiwifruit, an ellipsoid rigid body integrated by Bullet (effectors/fruit.h) whose surface touches the stalk
// end and which is bonded to the particles within fruit_attach_length of it. A two-finger gripper
// (effectors/gripper.h) clamps the stalk near the fruit under a force limit (optionally pressing on the fruit
// too), and the cutter tools (effectors/tool.h: blades, scissor blades, anvils; any mesh with any scripted
// motion) work between the gripper and the vine. The cut happens only through contact forces breaking bonds;
// nothing in the scenario breaks a bond or moves a particle by decree.
//
// The fruit's weight is brought onto the stalk quasi-statically before the fruit body is placed (settle_time).
// A run ends `observe_after_severance` after the stalk is severed (lab/severance.h), or at max_time. After
// severance the fruit is held when, in the second half of that window, the force supporting it (the stalk's pull
// and any gripper pad's push, along +x) reaches half its weight. A fruit in free fall gets none (its loose piece
// of stalk falls with it). A held one oscillates about m g once the cut releases the stalk's stored tension, and
// comes back above half its weight within each period, whatever the phase the cut met. The window's first half
// is left out, because there the released tension can still pull a falling fruit. So the window should span at
// least half a period of that oscillation: a few ms for a gripped stalk segment. The mean support over the
// window is reported beside it.
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "dem/simulation.h"
#include "dem/stalk_builder.h"
#include "effectors/fruit.h"
#include "effectors/gripper.h"
#include "effectors/tool.h"
#include "lab/checkpoint.h"
#include "lab/cutting_zone.h"
#include "lab/loading.h"
#include "lab/severance.h"
#include "lab/stalk_params.h"

namespace stalklab::lab {

struct PickingSpec {
  std::string name = "picking";
  std::string description;
  std::string source;                       // the design file, for messages and the summary; empty: built in
  dem::StalkSpec stalk = default_stalk();   // the default stalk (lab/stalk_params.h) unless the design changes it
  bool bond_torque_feedback = true;
  double gravity = 9.81;                    // [m/s^2] along -x, on particles and fruit
  double vine_hold_length = 1.0e-3;         // [m] particles this close to the vine end are held fixed
  bool with_fruit = true;
  effectors::FruitSpec fruit = default_fruit();  // mass, semi-axes, substep, friction; placed by the scenario
  static effectors::FruitSpec default_fruit() {
    effectors::FruitSpec f;
    f.contact_stiffness = 2e4;  // [N/m] a firm kiwifruit against a gripper pad (effectors/fruit.h)
    return f;
  }
  double fruit_attach_length = 0.5e-3;      // [m] particles this close to the fruit end are bonded to the fruit
  // [s] The fruit hangs at rest when the run starts its clock's business: over this first part of the run its
  // weight is brought onto the end particles as a load ramped up over two thirds of it (the stalk stretches
  // quasi-statically, the local damping takes out what rings), then the fruit body is placed there, at rest, on
  // anchors at the stretched particles, and carries its weight by gravity from then on. Without it a fruit
  // dropped onto an unstretched stalk bobs with the period of the fruit on the stalk (several ms), which the cut
  // would then meet at a random phase. Tools and gripper run from t = 0 as their own timings say; cutters should
  // start after it. 0: the fruit is placed at t = 0 on the unstretched stalk.
  double settle_time = 1.5e-3;
  std::optional<effectors::GripperSpec> gripper;  // centre, size, force limit, timings (world frame)
  bool gripper_grips_fruit = false;         // the pads also touch the fruit (Bullet contact)
  std::vector<effectors::ToolSpec> tools;   // cutters (moving) and anvils (fixed), world frame above
  double max_time = 30e-3;                  // [s] the run ends here at the latest
  double observe_after_severance = 4e-3;    // [s] held or dropped is judged over this window
  double local_damping = 0.3;               // Cundall alpha on the particles (as the shear protocol)
  double dt = 0.0;                          // [s], 0 = automatic
  int curve_points = 400;                   // samples of the time series over max_time
  SeveranceSpec severance;
  void validate() const;                    // throws std::invalid_argument naming the key and what is valid
  // Every setting by name (a checkpoint's settings, lab/checkpoint.h): the stalk, the scenario, the fruit, the
  // gripper and each tool (its material, frames, motion kind and start, and fingerprints of its built mesh and of
  // its motion sampled over max_time, so that an edited mesh file or motion is named by tool). Builds the tools.
  nlohmann::json settings_json() const;
};

struct PickingSample {
  double time = 0.0;            // [s]
  double travel = 0.0;          // [m] of the lead cutter (tools[lead_tool]) along its travel direction / path
  double cut_force = 0.0;       // [N] largest |reaction| over the moving tools
  double torque = 0.0;          // [N m] largest |torque| about the reference point over the rotary tools
  double work = 0.0;            // [J] work of the moving tools on the particles so far
  double grip_force = 0.0;      // [N]
  double fruit_force = 0.0;     // [N] |force| of the stalk on the fruit
  double vine_force = 0.0;      // [N] |force| the vine holder carries
  double fruit_drop = 0.0;      // [m] fruit displacement along gravity since t = 0
  double fruit_support = 0.0;   // [N] force holding the fruit up (+x): stalk pull and gripper pads
  double slip = 0.0;            // [m] axial displacement of the gripped section since the grip holds
  int broken = 0;
  int pieces = 1;
};

struct PickingToolResult {
  std::string name;
  bool moving = false;
  bool rotary = false;
  double peak_force = 0.0;      // [N] |reaction| of the particles on it
  double peak_torque = 0.0;     // [N m] about its reference point
  double work = 0.0;            // [J] on the particles
};

struct PickingResult {
  std::vector<PickingSample> curve;
  std::vector<PickingToolResult> tools;
  int lead_tool = -1;                    // the first moving tool: its travel is the run's travel
  // The cut is the run up to severance (all of it when the stalk is not severed): what it took to cut. After
  // severance the tools only push the pieces (or crush debris on an anvil); that is reported apart.
  double peak_force = 0.0;               // [N] largest |reaction| on a moving tool during the cut
  double travel_at_peak = 0.0;           // [m]
  double energy = 0.0;                   // [J] integral of the moving tools' power on the particles up to severance
  double tool_work_total = 0.0;          // [J] the same over the whole run
  double peak_force_after_severance = 0.0;  // [N]
  bool severed = false;
  double time_at_severance = -1.0, travel_at_severance = -1.0;
  double crush_zone_width = 0.0;         // [m] 5–95 % spread along the stalk axis of the breaks at the cut
                                         //     (within two stalk diameters of the median break)
  double cut_position = 0.0;             // [m] x of the median break
  int broken_away_from_cut = 0;          // breaks further away (bending over a clamp or the gripper's edge)
  std::map<std::string, int> broken_by_mode;
  int broken_bonds = 0;
  std::vector<dem::BreakEvent> breaks;
  double peak_torque = -1.0;             // [N m] over rotary tools; < 0: none
  double peak_fruit_force = 0.0;         // [N]
  double peak_vine_force = 0.0;          // [N]
  double fruit_weight = 0.0;             // [N] for reference: the static load on both ends
  double grip_force_set = 0.0;           // [N] 0 without a gripper
  double grip_force_mean = 0.0;          // [N] over the hold phase
  double grip_hold_time = -1.0;          // [s] when the set force was first reached; < 0: never
  double slip_max = 0.0;                 // [m] largest |slip| after the grip holds
  std::optional<bool> fruit_held;        // after severance; empty: no fruit or not severed
  double fruit_support_mean = 0.0;       // [N] mean support over the window after severance
  double fruit_support_late_max = 0.0;   // [N] largest support in the window's second half (the criterion)
  double fruit_fall = 0.0;               // [m] fall over that window (g T^2 / 2 in free fall)
  double observed_after_severance = 0.0; // [s] the window actually run
  int particles = 0, bonds = 0, attached = 0, vine_fixed = 0;
  std::int64_t steps = 0, neighbor_rebuilds = 0;
  double dt = 0.0, wall_s = 0.0, end_time = 0.0;
  int threads = 1;
  dem::StalkStats stalk;
  std::uint64_t state_hash = 0;          // Simulation::state_hash at the run's end
  // Where the stalk's cutting zone went (lab/cutting_zone.h): placed along the moving tools' paths, or why not.
  // The summary's stalk shows the zone as placed, with this beside it as `cutting_zone`.
  ZonePlacement zone;
  std::int64_t resumed_from_step = -1;   // the step of the checkpoint the run continued from; -1: none
  nlohmann::json summary(const PickingSpec& spec) const;   // summary.json: named keys with units
  std::string series_csv() const;                           // the time series, one row per sample
};

// What an observer gets after every step, beside the simulation (frames draw the fruit from it).
struct PickingStepInfo {
  double time = 0.0;                    // [s]
  double travel = 0.0;                  // [m] of the lead cutter
  bool has_fruit = false;
  Eigen::Vector3d fruit_centre = Eigen::Vector3d::Zero();  // [m]
  Eigen::Vector3d fruit_semi_axes = Eigen::Vector3d::Zero();
};

struct PickingObserver {
  std::function<void(double fraction, const PickingResult&)> progress;  // about 100 times
  std::function<void(const dem::Simulation&, const PickingStepInfo&, bool last)> step;  // after every step
};

// With `checkpoints` (lab/checkpoint.h): writes checkpoints as its policy says (after a step, never after the
// last), or continues the run of a checkpoint (refused, CheckpointError, when its settings or stalk differ from
// `spec`). A checkpoint holds the engine's State, the gripper's controller, the fruit with Bullet's state between
// steps (effectors/fruit.h: FruitBody::checkpoint), the curve and running figures so far and the step count, so
// a continued run's result equals the uninterrupted run's (state hash, curve, breaks, summary) but for wall_s,
// threads and resumed_from_step, on any thread count (tests/lab/test_checkpoint.cpp). Writing checkpoints does
// not change the run. The observer sees only the steps the run takes (a resumed run's `step` starts after the
// checkpoint).
// The run's stalk has its cutting zone placed along the moving tools' paths first (place_cutting_zone over
// [0, max_time]; PickingResult::zone).
PickingResult run_picking(const PickingSpec& spec, const PickingObserver& observer = {},
                          const RunCheckpoints& checkpoints = {});

// The spec with its stalk's cutting zone placed as run_picking places it (builds the tools once for that).
PickingSpec with_cutting_zone_placed(const PickingSpec& spec, ZonePlacement& placement);

// The lead cutter (the first moving tool) and its travel at time t [m]: along its first linear direction
// (Kinematics::travel), else the path of its material point that starts on the stalk axis at the tool origin's x
// (a scissor blade's edge where it meets the stalk).
int lead_tool(const PickingSpec& spec);
double lead_travel(const PickingSpec& spec, double t);

// A coarser stalk for previews (`stalklab compare --quick`): particle radius r, the bond radius scaled with it and
// the bond stiffnesses by r0 / r. For a bonded packing of the same shape, the continuum modulus goes as
// k_n R_B^2 / r and the strength as sigma_max R_B^2 / r^2 (forces per bond over bonds per area), so both stay
// as they were to first order; the packing's discreteness does not, and the report says it is a preview.
dem::StalkSpec coarsened_stalk(const dem::StalkSpec& stalk, double particle_radius);

// The picking scenario's frame for the default stalk: where the gripper and cutters of the bundled designs sit.
struct PickingLayout {
  double length = 0.0;          // [m] stalk length
  double radius = 0.0;          // [m] stalk radius
  double grip_x = 0.0;          // [m] gripper centre along the stalk
  double cut_x = 0.0;           // [m] cut position
};
PickingLayout picking_layout(const dem::StalkSpec& stalk);

}  // namespace stalklab::lab
