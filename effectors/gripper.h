// A two-finger parallel gripper with force-limited closing: two rigid box pads (dem::MeshBody) that close on the
// stalk until the grip force reaches a set point, then hold it there, and open again at a release time.
//
// Frames. The gripper frame has its origin at `centre` (midway between the pad faces, on the stalk axis) and
//   y = closing_axis (unit);
//   x = stalk_axis made orthogonal to y (the pads' length runs along it);
//   z = x cross y (the pads' height).
// Finger 0 sits on the -y side and closes along +y; finger 1 is its mirror image on the +y side, closing along -y.
// Each pad is a box of pad_size = (length along x, thickness along y, height along z), centred in x and z on the
// gripper origin, its inner face at distance gap/2 from it. The pad mesh is made in its own frame, centred on the
// origin (mesh frame = box centre); world_from_mesh of finger k is a pure translation of the gripper rotation.
//
// Controller: an admittance (force) loop per finger, in the spirit of Hogan 1985 ("Impedance control", J. Dyn.
// Sys. Meas. Control 107) reduced to its first-order form. Let s_k >= 0 be finger k's travel from its open
// position along its closing direction d_k, F_k its measured reaction (the force of the particles and of the
// optional extra body ON the finger, component along -d_k, i.e. how hard the object pushes the finger back) and
// F_k^f that force through a first-order low-pass of time constant filter_time (exact discretisation,
// F^f += (1 - exp(-dt / filter_time)) (F - F^f)). While closing (delay <= t < release_time):
//     ds_k/dt = v_k = clamp(gain * (F_set - F_k^f), -close_speed, +close_speed).
// Before contact F^f = 0, so the finger closes at close_speed (provided gain * F_set >= close_speed, true for the
// automatic gain). In contact the position integrates the force error: a stationary finger (mean v = 0) has a
// mean force error of zero, so at steady state the grip force equals the set point exactly (integral action,
// no stiffness or friction model needed). With a contact of stiffness K [N/m] (F = K (s - s_contact)) the
// unsaturated loop is dF/dt = -gain K (F - F_set): a first-order approach with time constant 1/(gain K).
// Discretised with the engine step dt (the force read is that of the previous step) the error is multiplied by
// (1 - gain K dt) per step, so the loop is stable for gain K dt < 2 and monotone for gain K dt < 1. The low-pass
// adds a second pole: filter_time * s^2 + s + gain K = 0, damping ratio 1 / (2 sqrt(gain K filter_time)), i.e.
// no overshoot from the filter while 4 gain K filter_time <= 1.
// Automatic gain (gain = 0): gain = close_speed / (kGripperAutoGainBand * F_set), kGripperAutoGainBand = 0.2:
// the finger keeps full speed until the force is within 20 % of the set point, then slows proportionally. For the
// stalk-like contact stiffnesses K = 1e4..1e6 N/m, F_set = 5 N and close_speed = 0.05 m/s: gain = 0.05 m/(s N),
// time constant 1/(gain K) = 2 ms..20 us, gain K dt <= 0.05 at dt <= 1e-6 s (stable by a factor 40), damping
// ratio from the default 20 us filter >= 0.5.
// Extra reaction of a body with its own integrator (set_extra_reaction; the fruit in Bullet, effectors/fruit.h):
// its force is a mean over that body's step H, held for H (10 us for the fruit, some twenty engine steps), and a
// soft contact of stiffness K and damping c answers the pad's speed at once, F = K d + c v. The loop through a
// low-pass of time constant tau is then tau F^f'' + (1 + gain c) F^f' + gain K F^f = gain K F_set: a fast pole
// -(1 + gain c) / tau and a slow one near -gain K / (1 + gain c) (at most the contact's own K / c). A reaction
// sampled every H follows the fast pole only when (1 + gain c) H / tau is well below one: the rule of thumb for
// sampled loops samples the closed-loop dynamics several times per time constant (Astrom and Wittenmark,
// Computer-Controlled Systems, on the choice of the sampling period); four times here, tau = 4 (1 + gain c) H
// (extra_reaction_filter_time): 0.54 ms for the fruit (c = 62.6 N s/m, gain 0.2 m/(s N), H = 10 us). At the
// 20 us filter that ratio was 6.8 and the loop rang as a limit cycle at the speed clamp: the pads struck the fruit
// in single-Bullet-step pulses (18-29 N while on) some 30 us apart, the filtered force swung from 1.2 to 22 N and
// the commanded speed sat at +-close_speed 62 % of the hold. A saturated loop balances the time spent above its
// proportional band against the time below, so it held the median of the filtered force at F_set (4.96 N) while
// the skewed pulse train's mean sat 13.6 % above it (the bias tests/lab/test_picking.cpp had been loosened to 15 %
// for). The loop needs the contact's spring too: a filter alone, with the spring split off in Bullet (the contact a
// damper), held 4.9 N while the pads crept into the fruit at 20 mm/s. The extra reaction has its own filter; the
// particles' reaction keeps filter_time, so a gripper on the stalk alone runs as before, bit for bit.
// FingerDrive::kMirrored couples the fingers as one actuator (rack and pinion): both use the mean force and move
// together; kIndependent (default) gives each finger its own loop, so each presses with F_set even on an
// off-centre stalk (a self-centring, compliant gripper).
// Stops: a finger never opens past its start position (s_k >= 0) and the pad faces never cross (gap >= 0; an
// empty gripper closes fully and stays shut: the engine has no mesh-mesh contact). At the closed stop the
// overshoot of a step is taken back in proportion to each finger's advance, so a finger that closes onto the
// other's face stops there without pushing it. After release_time both fingers
// open at close_speed back to the initial opening and rest there.
//
// Engine coupling: the pads' motion functions are closed loop. The engine calls them once per step with the new
// time (dem/mesh_body.h); the first call with a new time advances the controller over the elapsed interval,
// reading the pad reactions of the previous step (sim.mesh_force) and the extra reaction; a call with the same
// time (the other finger, or a repeated call) returns the stored pose; an earlier time is a logic error. So the
// result is deterministic and independent of the thread count. The reported velocity is the mean velocity over
// the last interval (the exact displacement over the step, which the engine's neighbour-list check needs).
// The controller's state is shared by the Gripper (and its copies) and the motion functions it gave the engine:
// either may outlive the other. Read the pose from sim.mesh_motion(body(k)) rather than calling the motion function.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "dem/mesh_body.h"
#include "dem/simulation.h"
#include "effectors/speed_profile.h"
#include "effectors/tool.h"
#include "geometry/triangle_bvh.h"
#include "geometry/triangle_mesh.h"

namespace stalklab::effectors {

// The automatic gain's proportional band as a fraction of the set force [-] (see the header comment).
inline constexpr double kGripperAutoGainBand = 0.2;
// "Holding" starts when the filtered grip force first comes within this fraction of the set point [-]: the loop
// approaches F_set exponentially, typically from below, so the set point itself is reached only in the limit.
inline constexpr double kGripperHoldTolerance = 0.01;

enum class FingerDrive {
  kIndependent,  // one force loop per finger, each on its own reaction
  kMirrored,     // one loop on the mean reaction; both fingers move together
};

struct GripperSpec {
  std::string name = "gripper";                             // body names are name + "_finger0" / "_finger1"
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();         // [m] (3) world point midway between the pad faces
  Eigen::Vector3d closing_axis = Eigen::Vector3d::UnitY();  // [-] (3) non-zero; finger 0 closes along +axis
  Eigen::Vector3d stalk_axis = Eigen::Vector3d::UnitX();    // [-] (3) pad length direction, not parallel to
                                                            //     closing_axis (its part along it is removed)
  // [m] (3) > 0: pad length along the stalk axis (gripper x), thickness along the closing axis (y), height (z).
  Eigen::Vector3d pad_size = {10e-3, 3e-3, 12e-3};
  double opening = 6e-3;          // [m] > 0, initial gap between the two pad faces
  double close_speed = 0.05;      // [m/s] > 0, closing speed of each finger before contact (and opening speed)
  double force_limit = 5.0;       // [N] > 0, grip force set point F_set of each finger
  double delay = 0.0;             // [s] >= 0, closing starts at this time
  double release_time = kInfinity;  // [s] > delay; after this the fingers open at close_speed
  double gain = 0.0;              // [m/(s N)] >= 0, admittance gain; 0 = close_speed / (0.2 force_limit)
  double filter_time = 20e-6;     // [s] >= 0, low-pass time constant on the measured force; 0 = no filter
  FingerDrive drive = FingerDrive::kIndependent;
  ToolMaterial material = tool_material_preset("rubber");  // for the caller's model; attach() takes the index
  // Throws ToolError "gripper 'NAME': KEY = VALUE is out of range (valid: ...)".
  void validate() const;
  double effective_gain() const;  // [m/(s N)] gain, or the automatic one when gain == 0
};

// [s] The time constant of the low-pass on an extra reaction (Gripper::set_extra_reaction) that a body stepped at
// its own period H reports: a mean over each of its steps, held for H, from a contact of damping c [N s/m] (with
// the admittance gain [m/(s N)]): 4 (1 + gain c) H. See "Extra reaction" in the header comment.
double extra_reaction_filter_time(double gain, double contact_damping, double sample_period);

class Gripper {
 public:
  // Validates the spec and builds the pad mesh (geometry::make_box) and its BVH. Throws ToolError.
  explicit Gripper(GripperSpec spec);

  // Adds the two pads to `sim` as mesh bodies (finger 0 then finger 1, before the first step), with contact
  // material `material` (an index of sim's model) and max_speed = close_speed. Throws std::logic_error when
  // already attached or when sim has started; std::invalid_argument (from the engine) for a bad material.
  void attach(dem::Simulation& sim, dem::MaterialIndex material);

  // Optional extra reaction on each finger from outside the particles (e.g. a rigid fruit pressing on the pads):
  // called by the controller once per step and finger with the finger index (0 or 1); returns the force of that
  // body ON the finger [N, world]. It sees the gripper state of the previous step. Set before or between steps.
  // `filter_time` [s] > 0: the extra reaction goes through a low-pass of its own, of this time constant, the
  // particles' reaction through filter_time, and F_k^f is their sum; 0: F_k (the sum) through filter_time. For a
  // body stepped at its own, longer period (a fruit in Bullet) see extra_reaction_filter_time below.
  void set_extra_reaction(std::function<Eigen::Vector3d(int finger)> f, double filter_time = 0.0);

  double grip_force() const;        // [N] filtered: mean over the fingers of F_k^f
  double raw_grip_force() const;    // [N] unfiltered mean of F_k (the reactions of the previous step)
  double finger_force(int finger) const;      // [N] F_k^f of one finger
  double raw_finger_force(int finger) const;  // [N] F_k
  double gap() const;               // [m] current gap between the pad faces, opening - s_0 - s_1
  double travel(int finger) const;  // [m] s_k, closing travel of one finger from its open position
  double closing_speed(int finger) const;  // [m/s] ds_k/dt over the last step (negative while opening)
  double time() const;              // [s] time of the controller state (the engine time after its last step)
  // The filtered grip force has reached force_limit (within kGripperHoldTolerance) at least once.
  bool holding() const;
  double hold_start_time() const;   // [s] when it was first reached (NaN before)
  bool attached() const;
  int body(int finger) const;       // mesh body index in the sim (-1 before attach)
  // Unit closing direction of a finger in world axes (finger 0: +closing_axis, finger 1: -closing_axis).
  Eigen::Vector3d closing_direction(int finger) const;
  // Pose of a finger's pad now (mesh frame = pad box centre), as the engine sees it.
  geometry::RigidTransform world_from_pad(int finger) const;
  std::shared_ptr<const geometry::TriangleMesh> pad_mesh() const;  // mesh frame [m], for rendering
  const GripperSpec& spec() const;

  // ---- checkpoint and restart (lab/checkpoint.h) ----
  // The controller's state between two engine steps, as bytes: its time, each finger's travel, speed, measured and
  // filtered force, the hold, and the reactions its next step will read (the pads' reactions of the last force
  // evaluation and the extra reaction: a restarted engine has not evaluated them yet).
  std::string checkpoint() const;
  // Puts a checkpoint() back into a gripper of the same spec before attach(); the gripper then closes, holds and
  // reports bit-identically to the one that wrote it, its first step reading the checkpoint's reactions. Throws
  // dem::StateFormatError naming `source` for damaged bytes; std::logic_error once attached.
  void restore(std::string_view bytes, const std::string& source);

  struct Controller;  // defined in gripper.cpp; shared with the motion functions

 private:
  GripperSpec spec_;
  std::shared_ptr<const geometry::TriangleMesh> mesh_;
  std::shared_ptr<const geometry::TriangleBvh> bvh_;
  std::shared_ptr<Controller> ctrl_;
};

}  // namespace stalklab::effectors
