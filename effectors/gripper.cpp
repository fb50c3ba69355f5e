// Two-finger force-limited gripper: spec validation, pad mesh and the closed-loop pad motion (see gripper.h).
#include "effectors/gripper.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "dem/state_io.h"
#include "geometry/mesh_generators.h"

namespace stalklab::effectors {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// The stalk axis is "parallel" to the closing axis when its orthogonal part is below this fraction of its length.
constexpr double kParallelTolerance = 1e-6;

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(9);
  os << v;
  return os.str();
}

std::string fmt(const Eigen::Vector3d& v) {
  std::ostringstream os;
  os.precision(9);
  os << '[' << v.x() << ", " << v.y() << ", " << v.z() << ']';
  return os.str();
}

[[noreturn]] void out_of_range(const GripperSpec& s, const std::string& key, const std::string& value,
                               const std::string& valid) {
  throw ToolError("gripper '" + s.name + "': " + key + " = " + value + " is out of range (valid: " + valid + ")");
}

void check_finite_positive(const GripperSpec& s, const std::string& key, double v, const std::string& unit) {
  if (!(std::isfinite(v) && v > 0.0)) out_of_range(s, key, fmt(v), "finite and > 0 " + unit);
}

void check_finite_non_negative(const GripperSpec& s, const std::string& key, double v, const std::string& unit) {
  if (!(std::isfinite(v) && v >= 0.0)) out_of_range(s, key, fmt(v), "finite and >= 0 " + unit);
}

// world_from_gripper rotation: columns x (stalk), y (closing), z = x cross y. Assumes a validated spec.
Eigen::Matrix3d gripper_axes(const GripperSpec& s) {
  const Eigen::Vector3d y = s.closing_axis.normalized();
  const Eigen::Vector3d x = (s.stalk_axis - s.stalk_axis.dot(y) * y).normalized();
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = y;
  r.col(2) = x.cross(y);
  return r;
}

inline Eigen::Vector3d to_eigen(const dem::Vec3& v) { return {v.x, v.y, v.z}; }

}  // namespace

// ---- spec ----

void GripperSpec::validate() const {
  if (!centre.allFinite()) out_of_range(*this, "centre", fmt(centre), "finite [m]");
  if (!closing_axis.allFinite() || closing_axis.norm() == 0.0)
    out_of_range(*this, "closing_axis", fmt(closing_axis), "finite and non-zero");
  if (!stalk_axis.allFinite() || stalk_axis.norm() == 0.0)
    out_of_range(*this, "stalk_axis", fmt(stalk_axis), "finite and non-zero");
  const Eigen::Vector3d y = closing_axis.normalized();
  if ((stalk_axis - stalk_axis.dot(y) * y).norm() <= kParallelTolerance * stalk_axis.norm())
    out_of_range(*this, "stalk_axis", fmt(stalk_axis), "not parallel to closing_axis " + fmt(closing_axis));
  if (!pad_size.allFinite() || (pad_size.array() <= 0.0).any())
    out_of_range(*this, "pad_size", fmt(pad_size), "finite and > 0 m on every axis (length, thickness, height)");
  check_finite_positive(*this, "opening", opening, "m");
  check_finite_positive(*this, "close_speed", close_speed, "m/s");
  check_finite_positive(*this, "force_limit", force_limit, "N");
  check_finite_non_negative(*this, "delay", delay, "s");
  if (!(release_time > delay)) out_of_range(*this, "release_time", fmt(release_time), "> delay = " + fmt(delay) + " s (infinity: never)");
  check_finite_non_negative(*this, "gain", gain, "m/(s N) (0 = automatic)");
  check_finite_non_negative(*this, "filter_time", filter_time, "s (0 = no filter)");
  try {
    material.material.validate();
    if (material.stalk_contact) material.stalk_contact->validate();
  } catch (const std::exception& e) {
    throw ToolError("gripper '" + name + "': material: " + e.what());
  }
}

double GripperSpec::effective_gain() const {
  return gain > 0.0 ? gain : close_speed / (kGripperAutoGainBand * force_limit);
}

// ---- controller ----

struct Gripper::Controller {
  GripperSpec spec;
  Eigen::Matrix3d world_from_gripper = Eigen::Matrix3d::Identity();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitY();  // finger 0's closing direction (unit, world)
  double gain = 0.0;                                // [m/(s N)]
  const dem::Simulation* sim = nullptr;             // the engine that owns the motion functions
  std::array<int, 2> body{-1, -1};
  std::function<Eigen::Vector3d(int)> extra;
  double extra_filter_time = 0.0;             // [s] > 0: the extra reaction's own low-pass (set_extra_reaction)

  bool started = false;
  double time = kNaN;                         // [s] of the state below
  std::array<double, 2> travel{0.0, 0.0};     // [m] s_k
  std::array<double, 2> speed{0.0, 0.0};      // [m/s] ds_k/dt over the last interval
  std::array<double, 2> raw{0.0, 0.0};        // [N] F_k
  std::array<double, 2> filtered{0.0, 0.0};   // [N] F_k^f
  // With an extra filter: F_k^f is the particles' part through filter_time plus the extra part through its own.
  std::array<double, 2> filtered_particles{0.0, 0.0}, filtered_extra{0.0, 0.0};  // [N]
  bool holding = false;
  double hold_start = kNaN;
  std::array<dem::MeshMotion, 2> pose;
  // Restored from a checkpoint: the reactions the first step after it reads instead of measuring them (the
  // engine that restarted has not evaluated them yet): F_k, or its particles' and extra parts.
  bool restored = false;
  std::array<double, 2> pending{0.0, 0.0}, pending_extra{0.0, 0.0};

  Eigen::Vector3d direction(int k) const { return k == 0 ? axis : Eigen::Vector3d(-axis); }

  void update_poses() {
    const double half = 0.5 * (spec.opening + spec.pad_size.y());  // centre to pad-box centre when open
    for (int k = 0; k < 2; ++k) {
      const Eigen::Vector3d d = direction(k);
      pose[k].world_from_mesh.rotation = world_from_gripper;
      pose[k].world_from_mesh.translation = spec.centre - half * d + travel[k] * d;
      pose[k].velocity = speed[k] * d;
      pose[k].angular_velocity.setZero();
    }
  }

  // Measured reaction of finger k: the component of the force ON the finger opposing its closing direction.
  double measure(int k) const {
    Eigen::Vector3d f = Eigen::Vector3d::Zero();
    if (sim != nullptr && body[k] >= 0 && body[k] < sim->n_mesh_bodies()) f += to_eigen(sim->mesh_force(body[k]));
    if (extra) f += extra(k);
    return -f.dot(direction(k));
  }
  // Its parts: the particles' and the extra body's (+ 0.0: no negative zero, whether or not the body is set yet).
  double measure_particles(int k) const {
    Eigen::Vector3d f = Eigen::Vector3d::Zero();
    if (sim != nullptr && body[k] >= 0 && body[k] < sim->n_mesh_bodies()) f += to_eigen(sim->mesh_force(body[k]));
    return -f.dot(direction(k));
  }
  double measure_extra(int k) const { return extra ? -extra(k).dot(direction(k)) + 0.0 : 0.0; }
  bool split_filter() const { return extra && extra_filter_time > 0.0; }

  // Advances the loop from `time` to t > time over one engine step (see gripper.h).
  void advance(double t) {
    const double dt = t - time;
    const double alpha = spec.filter_time > 0.0 ? -std::expm1(-dt / spec.filter_time) : 1.0;
    if (split_filter()) {
      const double beta = -std::expm1(-dt / extra_filter_time);
      for (int k = 0; k < 2; ++k) {
        const double p = restored ? pending[k] : measure_particles(k);
        const double e = restored ? pending_extra[k] : measure_extra(k);
        raw[k] = p + e;
        filtered_particles[k] += alpha * (p - filtered_particles[k]);
        filtered_extra[k] += beta * (e - filtered_extra[k]);
        filtered[k] = filtered_particles[k] + filtered_extra[k];
      }
    } else {
      for (int k = 0; k < 2; ++k) {
        raw[k] = restored ? pending[k] : measure(k);
        filtered[k] += alpha * (raw[k] - filtered[k]);
        filtered_particles[k] = filtered[k];  // all of it, should an extra filter be set later
        filtered_extra[k] = 0.0;
      }
    }
    restored = false;
    // Time of the interval spent closing (delay <= t < release) and opening (t >= release).
    const double closing = std::max(0.0, std::min(t, spec.release_time) - std::max(time, spec.delay));
    const double opening = std::max(0.0, t - std::max(time, spec.release_time));
    const double mean = 0.5 * (filtered[0] + filtered[1]);
    std::array<double, 2> next{};
    for (int k = 0; k < 2; ++k) {
      const double f = spec.drive == FingerDrive::kMirrored ? mean : filtered[k];
      const double v = std::clamp(gain * (spec.force_limit - f), -spec.close_speed, spec.close_speed);
      next[k] = std::max(0.0, travel[k] + v * closing - spec.close_speed * opening);  // open stop
    }
    // Closed stop: the faces meet and neither finger pushes the other. The overshoot is taken back from the
    // fingers in proportion to their advance in this step (equal halves for a symmetric close); the previous
    // state had gap >= 0, so the overshoot never exceeds the total advance and no finger goes back.
    const double excess = next[0] + next[1] - spec.opening;
    if (excess > 0.0) {
      const std::array<double, 2> advance{std::max(0.0, next[0] - travel[0]), std::max(0.0, next[1] - travel[1])};
      const double total = advance[0] + advance[1];
      for (int k = 0; k < 2; ++k) next[k] -= total > 0.0 ? excess * advance[k] / total : 0.5 * excess;
    }
    for (int k = 0; k < 2; ++k) {
      speed[k] = (next[k] - travel[k]) / dt;
      travel[k] = next[k];
    }
    time = t;
    if (!holding && mean >= (1.0 - kGripperHoldTolerance) * spec.force_limit) {
      holding = true;
      hold_start = t;
    }
    update_poses();
  }

  dem::MeshMotion motion(int k, double t) {
    if (!started) {
      started = true;
      time = t;
      update_poses();
    } else if (t > time) {
      advance(t);
    } else if (t < time) {
      std::ostringstream os;
      os.precision(17);
      os << "gripper '" << spec.name << "': finger " << k << " motion asked for t = " << t
         << " s, before the controller time " << time << " s (a closed-loop motion cannot go back)";
      throw std::logic_error(os.str());
    }
    return pose[k];
  }
};

// ---- gripper ----

Gripper::Gripper(GripperSpec spec) : spec_(std::move(spec)) {
  spec_.validate();
  const Eigen::Vector3d half = 0.5 * spec_.pad_size;
  auto mesh = std::make_shared<const geometry::TriangleMesh>(geometry::make_box(-half, half));
  mesh_ = mesh;
  bvh_ = std::make_shared<const geometry::TriangleBvh>(mesh);
  ctrl_ = std::make_shared<Controller>();
  ctrl_->spec = spec_;
  ctrl_->world_from_gripper = gripper_axes(spec_);
  ctrl_->axis = ctrl_->world_from_gripper.col(1);
  ctrl_->gain = spec_.effective_gain();
  ctrl_->update_poses();
}

void Gripper::attach(dem::Simulation& sim, dem::MaterialIndex material) {
  if (ctrl_->sim != nullptr) throw std::logic_error("gripper '" + spec_.name + "': already attached to a simulation");
  if (ctrl_->started && !ctrl_->restored)
    throw std::logic_error("gripper '" + spec_.name + "': its controller has already run (attach a fresh gripper)");
  ctrl_->sim = &sim;
  for (int k = 0; k < 2; ++k) {
    dem::MeshBody b;
    b.name = spec_.name + "_finger" + std::to_string(k);
    b.bvh = bvh_;
    b.material = material;
    b.motion = [c = ctrl_, k](double t) { return c->motion(k, t); };
    b.world_from_mesh = ctrl_->pose[k].world_from_mesh;
    b.max_speed = spec_.close_speed;  // pure translation, |ds/dt| <= close_speed
    try {
      ctrl_->body[k] = sim.add_mesh_body(std::move(b));
    } catch (...) {
      if (k == 0) {  // nothing was added: a later attach may retry
        ctrl_->sim = nullptr;
        ctrl_->started = false;
      }
      throw;
    }
  }
}

void Gripper::set_extra_reaction(std::function<Eigen::Vector3d(int finger)> f, double filter_time) {
  if (!(std::isfinite(filter_time) && filter_time >= 0.0))
    throw std::invalid_argument("gripper '" + spec_.name + "': extra reaction filter time " + fmt(filter_time) +
                                " s (valid: finite and >= 0)");
  Controller& c = *ctrl_;
  c.extra = std::move(f);
  c.extra_filter_time = filter_time;
}

double extra_reaction_filter_time(double gain, double contact_damping, double sample_period) {
  return 4.0 * (1.0 + gain * contact_damping) * sample_period;
}

double Gripper::grip_force() const { return 0.5 * (ctrl_->filtered[0] + ctrl_->filtered[1]); }
double Gripper::raw_grip_force() const { return 0.5 * (ctrl_->raw[0] + ctrl_->raw[1]); }
double Gripper::finger_force(int finger) const { return ctrl_->filtered.at(finger); }
double Gripper::raw_finger_force(int finger) const { return ctrl_->raw.at(finger); }
double Gripper::gap() const { return spec_.opening - ctrl_->travel[0] - ctrl_->travel[1]; }
double Gripper::travel(int finger) const { return ctrl_->travel.at(finger); }
double Gripper::closing_speed(int finger) const { return ctrl_->speed.at(finger); }
double Gripper::time() const { return ctrl_->time; }
bool Gripper::holding() const { return ctrl_->holding; }
double Gripper::hold_start_time() const { return ctrl_->hold_start; }
bool Gripper::attached() const { return ctrl_->sim != nullptr; }
int Gripper::body(int finger) const { return ctrl_->body.at(finger); }
Eigen::Vector3d Gripper::closing_direction(int finger) const {
  if (finger != 0 && finger != 1) throw std::out_of_range("gripper finger must be 0 or 1");
  return ctrl_->direction(finger);
}
geometry::RigidTransform Gripper::world_from_pad(int finger) const { return ctrl_->pose.at(finger).world_from_mesh; }
std::shared_ptr<const geometry::TriangleMesh> Gripper::pad_mesh() const { return mesh_; }
const GripperSpec& Gripper::spec() const { return spec_; }

namespace {
constexpr std::uint32_t kGripperRecordVersion = 1;  // bump when the layout below changes
}  // namespace

std::string Gripper::checkpoint() const {
  const Controller& c = *ctrl_;
  dem::ByteWriter w;
  w.value(kGripperRecordVersion);
  w.value<std::uint8_t>(c.started ? 1 : 0);
  w.value(c.time);
  for (const auto* a : {&c.travel, &c.speed, &c.raw, &c.filtered, &c.filtered_particles, &c.filtered_extra})
    for (const double v : *a) w.value(v);
  w.value<std::uint8_t>(c.holding ? 1 : 0);
  w.value(c.hold_start);
  // What the next step reads: F_k, or its parts when the extra reaction has its own filter.
  for (int k = 0; k < 2; ++k) {
    if (c.restored) {
      w.value(c.pending[k]);
      w.value(c.pending_extra[k]);
    } else {
      w.value(c.split_filter() ? c.measure_particles(k) : c.measure(k));
      w.value(c.measure_extra(k));
    }
  }
  return w.bytes();
}

void Gripper::restore(std::string_view bytes, const std::string& source) {
  Controller& c = *ctrl_;
  if (c.sim != nullptr) throw std::logic_error("gripper '" + spec_.name + "': restore before attach");
  dem::ByteReader r(bytes, source + " (gripper '" + spec_.name + "')");
  const auto version = r.value<std::uint32_t>("the gripper record's version");
  if (version != kGripperRecordVersion)
    r.fail("a gripper record of layout " + std::to_string(version) + ", this build reads " +
           std::to_string(kGripperRecordVersion));
  c.started = r.value<std::uint8_t>("the controller") != 0;
  c.time = r.value<double>("the controller");
  for (auto* a : {&c.travel, &c.speed, &c.raw, &c.filtered, &c.filtered_particles, &c.filtered_extra})
    for (double& v : *a) v = r.value<double>("the controller");
  c.holding = r.value<std::uint8_t>("the controller") != 0;
  c.hold_start = r.value<double>("the controller");
  for (int k = 0; k < 2; ++k) {
    c.pending[k] = r.value<double>("the reactions");
    c.pending_extra[k] = r.value<double>("the reactions");
  }
  if (r.remaining() != 0) r.fail("damaged: bytes after the gripper's state");
  c.restored = c.started;
  c.update_poses();
}

}  // namespace stalklab::effectors
