#include "effectors/kinematics.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <variant>

#include <Eigen/Geometry>

namespace stalklab::effectors {

struct FixedMotion {};
struct SequenceMotion {
  std::vector<SequenceSegment> segments;  // at least one; all but the last with a finite effective duration
};

struct Motion::Node {
  std::variant<FixedMotion, LinearMotion, RotationMotion, KeyframeMotion, SequenceMotion> value;
};

namespace {

using geometry::RigidTransform;

[[noreturn]] void fail(const std::string& where, const std::string& what) {
  throw std::invalid_argument(where + ": " + what);
}

std::string format_vector(const Eigen::Vector3d& v) {
  std::ostringstream s;
  s << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]";
  return s.str();
}

Eigen::Vector3d unit_or_throw(const Eigen::Vector3d& v, const std::string& where, const char* field) {
  const double n = v.norm();
  if (!(n > 0.0) || !std::isfinite(n)) {
    fail(where, std::string(field) + " = " + format_vector(v) + " is invalid (valid: a finite, non-zero 3-vector)");
  }
  return v / n;
}

// A direction or axis given in `frame`, in world axes for the start pose `start`.
Eigen::Vector3d world_vector(const Eigen::Vector3d& v, MotionFrame frame, const RigidTransform& start) {
  return frame == MotionFrame::kTool ? start.apply_vector(v) : v;
}
Eigen::Vector3d world_point(const Eigen::Vector3d& p, MotionFrame frame, const RigidTransform& start) {
  return frame == MotionFrame::kTool ? start.apply_point(p) : p;
}

Pose at_rest(const RigidTransform& world_from_tool) {
  Pose pose;
  pose.world_from_tool = world_from_tool;
  return pose;
}

double effective_duration(const SequenceSegment& s) {
  return std::isinf(s.duration) ? s.motion.natural_duration() : s.duration;
}

// ---- evaluation per kind ----

Pose evaluate_kind(const FixedMotion&, const RigidTransform& start, double) { return at_rest(start); }

Pose evaluate_kind(const LinearMotion& m, const RigidTransform& start, double t) {
  const Eigen::Vector3d d = world_vector(m.direction, m.frame, start);
  Pose pose = at_rest(start);
  pose.world_from_tool.translation += d * m.profile.position(t);
  pose.velocity = d * m.profile.rate(t);
  return pose;
}

Pose evaluate_kind(const RotationMotion& m, const RigidTransform& start, double t) {
  const Eigen::Vector3d c = world_point(m.pivot, m.frame, start);
  const Eigen::Vector3d a = world_vector(m.axis, m.frame, start);
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(m.profile.position(t), a).toRotationMatrix();
  Pose pose;
  pose.world_from_tool.rotation = turn * start.rotation;
  pose.world_from_tool.translation = c + turn * (start.translation - c);
  pose.angular_velocity = a * m.profile.rate(t);
  pose.velocity = pose.angular_velocity.cross(pose.world_from_tool.translation - c);  // the origin on its circle
  return pose;
}

// Index j of the interval [keys[j].time, keys[j+1].time) holding t; keys[0].time == 0 (see Motion::keyframes).
// Returns -1 before the first key and keys.size() - 1 at or after the last.
int key_interval(const std::vector<Keyframe>& keys, double t) {
  if (t < keys.front().time) return -1;
  const auto after = std::upper_bound(keys.begin(), keys.end(), t,
                                      [](double time, const Keyframe& k) { return time < k.time; });
  return static_cast<int>(after - keys.begin()) - 1;
}

Pose evaluate_kind(const KeyframeMotion& m, const RigidTransform& start, double t) {
  const int j = key_interval(m.keys, t);
  if (j < 0) return at_rest(start);
  const Eigen::Vector3d a = world_vector(m.axis, m.frame, start);
  Eigen::Vector3d offset = m.keys[j].offset;
  double angle = m.keys[j].angle;
  Eigen::Vector3d offset_rate = Eigen::Vector3d::Zero();  // [m/s] in the keys' axes
  double angle_rate = 0.0;                                // [rad/s]
  if (j + 1 < static_cast<int>(m.keys.size())) {
    const Keyframe& k0 = m.keys[j];
    const Keyframe& k1 = m.keys[j + 1];
    const double span = k1.time - k0.time;
    const double u = t - k0.time;
    offset_rate = (k1.offset - k0.offset) / span;
    angle_rate = (k1.angle - k0.angle) / span;
    offset = k0.offset + offset_rate * u;
    angle = k0.angle + angle_rate * u;
  }
  Pose pose;
  pose.world_from_tool.rotation = Eigen::AngleAxisd(angle, a).toRotationMatrix() * start.rotation;
  pose.world_from_tool.translation = start.translation + world_vector(offset, m.frame, start);
  pose.velocity = world_vector(offset_rate, m.frame, start);
  pose.angular_velocity = a * angle_rate;
  return pose;
}

Pose evaluate_kind(const SequenceMotion& m, const RigidTransform& start, double t) {
  RigidTransform segment_start = start;
  double t_segment = 0.0;  // [s] start time of the current segment
  const std::size_t n = m.segments.size();
  for (std::size_t k = 0; k < n; ++k) {
    const SequenceSegment& s = m.segments[k];
    const double d = effective_duration(s);
    if (t < t_segment + d) return s.motion.evaluate(segment_start, t - t_segment);
    // At or past this segment's end: it ends where it was at time d (a cut-off motion stops there).
    segment_start = s.motion.evaluate(segment_start, d).world_from_tool;
    t_segment += d;
  }
  return at_rest(segment_start);
}

// ---- speed bounds per kind ----

double speed_kind(const FixedMotion&, const RigidTransform&, double, double, double) { return 0.0; }

double speed_kind(const LinearMotion& m, const RigidTransform&, double, double t0, double t1) {
  return m.profile.max_rate(t0, t1);  // |direction| = 1
}

double speed_kind(const RotationMotion& m, const RigidTransform& start, double reach, double t0, double t1) {
  const Eigen::Vector3d c = world_point(m.pivot, m.frame, start);
  const Eigen::Vector3d a = world_vector(m.axis, m.frame, start);
  const double lever = a.cross(start.translation - c).norm();  // [m] origin's distance from the axis (constant)
  return m.profile.max_rate(t0, t1) * (lever + reach);
}

double speed_kind(const KeyframeMotion& m, const RigidTransform&, double reach, double t0, double t1) {
  double best = 0.0;
  for (std::size_t j = 0; j + 1 < m.keys.size(); ++j) {
    const Keyframe& k0 = m.keys[j];
    const Keyframe& k1 = m.keys[j + 1];
    if (k0.time > t1 || k1.time <= t0) continue;
    const double span = k1.time - k0.time;
    best = std::max(best, ((k1.offset - k0.offset).norm() + std::abs(k1.angle - k0.angle) * reach) / span);
  }
  return best;
}

double speed_kind(const SequenceMotion& m, const RigidTransform& start, double reach, double t0, double t1) {
  RigidTransform segment_start = start;
  double t_segment = 0.0;
  double best = 0.0;
  for (const SequenceSegment& s : m.segments) {
    const double d = effective_duration(s);
    const double lo = std::max(t0, t_segment);
    const double hi = std::min(t1, t_segment + d);
    if (lo <= hi && lo < t_segment + d) {
      best = std::max(best, s.motion.max_point_speed(segment_start, reach, lo - t_segment, hi - t_segment));
    }
    if (!std::isfinite(d) || t_segment + d > t1) break;
    segment_start = s.motion.evaluate(segment_start, d).world_from_tool;
    t_segment += d;
  }
  return best;
}

}  // namespace

// ---- Motion ----

Motion::Motion() : node_(std::make_shared<const Node>(Node{FixedMotion{}})) {}
Motion::Motion(std::shared_ptr<const Node> node) : node_(std::move(node)) {}

Motion Motion::fixed() { return Motion(); }

Motion Motion::linear(LinearMotion m, const std::string& where) {
  m.direction = unit_or_throw(m.direction, where, "direction");
  m.profile.validate(where);
  return Motion(std::make_shared<const Node>(Node{std::move(m)}));
}

Motion Motion::rotation(RotationMotion m, const std::string& where) {
  m.axis = unit_or_throw(m.axis, where, "axis");
  if (!m.pivot.allFinite()) fail(where, "pivot = " + format_vector(m.pivot) + " is invalid (valid: finite) [m]");
  m.profile.validate(where);
  return Motion(std::make_shared<const Node>(Node{std::move(m)}));
}

Motion Motion::keyframes(KeyframeMotion m, const std::string& where) {
  m.axis = unit_or_throw(m.axis, where, "axis");
  if (m.keys.empty()) fail(where, "keys is empty (valid: at least one key)");
  for (std::size_t j = 0; j < m.keys.size(); ++j) {
    const Keyframe& k = m.keys[j];
    const std::string key = "keys[" + std::to_string(j) + "]";
    if (!(k.time >= 0.0) || !std::isfinite(k.time)) {
      fail(where, key + ".time = " + std::to_string(k.time) + " is invalid (valid: finite, >= 0 [s])");
    }
    if (!k.offset.allFinite() || !std::isfinite(k.angle)) fail(where, key + ": offset and angle must be finite");
    if (j > 0 && !(k.time > m.keys[j - 1].time)) {
      std::ostringstream s;
      s << key << ".time = " << k.time << " is not after keys[" << j - 1 << "].time = " << m.keys[j - 1].time
        << " (valid: strictly increasing times)";
      fail(where, s.str());
    }
  }
  if (m.keys.front().time == 0.0) {
    if (!(m.keys.front().offset.isZero(0.0) && m.keys.front().angle == 0.0)) {
      fail(where, "keys[0] at time 0 has offset " + format_vector(m.keys.front().offset) + " and angle " +
                      std::to_string(m.keys.front().angle) +
                      " (valid: a key at time 0 is the start pose, offset [0, 0, 0] and angle 0; the motion is "
                      "continuous and starts there)");
    }
  } else {
    m.keys.insert(m.keys.begin(), Keyframe{});  // the start pose as the implicit key at time 0
  }
  return Motion(std::make_shared<const Node>(Node{std::move(m)}));
}

Motion Motion::sequence(std::vector<SequenceSegment> segments, const std::string& where) {
  if (segments.empty()) fail(where, "segments is empty (valid: at least one segment)");
  for (std::size_t k = 0; k < segments.size(); ++k) {
    const std::string seg = "segments[" + std::to_string(k) + "]";
    const double d = segments[k].duration;
    if (!(d > 0.0)) {
      fail(where, seg + ".duration = " + std::to_string(d) + " is invalid (valid: > 0 [s], or infinity for the "
                                                              "motion's natural duration)");
    }
    if (k + 1 < segments.size() && !std::isfinite(effective_duration(segments[k]))) {
      fail(where, seg + " (" + segments[k].motion.kind_name() +
                      ") never ends; every segment but the last needs a finite duration (give a duration, a "
                      "distance or an angle limit)");
    }
  }
  return Motion(std::make_shared<const Node>(Node{SequenceMotion{std::move(segments)}}));
}

Pose Motion::evaluate(const geometry::RigidTransform& start, double t) const {
  if (t < 0.0) return at_rest(start);
  return std::visit([&](const auto& m) { return evaluate_kind(m, start, t); }, node_->value);
}

double Motion::natural_duration() const {
  return std::visit(
      [](const auto& m) -> double {
        using T = std::decay_t<decltype(m)>;
        if constexpr (std::is_same_v<T, FixedMotion>) {
          return 0.0;
        } else if constexpr (std::is_same_v<T, LinearMotion> || std::is_same_v<T, RotationMotion>) {
          return m.profile.end_time();
        } else if constexpr (std::is_same_v<T, KeyframeMotion>) {
          return m.keys.back().time;
        } else {
          double sum = 0.0;
          for (const SequenceSegment& s : m.segments) sum += effective_duration(s);
          return sum;
        }
      },
      node_->value);
}

double Motion::max_point_speed(const geometry::RigidTransform& start, double reach, double t0, double t1) const {
  t0 = std::max(t0, 0.0);
  if (t1 < t0) return 0.0;
  return std::visit([&](const auto& m) { return speed_kind(m, start, reach, t0, t1); }, node_->value);
}

bool Motion::first_linear_direction(const geometry::RigidTransform& start, Eigen::Vector3d& direction) const {
  if (const auto* lin = std::get_if<LinearMotion>(&node_->value)) {
    direction = world_vector(lin->direction, lin->frame, start);
    return true;
  }
  if (const auto* seq = std::get_if<SequenceMotion>(&node_->value)) {
    RigidTransform segment_start = start;
    for (const SequenceSegment& s : seq->segments) {
      if (s.motion.first_linear_direction(segment_start, direction)) return true;
      const double d = effective_duration(s);
      if (!std::isfinite(d)) break;
      segment_start = s.motion.evaluate(segment_start, d).world_from_tool;
    }
  }
  return false;
}

Motion::Kind Motion::kind() const { return static_cast<Kind>(node_->value.index()); }

std::string Motion::kind_name() const {
  static const char* const kNames[] = {"fixed", "linear", "rotation", "keyframes", "sequence"};
  return kNames[node_->value.index()];
}

// ---- Kinematics ----

Kinematics::Kinematics(Motion motion, const geometry::RigidTransform& world_from_tool_start)
    : motion_(std::move(motion)), start_(world_from_tool_start) {
  Eigen::Vector3d d;
  if (motion_.first_linear_direction(start_, d)) travel_direction_ = d.normalized();
}

Pose Kinematics::at(double t) const {
  if (time_scale_ == 1.0) return motion_.evaluate(start_, t);
  Pose p = motion_.evaluate(start_, t * time_scale_);
  p.velocity *= time_scale_;
  p.angular_velocity *= time_scale_;
  return p;
}

void Kinematics::set_time_scale(double scale) {
  if (!(scale > 0.0 && std::isfinite(scale)))
    throw std::invalid_argument("kinematics: time scale must be > 0 and finite (got " + std::to_string(scale) + ")");
  time_scale_ = scale;
}

double Kinematics::travel(double t) const {
  return (at(t).world_from_tool.translation - start_.translation).dot(travel_direction_);
}

void Kinematics::set_travel_direction(const Eigen::Vector3d& direction) {
  travel_direction_ = unit_or_throw(direction, "kinematics", "travel_direction");
}

// ---- the engine's view ----

dem::MeshMotion mesh_motion_at(const Kinematics& kinematics, const geometry::RigidTransform& tool_from_mesh,
                               double t) {
  const Pose pose = kinematics.at(t);
  dem::MeshMotion m;
  m.world_from_mesh = pose.world_from_tool * tool_from_mesh;
  m.angular_velocity = pose.angular_velocity;
  m.velocity = pose.point_velocity(m.world_from_mesh.translation);  // of the mesh origin, a tool point
  return m;
}

dem::MeshMotionFn make_motion_fn(const Kinematics& kinematics, const geometry::RigidTransform& tool_from_mesh) {
  return [kinematics, tool_from_mesh](double t) { return mesh_motion_at(kinematics, tool_from_mesh, t); };
}

double max_point_speed(const Kinematics& kinematics, double reach, double t_end) {
  if (!(reach >= 0.0)) throw std::invalid_argument("max_point_speed: reach must be >= 0 [m]");
  const double k = kinematics.time_scale();
  return k * kinematics.motion().max_point_speed(kinematics.start(), reach, 0.0, t_end * k);
}

}  // namespace stalklab::effectors
