// Prescribed rigid-tool motion: linear moves with a speed profile, rotation about a pivot axis (scissor blades),
// piecewise-linear keyframes in position and angle, sequences of these (approach, cut, retract), and rest.
//
// Frames (geometry/rigid_transform.h naming): a motion moves the tool frame; `world_from_tool(t)` maps tool
// coordinates to world coordinates. Every motion starts from a start pose (`world_from_tool` at the motion's
// start) and is a function of the time since that start. A Kinematics is a motion plus the start pose at t = 0.
//
// Directions, pivots, axes and keyframe offsets are given either in world axes (MotionFrame::kWorld) or in the
// tool's axes as they are at the start of that motion (MotionFrame::kTool, e.g. "cut along the blade's own -z",
// or a pivot that moved with the tool during an approach).
//
// Velocities are exact analytic derivatives of the pose (no finite differences): `velocity` is that of the
// tool-frame origin, in world axes; `angular_velocity` is in world axes. At a corner of a profile (a ramp
// start, a keyframe, a sequence joint) the velocity is the right-hand derivative. Before t = 0 a tool rests at
// its start pose; after a motion ends it rests where the motion ended.
//
// Values are immutable and cheap to copy (a shared pointer to the motion tree), so a std::function holding one
// (dem::MeshMotionFn) is cheap and thread-safe to call.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "dem/mesh_body.h"
#include "effectors/speed_profile.h"
#include "geometry/rigid_transform.h"

namespace stalklab::effectors {

// The pose of the tool frame at one instant and its exact rate of change.
struct Pose {
  geometry::RigidTransform world_from_tool;                     // tool coordinates -> world [m]
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();           // [m/s] (3) of the tool-frame origin, world axes
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();   // [rad/s] (3) world axes
  // Velocity of the tool's material point at world position p [m/s]: v + w x (p - o).
  Eigen::Vector3d point_velocity(const Eigen::Vector3d& p) const {
    return velocity + angular_velocity.cross(p - world_from_tool.translation);
  }
};

// In which axes a motion's directions, pivots and offsets are given.
enum class MotionFrame {
  kWorld,  // world axes and world points
  kTool,   // tool axes and tool points as they are at the start of this motion
};

// Translation along a fixed direction; the orientation does not change.
struct LinearMotion {
  Eigen::Vector3d direction = -Eigen::Vector3d::UnitZ();  // [-] (3) non-zero; normalised when the motion is made
  MotionFrame frame = MotionFrame::kWorld;
  SpeedProfile profile;  // speed [m/s], accelerations [m/s^2], distance [m], delay [s]
};

// Rotation about a fixed axis through a pivot point (right-handed about `axis`); the tool origin moves on a circle.
struct RotationMotion {
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();   // [m] (3) a point on the rotation axis
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();   // [-] (3) non-zero; normalised when the motion is made
  MotionFrame frame = MotionFrame::kWorld;
  SpeedProfile profile;  // angular speed [rad/s], accelerations [rad/s^2], angle limit [rad], delay [s]
};

// One key of a keyframed motion: where the tool is, relative to its start pose, at a time since the start.
struct Keyframe {
  double time = 0.0;                                 // [s] since the motion's start, >= 0
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // [m] (3) tool-origin displacement from the start pose
  double angle = 0.0;                                // [rad] rotation from the start orientation about `axis`
};

// Piecewise-linear interpolation of offset and angle between keys (constant velocity per interval). The
// rotation is about `axis` through the (moving) tool origin: put the tool origin at a finger's hinge. The start
// pose is an implicit key at time 0 (offset 0, angle 0): a key at time 0 must be that key, so the motion is
// continuous. Times strictly increasing. After the last key the tool rests there.
struct KeyframeMotion {
  std::vector<Keyframe> keys;                       // at least one
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // [-] (3) non-zero; normalised when the motion is made
  MotionFrame frame = MotionFrame::kWorld;          // axes of `offset` and `axis`
};

class Motion;

// One segment of a sequence: a motion that runs for `duration` (or its natural duration) from where the
// previous segment ended. A shorter duration cuts the motion off (it rests after); a longer one holds.
struct SequenceSegment;

// A motion tree node: a closed set of kinds, dispatched by std::visit in kinematics.cpp.
class Motion {
 public:
  Motion();  // rest (fixed), natural duration 0

  static Motion fixed();
  // The factories validate and normalise (throw std::invalid_argument naming `where` and the field).
  static Motion linear(LinearMotion m, const std::string& where = "linear motion");
  static Motion rotation(RotationMotion m, const std::string& where = "rotation motion");
  static Motion keyframes(KeyframeMotion m, const std::string& where = "keyframe motion");
  // Every segment but the last must have a finite duration (explicit or natural).
  static Motion sequence(std::vector<SequenceSegment> segments, const std::string& where = "motion sequence");

  // Pose at `t` [s] since the motion's start, starting from `start` (world_from_tool at t = 0).
  Pose evaluate(const geometry::RigidTransform& start, double t) const;
  // [s] when it comes to rest by itself (0 for fixed; infinity for one that never stops).
  double natural_duration() const;
  // Supremum over t in [t0, t1] of |v(t)| + |w(t)| * reach [m/s], where v is the tool-origin velocity:
  // a bound on the speed of every tool point within `reach` [m] of the tool origin.
  double max_point_speed(const geometry::RigidTransform& start, double reach, double t0, double t1) const;
  // The first linear direction in the tree (depth first), in world axes for `start`; false if there is none.
  bool first_linear_direction(const geometry::RigidTransform& start, Eigen::Vector3d& direction) const;

  enum class Kind { kFixed, kLinear, kRotation, kKeyframes, kSequence };
  Kind kind() const;
  std::string kind_name() const;  // "fixed", "linear", "rotation", "keyframes", "sequence"

  struct Node;  // defined in kinematics.cpp

 private:
  explicit Motion(std::shared_ptr<const Node> node);
  std::shared_ptr<const Node> node_;
};

struct SequenceSegment {
  Motion motion;
  double duration = kInfinity;  // [s] > 0; infinity = the motion's natural duration
};

// A tool's whole prescribed motion: a motion tree and the start pose at t = 0.
class Kinematics {
 public:
  Kinematics() = default;  // at rest at the identity pose
  explicit Kinematics(Motion motion, const geometry::RigidTransform& world_from_tool_start = {});

  Pose at(double t) const;  // t [s] since the run's start
  const Motion& motion() const { return motion_; }
  const geometry::RigidTransform& start() const { return start_; }
  double end_time() const { return motion_.natural_duration() / time_scale_; }  // [s] (infinity if never at rest)
  // Runs the whole motion `scale` times faster (> 0): the same path, every speed times `scale`, every time over
  // it (a design sweep's blade speed). at(t) = motion(scale t) with velocities times scale.
  void set_time_scale(double scale);
  double time_scale() const { return time_scale_; }

  // Displacement [m] of the tool origin since t = 0 along `travel_direction()` (world axes, unit): the
  // tool travel reported beside forces. Defaults to the first linear motion's direction, else -z.
  double travel(double t) const;
  const Eigen::Vector3d& travel_direction() const { return travel_direction_; }
  void set_travel_direction(const Eigen::Vector3d& direction);  // non-zero; normalised; throws otherwise

 private:
  Motion motion_;
  geometry::RigidTransform start_;
  Eigen::Vector3d travel_direction_ = -Eigen::Vector3d::UnitZ();  // [-] (3) unit, world axes
  double time_scale_ = 1.0;
};

// The engine's motion for a mesh placed in the tool frame by `tool_from_mesh`: world_from_mesh =
// world_from_tool * tool_from_mesh, and the velocity of the mesh-frame origin m:
// v_m = v_tool + w x (m_world - o_world).
dem::MeshMotionFn make_motion_fn(const Kinematics& kinematics, const geometry::RigidTransform& tool_from_mesh);

// The same at one instant.
dem::MeshMotion mesh_motion_at(const Kinematics& kinematics, const geometry::RigidTransform& tool_from_mesh,
                               double t);

// Largest |v| + |w| * reach over t in [0, t_end] [m/s]: the speed bound of every tool point within `reach` [m]
// of the tool origin, for the time-step check. Exact supremum for each motion kind (not sampled).
double max_point_speed(const Kinematics& kinematics, double reach, double t_end = kInfinity);

}  // namespace stalklab::effectors
