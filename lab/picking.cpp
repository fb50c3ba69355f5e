#include "lab/picking.h"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "lab/shear_test.h"
#include "common/fnv.h"
#include "common/units.h"

namespace stalklab::lab {
namespace {

dem::Vec3 to_vec3(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// A stalk–tool interaction for a tool material that brings none: the paper's stalk–steel values.
dem::InteractionProperties contact_of(const effectors::ToolMaterial& m, const dem::StalkSpec& stalk) {
  return m.stalk_contact ? *m.stalk_contact : stalk.stalk_tool;
}

// True when the tool turns at some time of its motion (scissors, rotary blades): its torque is reported.
bool turns(const effectors::Kinematics& k, double t_end) {
  const double end = std::isfinite(k.end_time()) ? k.end_time() : t_end;
  for (int q = 0; q <= 64; ++q)
    if (k.at(end * q / 64.0).angular_velocity.norm() > 0.0) return true;
  return false;
}

}  // namespace

void PickingSpec::validate() const {
  stalk.validate();
  auto bad = [](const std::string& key, double v, const char* valid) {
    std::ostringstream o;
    o << "picking." << key << " = " << v << " is invalid (valid: " << valid << ")";
    throw std::invalid_argument(o.str());
  };
  if (!(gravity >= 0.0 && std::isfinite(gravity))) bad("gravity", gravity, ">= 0 m/s^2");
  if (!(vine_hold_length > 0.0 && vine_hold_length < 0.5 * stalk.length))
    bad("vine_hold_length", vine_hold_length, "0 < value < half the stalk length");
  if (!(fruit_attach_length > 0.0 && fruit_attach_length < 0.5 * stalk.length))
    bad("fruit_attach_length", fruit_attach_length, "0 < value < half the stalk length");
  if (!(max_time > 0.0 && std::isfinite(max_time))) bad("max_time", max_time, "> 0 s, finite");
  if (!(settle_time >= 0.0 && settle_time < max_time)) bad("settle_time", settle_time, "0 <= value < max_time");
  if (!(observe_after_severance >= 0.0)) bad("observe_after_severance", observe_after_severance, ">= 0 s");
  if (!(local_damping >= 0.0 && local_damping < 1.0)) bad("local_damping", local_damping, "0 <= alpha < 1");
  if (!(dt >= 0.0)) bad("dt", dt, ">= 0 s (0 = automatic)");
  if (curve_points < 10) bad("curve_points", curve_points, ">= 10");
  if (with_fruit) fruit.validate();
  if (gripper) gripper->validate();
  if (gripper_grips_fruit && !(gripper && with_fruit))
    throw std::invalid_argument("picking.gripper.grips_fruit = true needs a gripper and a fruit");
  bool moving = false;
  for (const auto& t : tools) moving = moving || t.kinematics.motion().kind() != effectors::Motion::Kind::kFixed;
  if (!moving) throw std::invalid_argument("picking.tools: no moving tool (a design needs at least one cutter that moves)");
}

namespace {

nlohmann::json vec_json(const Eigen::Vector3d& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

nlohmann::json rigid_json(const geometry::RigidTransform& x) {
  nlohmann::json r = nlohmann::json::array();
  for (int i = 0; i < 3; ++i) r.push_back(vec_json(x.rotation.row(i).transpose()));
  return {{"rotation", r}, {"translation", vec_json(x.translation)}};
}

nlohmann::json tool_material_json(const effectors::ToolMaterial& m) {
  return {{"material", material_json(m.material)},
          {"stalk_contact", m.stalk_contact ? interaction_json(*m.stalk_contact) : nlohmann::json()}};
}

// FNV-1a (common/fnv.h) with Eigen vectors by component, for the fingerprints of a tool's mesh and motion.
struct Fingerprint : Fnv1a {
  using Fnv1a::add;
  void add(const Eigen::Vector3d& v) {
    for (int i = 0; i < 3; ++i) add(v[i]);
  }
};

// The tool's built mesh (vertices and triangles, after validation) and its motion at 257 instants over
// [0, t_end] (pose, velocity, angular velocity): an edited mesh file, generator or motion changes them.
std::string mesh_fingerprint(const geometry::TriangleMesh& mesh) {
  Fingerprint f;
  f.add<std::uint64_t>(mesh.vertices().size());
  for (const auto& v : mesh.vertices()) f.add(v);
  f.add<std::uint64_t>(mesh.triangles().size());
  for (const auto& t : mesh.triangles())
    for (int c = 0; c < 3; ++c) f.add<std::int64_t>(t[c]);
  return hash_text(f.h);
}

std::string motion_fingerprint(const effectors::Kinematics& k, double t_end) {
  Fingerprint f;
  for (int q = 0; q <= 256; ++q) {
    const effectors::Pose p = k.at(t_end * q / 256.0);
    for (int i = 0; i < 3; ++i) f.add(Eigen::Vector3d(p.world_from_tool.rotation.col(i)));
    f.add(p.world_from_tool.translation);
    f.add(p.velocity);
    f.add(p.angular_velocity);
  }
  f.add(k.end_time());
  return hash_text(f.h);
}

}  // namespace

nlohmann::json PickingSpec::settings_json() const {
  using nlohmann::json;
  json j;
  j["name"] = name;
  j["stalk"] = stalk_settings_json(stalk);
  j["bond_torque_feedback"] = bond_torque_feedback;
  j["gravity"] = gravity;
  j["vine_hold_length"] = vine_hold_length;
  j["with_fruit"] = with_fruit;
  j["fruit"] = {{"mass", fruit.mass},
                {"semi_axes", vec_json(fruit.semi_axes)},
                {"attach_stiffness", fruit.attach_stiffness},
                {"attach_damping_ratio", fruit.attach_damping_ratio},
                {"substep", fruit.substep},
                {"friction", fruit.friction},
                {"restitution", fruit.restitution},
                {"contact_stiffness", fruit.contact_stiffness},
                {"contact_damping_ratio", fruit.contact_damping_ratio}};
  j["fruit_attach_length"] = fruit_attach_length;
  j["settle_time"] = settle_time;
  if (gripper) {
    const effectors::GripperSpec& g = *gripper;
    j["gripper"] = {{"name", g.name},
                    {"centre", vec_json(g.centre)},
                    {"closing_axis", vec_json(g.closing_axis)},
                    {"stalk_axis", vec_json(g.stalk_axis)},
                    {"pad_size", vec_json(g.pad_size)},
                    {"opening", g.opening},
                    {"close_speed", g.close_speed},
                    {"force_limit", g.force_limit},
                    {"delay", g.delay},
                    {"release_time", std::isfinite(g.release_time) ? json(g.release_time) : json("never")},
                    {"gain", g.gain},
                    {"filter_time", g.filter_time},
                    {"drive", g.drive == effectors::FingerDrive::kMirrored ? "mirrored" : "independent"},
                    {"material", tool_material_json(g.material)}};
  } else {
    j["gripper"] = nullptr;
  }
  j["gripper_grips_fruit"] = gripper_grips_fruit;
  json tl = json::array();
  for (const effectors::ToolSpec& t : tools) {
    const effectors::Tool built = effectors::build_tool(t);
    const effectors::Kinematics& k = t.kinematics;
    tl.push_back({{"name", t.name},
                  {"material", tool_material_json(t.material)},
                  {"mesh", std::holds_alternative<effectors::MeshFile>(t.mesh)
                               ? "file " + std::get<effectors::MeshFile>(t.mesh).path.filename().string()
                               : effectors::mesh_generator_name(std::get<effectors::MeshGenerator>(t.mesh))},
                  {"mesh_fingerprint", mesh_fingerprint(*built.mesh)},
                  {"tool_from_mesh", rigid_json(t.tool_from_mesh)},
                  {"reference_point", vec_json(t.reference_point)},
                  {"motion", k.motion().kind_name()},
                  {"start", rigid_json(k.start())},
                  {"time_scale", k.time_scale()},
                  {"travel_direction", vec_json(k.travel_direction())},
                  {"motion_fingerprint", motion_fingerprint(k, max_time)}});
  }
  j["tools"] = tl;
  j["max_time"] = max_time;
  j["observe_after_severance"] = observe_after_severance;
  j["local_damping"] = local_damping;
  j["dt"] = dt;
  j["curve_points"] = curve_points;
  j["severance"] = {{"min_piece_fraction", severance.min_piece_fraction}, {"min_gap", severance.min_gap}};
  return j;
}

int lead_tool(const PickingSpec& spec) {
  for (std::size_t k = 0; k < spec.tools.size(); ++k)
    if (spec.tools[k].kinematics.motion().kind() != effectors::Motion::Kind::kFixed) return static_cast<int>(k);
  throw std::invalid_argument("picking.tools: no moving tool");
}

double lead_travel(const PickingSpec& spec, double t) {
  const effectors::Kinematics& lead = spec.tools[lead_tool(spec)].kinematics;
  Eigen::Vector3d dir;
  if (lead.motion().first_linear_direction(lead.start(), dir)) return lead.travel(t);
  const Eigen::Vector3d p0(lead.start().translation.x(), 0.0, 0.0);
  const Eigen::Vector3d p_tool = lead.start().inverse().apply_point(p0);
  return (lead.at(t).world_from_tool.apply_point(p_tool) - p0).norm();
}

dem::StalkSpec coarsened_stalk(const dem::StalkSpec& stalk, double particle_radius) {
  if (!(particle_radius > 0.0)) throw std::invalid_argument("coarsened_stalk: particle radius must be > 0");
  dem::StalkSpec s = stalk;
  const double f = particle_radius / stalk.particle_radius;
  s.particle_radius = particle_radius;
  s.fine_radius *= f;
  if (s.bond.radius > 0.0) s.bond.radius *= f;
  s.bond.normal_stiffness /= f;
  s.bond.shear_stiffness /= f;
  return s;
}

PickingLayout picking_layout(const dem::StalkSpec& stalk) {
  PickingLayout l;
  l.length = stalk.length;
  l.radius = 0.5 * stalk.diameter;
  l.grip_x = 0.2 * stalk.length;
  l.cut_x = 0.45 * stalk.length;
  return l;
}

namespace {

// The fruit's weight is ramped onto its particles over the first two thirds of settle_time and held at full load
// for the last third, so that the local damping takes out what the ramp set ringing before the fruit body is
// placed on the stretched stalk.
constexpr double kSettleRampFraction = 2.0 / 3.0;

// The share of the fruit's weight that the settling load carries at time t [s]: 0 to 1 over the ramp, then 1.
double settle_ramp(double t, double settle_time) { return std::min(1.0, t / (kSettleRampFraction * settle_time)); }

// The spec's stalk with one contact material per tool and then one for the gripper (contact stiffness, friction):
// tool k gets extra_tool_materials[k], the gripper the last one.
dem::StalkModel build_picking_stalk(const PickingSpec& spec) {
  dem::StalkSpec st = spec.stalk;
  for (const auto& t : spec.tools) st.extra_tools.push_back({t.material.material, contact_of(t.material, spec.stalk)});
  if (spec.gripper) st.extra_tools.push_back({spec.gripper->material.material, contact_of(spec.gripper->material, spec.stalk)});
  return dem::build_stalk(st);
}

// A checkpoint's time step is the run's as it was chosen, not chosen anew.
dem::SimulationSettings picking_settings(const PickingSpec& spec, const Checkpoint* from) {
  dem::SimulationSettings set;
  set.dt = from ? from->record.dt : spec.dt;
  set.gravity = {-spec.gravity, 0.0, 0.0};
  set.local_damping = spec.local_damping;
  set.bond_torque_feedback = spec.bond_torque_feedback;
  return set;
}

constexpr const char* kPickProtocol = "picking";

// One picking run: the stalk's simulation with the vine holder, the tools, the gripper and the fruit, and the
// result it fills. Its steps, in order: the constructor sets the scene up, start() takes the first sample (or
// resume() puts a checkpoint's run back), advance() runs the step loop, summarise() post-processes and hands the
// result over. Couplings refer to its simulation, so the object stays where it was built.
class PickingRun {
 public:
  // Setup. Reads the spec (validated): builds the stalk and its simulation, holds the vine end, adds the tools and
  // the gripper, picks the particles the fruit is bonded to. Writes the result's counts, tools and set values.
  // With `from` (a checkpoint read from `source`): refuses one of other settings (`settings`, the spec's
  // settings_json) or of another stalk model, starts the simulation from its State and the gripper's controller
  // from its state; resume() does the rest. `policy` says when advance() writes checkpoints.
  PickingRun(const PickingSpec& spec, const PickingObserver& observer, const CheckpointPolicy& policy = {},
             nlohmann::json settings = {}, Checkpoint* from = nullptr, std::string source = {})
      : spec_(spec),
        observer_(observer),
        policy_(policy),
        settings_(std::move(settings)),
        source_(std::move(source)),
        t0_(std::chrono::steady_clock::now()),
        stalk_(build_picking_stalk(spec)),
        fingerprint_(model_fingerprint(*stalk_.model)),
        sim_(stalk_.model, picking_settings(spec, from), starting_state(from)),
        s_(sim_.state()),
        n_(sim_.model().n_particles()) {
    res_.particles = stalk_.stats.particles;
    res_.bonds = stalk_.stats.bonds;
    res_.stalk = stalk_.stats;
    // From the formation positions (a resumed State has moved on from them).
    double x_lo = std::numeric_limits<double>::max(), x_hi = -x_lo;
    for (const dem::Vec3& x : sim_.model().initial_position) {
      x_lo = std::min(x_lo, x.x);
      x_hi = std::max(x_hi, x.x);
    }
    hold_vine(x_hi);
    add_tools();
    if (from) decode_recorder(from->record.recorder);
    add_gripper();
    if (spec_.with_fruit) find_fruit_particles(x_lo);
  }
  PickingRun(const PickingRun&) = delete;
  PickingRun& operator=(const PickingRun&) = delete;

  // Places the fruit at once when it does not settle, initialises the simulation, takes the sample at t = 0.
  // Writes dt, threads and the step counts.
  void start() {
    if (spec_.with_fruit && spec_.settle_time <= 0.0) place_fruit();
    sim_.initialize();
    res_.dt = sim_.dt();
    res_.threads = omp_get_max_threads();
    steps_max_ = static_cast<std::int64_t>(std::ceil(spec_.max_time / sim_.dt()));
    sample_every_ = std::max<std::int64_t>(1, steps_max_ / spec_.curve_points);
    progress_every_ = std::max<std::int64_t>(1, steps_max_ / 100);
    sample(s_.time);
  }

  // In place of start(): the run of the checkpoint `record` (the one the constructor was given) as it was after
  // its last step: the work and break log so far, the fruit with its Bullet state when it had been placed, the
  // simulation initialised on the checkpoint's forces; advance() continues with the next step.
  void resume(const CheckpointRecord& record) {
    restore_outputs(sim_, record, source_);
    if (fruit_placed_) place_fruit(/*restore=*/true);
    sim_.initialize();
    res_.dt = sim_.dt();
    res_.threads = omp_get_max_threads();
    steps_max_ = static_cast<std::int64_t>(std::ceil(spec_.max_time / sim_.dt()));
    sample_every_ = std::max<std::int64_t>(1, steps_max_ / spec_.curve_points);
    progress_every_ = std::max<std::int64_t>(1, steps_max_ / 100);
    if (next_step_ < 1 || next_step_ >= steps_max_)
      throw CheckpointError(source_ + ": a checkpoint at step " + std::to_string(next_step_) +
                            " does not lie inside this run of " + std::to_string(steps_max_) + " steps");
    res_.resumed_from_step = next_step_;
    earlier_wall_s_ = record.wall_s;
  }

  // The step loop: before each step the settling load or, at settle_time, the fruit's placement; after it the
  // sample when one is due, then the observer. Ends observe_after_severance after severance or at max_time and
  // samples the last state. Writes the curve and the running figures (sample) and the step count.
  void advance() {
    std::int64_t step = next_step_;
    auto last_write = std::chrono::steady_clock::now();
    for (; step < steps_max_; ++step) {
      if (spec_.with_fruit && !fruit_) {
        if (s_.time >= spec_.settle_time) place_fruit();
        else settle_load(s_.time + sim_.dt());
      }
      sim_.step();
      const double t = s_.time;
      if ((step + 1) % sample_every_ == 0) sample(t);
      const bool done = res_.severed && t >= res_.time_at_severance + spec_.observe_after_severance;
      const bool last = done || step + 1 == steps_max_;
      if (observer_.step) observe_step(t, last);
      if (observer_.progress && (step + 1) % progress_every_ == 0) report_progress(step + 1, t);
      if (done) {
        ++step;
        break;
      }
      // A checkpoint after a step's records, never after the last step (the run's outputs follow at once).
      if (policy_.enabled() && step + 1 < steps_max_) {
        const auto now = std::chrono::steady_clock::now();
        const bool by_steps = policy_.every_steps > 0 && (step + 1) % policy_.every_steps == 0;
        const bool by_time =
            policy_.every_s > 0.0 && std::chrono::duration<double>(now - last_write).count() >= policy_.every_s;
        const int stop = policy_.stop ? policy_.stop->load(std::memory_order_relaxed) : 0;
        if (by_steps || by_time || stop != 0) {
          write_checkpoint_after(step + 1);
          last_write = std::chrono::steady_clock::now();
          if (stop != 0) throw RunInterrupted(step + 1, stop);
          if (policy_.after_write && policy_.after_write(step + 1)) throw RunInterrupted(step + 1);
        }
      }
    }
    if (res_.curve.back().time < s_.time) sample(s_.time);
    res_.steps = step;
  }

  // Post-processing of the finished run: the tools' work, the grip's mean, held or dropped, the breaks and the
  // crush zone, from the curve and the simulation. Hands the result over; the run is spent.
  PickingResult summarise() {
    res_.neighbor_rebuilds = sim_.neighbor_rebuilds();
    res_.end_time = s_.time;
    for (std::size_t k = 0; k < tools_.size(); ++k) {
      res_.tools[k].work = sim_.mesh_work(body_[k]);
      if (res_.tools[k].moving) res_.tool_work_total += res_.tools[k].work;
      if (res_.tools[k].rotary) res_.peak_torque = std::max(res_.peak_torque, res_.tools[k].peak_torque);
    }
    if (!res_.severed) res_.energy = res_.tool_work_total;
    if (grip_n_ > 0) res_.grip_force_mean = grip_sum_ / grip_n_;
    if (res_.severed && fruit_) judge_fruit();
    summarise_breaks();
    res_.state_hash = sim_.state_hash();
    res_.wall_s = wall_s();
    return std::move(res_);
  }

 private:
  // The vine end is held: the particles within vine_hold_length of x_hi [m] keep their (zero) velocity.
  void hold_vine(double x_hi) {
    const std::vector<dem::Vec3>& formed = sim_.model().initial_position;  // as x_hi (a resumed State moved on)
    for (int i = 0; i < n_; ++i)
      if (formed[i].x > x_hi - spec_.vine_hold_length) {
        s_.fixed[i] = 1;
        vine_.push_back(i);
      }
    res_.vine_fixed = static_cast<int>(vine_.size());
  }

  // One mesh body per tool, with its result entry (moving, rotary); the first moving one leads.
  void add_tools() {
    for (std::size_t k = 0; k < spec_.tools.size(); ++k) {
      tools_.push_back(effectors::build_tool(spec_.tools[k]));
      body_.push_back(
          sim_.add_mesh_body(effectors::to_mesh_body(tools_.back(), stalk_.extra_tool_materials[k], spec_.max_time)));
      PickingToolResult tr;
      tr.name = spec_.tools[k].name;
      tr.moving = spec_.tools[k].kinematics.motion().kind() != effectors::Motion::Kind::kFixed;
      tr.rotary = turns(spec_.tools[k].kinematics, spec_.max_time);
      if (tr.moving && res_.lead_tool < 0) res_.lead_tool = static_cast<int>(k);
      res_.tools.push_back(tr);
    }
  }

  // The gripper (effectors/gripper.h: a mesh body per finger) with the last extra tool material; its set force.
  // A resumed run's controller is put back before the pads are added (the engine reads their pose then).
  void add_gripper() {
    if (!spec_.gripper) return;
    gripper_ = std::make_unique<effectors::Gripper>(*spec_.gripper);
    if (!gripper_record_.empty()) gripper_->restore(gripper_record_, source_);
    gripper_->attach(sim_, stalk_.extra_tool_materials.back());
    res_.grip_force_set = spec_.gripper->force_limit;
  }

  // The particles within fruit_attach_length of the fruit end x_lo [m], which the fruit is bonded to; its weight.
  // From the formation positions, as x_lo: a resumed State has moved on from them (the set is the run's, not the
  // checkpoint's).
  void find_fruit_particles(double x_lo) {
    const std::vector<dem::Vec3>& formed = sim_.model().initial_position;
    for (int i = 0; i < n_; ++i)
      if (formed[i].x < x_lo + spec_.fruit_attach_length) attached_.push_back(i);
    if (attached_.empty()) throw std::invalid_argument("picking.fruit_attach_length: no particle near the fruit end");
    res_.attached = static_cast<int>(attached_.size());
    res_.fruit_weight = spec_.fruit.mass * spec_.gravity;
  }

  // [m] Where the fruit's centre sits with its surface touching the stalk end as the particles are now.
  Eigen::Vector3d fruit_centre_now() const {
    const dem::Model& model = sim_.model();
    double lo = std::numeric_limits<double>::max();
    for (int i = 0; i < n_; ++i) lo = std::min(lo, s_.position[i].x - model.radius[i]);
    return Eigen::Vector3d(lo - spec_.fruit.semi_axes.x(), 0.0, 0.0);
  }

  // The fruit body in place of the settling load (cleared): at rest on anchors at the attached particles as they
  // are now, bonded with the bonds' normal stiffness unless the spec gives one; with the gripper's pads as
  // kinematic meshes when they grip the fruit. Writes fruit_ and fruit_x0_. `restore`: the fruit of a resumed
  // run, its state (anchors, Bullet's) from the checkpoint.
  void place_fruit(bool restore = false) {
    effectors::FruitSpec f = spec_.fruit;
    f.gravity = Eigen::Vector3d(-spec_.gravity, 0.0, 0.0);
    f.world_from_fruit = geometry::RigidTransform::from_translation(restore ? fruit_x0_ : fruit_centre_now());
    if (!(f.attach_stiffness > 0.0))
      f.attach_stiffness = spec_.stalk.bond.normal_stiffness * units::kPi * spec_.stalk.bond.radius *
                           spec_.stalk.bond.radius;
    fruit_ = std::make_shared<effectors::FruitBody>(f);
    if (!restore) {
      for (int i : attached_) s_.external_force[i] = dem::Vec3{};
      fruit_->attach_particles(attached_, s_);
      fruit_x0_ = fruit_->position();
    }
    if (gripper_ && spec_.gripper_grips_fruit) {
      std::vector<int> pad_index;
      for (int finger = 0; finger < 2; ++finger) {
        const int b = gripper_->body(finger);
        pad_index.push_back(fruit_->add_kinematic_mesh(gripper_->pad_mesh(),
                                                       [&sim = sim_, b](double) { return sim.mesh_motion(b); }));
      }
      // The pads' force from the fruit is Bullet's, a mean over each Bullet step from a contact of damping
      // c = 2 zeta sqrt(k m) (effectors/fruit.h): it gets its own filter, resolved by that step
      // (effectors/gripper.h, "Extra reaction").
      effectors::FruitBody* fp = fruit_.get();
      const double damping = 2.0 * f.contact_damping_ratio * std::sqrt(f.contact_stiffness * f.mass);
      gripper_->set_extra_reaction([fp, pad_index](int finger) { return fp->contact_force(pad_index[finger]); },
                                   effectors::extra_reaction_filter_time(spec_.gripper->effective_gain(), damping,
                                                                         f.substep));
    }
    if (restore) fruit_->restore(fruit_record_, source_);
    sim_.add_coupling(fruit_);
    fruit_placed_ = true;
  }

  // The settling load at time t [s]: the ramp's share of the fruit's weight, spread over the attached particles.
  void settle_load(double t) {
    const double ramp = settle_ramp(t, spec_.settle_time);
    const dem::Vec3 f{-ramp * res_.fruit_weight / static_cast<double>(attached_.size()), 0.0, 0.0};
    for (int i : attached_) s_.external_force[i] = f;
  }

  // One sample of the state at time t [s], appended to the curve. Updates the tools' peaks, the grip's hold, slip
  // and running mean, severance (time, travel, energy, the fruit's drop then) and the cut's peaks.
  void sample(double t) {
    PickingSample p;
    p.time = t;
    p.travel = lead_travel(spec_, t);
    sample_tools(t, p);
    dem::Vec3 vf;
    for (int i : vine_) vf += s_.force[i];
    p.vine_force = norm(vf);
    if (spec_.with_fruit && !fruit_) {
      p.fruit_force = res_.fruit_weight * settle_ramp(t, spec_.settle_time);  // the settling load
    } else if (fruit_) {
      p.fruit_force = fruit_->stalk_force().norm();
      p.fruit_drop = fruit_x0_.x() - fruit_->position().x();
      p.fruit_support = fruit_->stalk_force().x();
      for (int k = 0; k < fruit_->n_kinematic_meshes(); ++k) p.fruit_support += fruit_->kinematic_body_force_on(k).x();
    }
    if (gripper_) sample_grip(p);
    p.broken = static_cast<int>(sim_.breaks().size());
    const bool cutting = !res_.severed;  // this sample is part of the cut (up to and including severance)
    const Severance sev = detect_severance(sim_, spec_.severance);
    p.pieces = sev.pieces;
    if (sev.severed() && !res_.severed) {
      res_.severed = true;
      res_.time_at_severance = t;
      res_.travel_at_severance = p.travel;
      drop_at_severance_ = p.fruit_drop;
      res_.energy = p.work;
    }
    if (cutting && p.cut_force > res_.peak_force) {
      res_.peak_force = p.cut_force;
      res_.travel_at_peak = p.travel;
    }
    if (!cutting) res_.peak_force_after_severance = std::max(res_.peak_force_after_severance, p.cut_force);
    res_.peak_fruit_force = std::max(res_.peak_fruit_force, p.fruit_force);
    res_.peak_vine_force = std::max(res_.peak_vine_force, p.vine_force);
    res_.curve.push_back(p);
  }

  // The sample's cut force, torque and work over the tools at time t [s]; each tool's peaks.
  void sample_tools(double t, PickingSample& p) {
    for (std::size_t k = 0; k < tools_.size(); ++k) {
      PickingToolResult& tr = res_.tools[k];
      const double f = norm(sim_.mesh_force(body_[k]));
      tr.peak_force = std::max(tr.peak_force, f);
      if (tr.moving) p.cut_force = std::max(p.cut_force, f);
      if (tr.rotary) {
        const double tq = norm(sim_.mesh_torque(body_[k], to_vec3(effectors::reference_point_world(tools_[k], t))));
        tr.peak_torque = std::max(tr.peak_torque, tq);
        p.torque = std::max(p.torque, tq);
      }
      if (tr.moving) p.work += sim_.mesh_work(body_[k]);
    }
  }

  // The sample's grip force and, once the grip holds, its slip: the gripped section (the particles between the
  // pads when it first holds) against its position then. The hold's start, the largest slip, the running mean.
  void sample_grip(PickingSample& p) {
    p.grip_force = gripper_->grip_force();
    if (!gripper_->holding()) return;
    if (gripped_.empty()) {
      const double half = 0.5 * spec_.gripper->pad_size.x();
      for (int i = 0; i < n_; ++i)
        if (std::abs(s_.position[i].x - spec_.gripper->centre.x()) < half) gripped_.push_back(i);
      gripped_x0_ = mean_x(gripped_);
      res_.grip_hold_time = gripper_->hold_start_time();
    }
    p.slip = mean_x(gripped_) - gripped_x0_;
    res_.slip_max = std::max(res_.slip_max, std::abs(p.slip));
    grip_sum_ += p.grip_force;
    ++grip_n_;
  }

  double mean_x(const std::vector<int>& idx) const {  // [m] of those particles; 0 for none
    double m = 0.0;
    for (int i : idx) m += s_.position[i].x;
    return idx.empty() ? 0.0 : m / static_cast<double>(idx.size());
  }

  // The observer's view after the step that reached time t [s]: the lead travel, the fruit (while it settles,
  // where it will be placed).
  void observe_step(double t, bool last) const {
    PickingStepInfo info;
    info.time = t;
    info.travel = lead_travel(spec_, t);
    if (spec_.with_fruit) {
      info.has_fruit = true;
      info.fruit_centre = fruit_ ? fruit_->position() : fruit_centre_now();
      info.fruit_semi_axes = spec_.fruit.semi_axes;
    }
    observer_.step(sim_, info, last);
  }

  // The running result for the observer's progress after steps_done steps, at time t [s].
  void report_progress(std::int64_t steps_done, double t) {
    res_.steps = steps_done;
    res_.broken_bonds = static_cast<int>(sim_.breaks().size());
    res_.wall_s = wall_s();
    observer_.progress(std::min(1.0, t / spec_.max_time), res_);
  }

  // Held or dropped (lab/picking.h): the largest support over the second half of the window after severance
  // against half the fruit's weight; the mean support over the whole window and the fall beside it.
  void judge_fruit() {
    const double T = s_.time - res_.time_at_severance;
    res_.observed_after_severance = T;
    res_.fruit_fall = res_.curve.back().fruit_drop - drop_at_severance_;
    double sum = 0.0;
    int k = 0, late = 0;
    const double half = res_.time_at_severance + 0.5 * T;
    for (const auto& p : res_.curve) {
      if (p.time <= res_.time_at_severance) continue;
      sum += p.fruit_support;
      ++k;
      if (p.time >= half) {
        res_.fruit_support_late_max = late == 0 ? p.fruit_support : std::max(res_.fruit_support_late_max, p.fruit_support);
        ++late;
      }
    }
    res_.fruit_support_mean = k > 0 ? sum / k : 0.0;
    if (T > 0.0 && late > 0 && res_.fruit_weight > 0.0)
      res_.fruit_held = res_.fruit_support_late_max >= 0.5 * res_.fruit_weight;
  }

  // The breaks by mode and the crush zone, that of the cut: breaks within two stalk diameters of the median break.
  // Breaks further away (the stalk bent over a clamp: the vine holder, the gripper's pad edge) are counted apart.
  void summarise_breaks() {
    for (const auto& b : sim_.breaks()) ++res_.broken_by_mode[dem::to_string(b.mode)];
    res_.broken_bonds = static_cast<int>(sim_.breaks().size());
    res_.breaks = sim_.breaks();
    if (res_.breaks.empty()) return;
    std::vector<double> xs;
    for (const auto& b : res_.breaks) xs.push_back(b.position.x);
    std::nth_element(xs.begin(), xs.begin() + static_cast<std::ptrdiff_t>(xs.size() / 2), xs.end());
    const double median = xs[xs.size() / 2];
    std::vector<dem::BreakEvent> near;
    for (const auto& b : res_.breaks)
      if (std::abs(b.position.x - median) <= 2.0 * spec_.stalk.diameter) near.push_back(b);
    res_.cut_position = median;
    res_.broken_away_from_cut = static_cast<int>(res_.breaks.size() - near.size());
    res_.crush_zone_width = crush_zone_width(near);
  }

  double wall_s() const {  // [s] since the run began, with the time spent before a checkpoint it continues
    return earlier_wall_s_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  }

  // ---- checkpoints ----

  // The State the simulation starts from: the formation's, or a checkpoint's once its settings and stalk model
  // are those of this run.
  dem::State starting_state(Checkpoint* from) const {
    if (!from) return dem::State::initial(*stalk_.model);
    check_checkpoint_matches(from->record, kPickProtocol, settings_, fingerprint_, source_);
    return std::move(from->state);
  }

  // Writes the checkpoint of the run after `steps_done` steps (advance()).
  void write_checkpoint_after(std::int64_t steps_done) {
    CheckpointRecord c = capture_outputs(sim_);
    c.protocol = kPickProtocol;
    c.settings = settings_;
    c.model_fingerprint = fingerprint_;
    c.stroke.step = steps_done;
    c.wall_s = wall_s();
    c.recorder = encode_recorder(steps_done);
    write_checkpoint(policy_.dir, c, sim_.state());
  }

  // The run's own state beside the engine's: the step count, the curve and the running figures, the grip's
  // tracker, the fruit (effectors::FruitBody::checkpoint, with Bullet's state) and the gripper's controller.
  std::string encode_recorder(std::int64_t steps_done) const {
    dem::ByteWriter w;
    w.value(steps_done);
    w.value<std::uint64_t>(res_.curve.size());
    for (const PickingSample& p : res_.curve) {
      for (const double v : {p.time, p.travel, p.cut_force, p.torque, p.work, p.grip_force, p.fruit_force, p.vine_force,
                             p.fruit_drop, p.fruit_support, p.slip})
        w.value(v);
      w.value<std::int32_t>(p.broken);
      w.value<std::int32_t>(p.pieces);
    }
    w.value<std::uint64_t>(res_.tools.size());
    for (const PickingToolResult& t : res_.tools) {
      w.value(t.peak_force);
      w.value(t.peak_torque);
    }
    for (const double v : {res_.peak_force, res_.travel_at_peak, res_.energy, res_.peak_force_after_severance,
                           res_.time_at_severance, res_.travel_at_severance, res_.peak_fruit_force,
                           res_.peak_vine_force, res_.grip_hold_time, res_.slip_max})
      w.value(v);
    w.value<std::uint8_t>(res_.severed ? 1 : 0);
    w.vector(gripped_);
    w.value(gripped_x0_);
    w.value(grip_sum_);
    w.value<std::int32_t>(grip_n_);
    w.value(drop_at_severance_);
    w.value<std::uint8_t>(fruit_ ? 1 : 0);
    for (int i = 0; i < 3; ++i) w.value(fruit_x0_[i]);
    w.string(fruit_ ? fruit_->checkpoint() : std::string());
    w.string(gripper_ ? gripper_->checkpoint() : std::string());
    return w.bytes();
  }

  void decode_recorder(const std::string& bytes) {
    dem::ByteReader r(bytes, source_ + " (picking recorder)");
    next_step_ = r.value<std::int64_t>("the step count");
    const auto n = r.value<std::uint64_t>("the curve size");
    if (n > r.remaining()) r.fail("damaged: a curve of " + std::to_string(n) + " samples");
    res_.curve.resize(static_cast<std::size_t>(n));
    for (PickingSample& p : res_.curve) {
      for (double* v : {&p.time, &p.travel, &p.cut_force, &p.torque, &p.work, &p.grip_force, &p.fruit_force,
                        &p.vine_force, &p.fruit_drop, &p.fruit_support, &p.slip})
        *v = r.value<double>("a sample");
      p.broken = r.value<std::int32_t>("a sample");
      p.pieces = r.value<std::int32_t>("a sample");
    }
    if (r.value<std::uint64_t>("the tool count") != res_.tools.size()) r.fail("damaged: another number of tools");
    for (PickingToolResult& t : res_.tools) {
      t.peak_force = r.value<double>("a tool's peaks");
      t.peak_torque = r.value<double>("a tool's peaks");
    }
    for (double* v : {&res_.peak_force, &res_.travel_at_peak, &res_.energy, &res_.peak_force_after_severance,
                      &res_.time_at_severance, &res_.travel_at_severance, &res_.peak_fruit_force,
                      &res_.peak_vine_force, &res_.grip_hold_time, &res_.slip_max})
      *v = r.value<double>("the running figures");
    res_.severed = r.value<std::uint8_t>("the running figures") != 0;
    gripped_ = r.vector<int>("the gripped section");
    gripped_x0_ = r.value<double>("the gripped section");
    grip_sum_ = r.value<double>("the grip's mean");
    grip_n_ = r.value<std::int32_t>("the grip's mean");
    drop_at_severance_ = r.value<double>("the drop at severance");
    fruit_placed_ = r.value<std::uint8_t>("the fruit") != 0;
    for (int i = 0; i < 3; ++i) fruit_x0_[i] = r.value<double>("the fruit's start");
    fruit_record_ = r.string("the fruit");
    gripper_record_ = r.string("the gripper");
    if (fruit_placed_ != !fruit_record_.empty() || gripper_record_.empty() != !spec_.gripper)
      r.fail("damaged: the fruit or gripper records disagree with the run");
    if (r.remaining() != 0) r.fail("damaged: bytes after the recorder");
  }

  const PickingSpec& spec_;
  const PickingObserver& observer_;
  const CheckpointPolicy policy_;
  const nlohmann::json settings_;              // spec_.settings_json() when checkpoints are written or read
  const std::string source_;                   // the checkpoint file a resumed run continues, for messages
  const std::chrono::steady_clock::time_point t0_;
  const dem::StalkModel stalk_;
  const std::uint64_t fingerprint_;            // model_fingerprint of the stalk's model
  dem::Simulation sim_;
  dem::State& s_;
  const int n_;                                // particles
  PickingResult res_;

  std::vector<int> vine_;                      // particles held at the vine end
  std::vector<effectors::Tool> tools_;         // as spec_.tools
  std::vector<int> body_;                      // the simulation's mesh body of each tool
  std::unique_ptr<effectors::Gripper> gripper_;
  std::vector<int> attached_;                  // particles bonded to the fruit
  std::shared_ptr<effectors::FruitBody> fruit_;  // empty while the fruit settles
  Eigen::Vector3d fruit_x0_ = Eigen::Vector3d::Zero();  // [m] the fruit's centre when placed

  std::int64_t steps_max_ = 0, sample_every_ = 1, progress_every_ = 1;
  std::vector<int> gripped_;                   // particles between the pads when the grip first holds
  double gripped_x0_ = 0.0;                    // [m] their mean x then
  double grip_sum_ = 0.0;                      // [N] grip force summed over the samples while holding
  int grip_n_ = 0;                             //     and their number
  double drop_at_severance_ = 0.0;             // [m] the fruit's drop at the severance sample

  // A resumed run: where advance() starts, the wall time before the checkpoint, the parts of the checkpoint that
  // are put back when their objects are built.
  std::int64_t next_step_ = 0;
  double earlier_wall_s_ = 0.0;
  bool fruit_placed_ = false;                  // the fruit body has been placed (or, resuming, had been)
  std::string fruit_record_, gripper_record_;
};

// The run of a spec whose cutting zone is placed (run_picking's work after with_cutting_zone_placed).
PickingResult run_placed(const PickingSpec& spec, const PickingObserver& observer, const RunCheckpoints& checkpoints) {
  const bool resuming = !checkpoints.resume.empty();
  nlohmann::json settings;
  if (resuming || checkpoints.policy.enabled()) settings = spec.settings_json();
  if (!resuming) {
    PickingRun run(spec, observer, checkpoints.policy, std::move(settings));
    run.start();
    run.advance();
    return run.summarise();
  }
  Checkpoint from = read_checkpoint(checkpoints.resume);
  PickingRun run(spec, observer, checkpoints.policy, std::move(settings), &from,
                 (checkpoints.resume / kCheckpointFile).string());
  run.resume(from.record);
  run.advance();
  return run.summarise();
}

}  // namespace

PickingSpec with_cutting_zone_placed(const PickingSpec& spec, ZonePlacement& placement) {
  PickingSpec s = spec;
  std::vector<effectors::Tool> tools;
  if (spec.stalk.has_fine_zone() && spec.stalk.fine_zone_cutting_only && spec.stalk.fine_centre < 0.0)
    for (const effectors::ToolSpec& t : spec.tools) tools.push_back(effectors::build_tool(t));
  s.stalk = place_cutting_zone(spec.stalk, tools, spec.max_time, placement);
  return s;
}

PickingResult run_picking(const PickingSpec& given, const PickingObserver& observer,
                          const RunCheckpoints& checkpoints) {
  given.validate();
  ZonePlacement zone;
  const PickingSpec spec = with_cutting_zone_placed(given, zone);
  PickingResult r = run_placed(spec, observer, checkpoints);
  r.zone = zone;
  return r;
}

nlohmann::json PickingResult::summary(const PickingSpec& spec) const {
  using nlohmann::json;
  auto opt = [](bool has, double v) { return has ? json(v) : json(nullptr); };
  json j;
  j["test"] = "picking";
  j["status"] = "ok";  // a run that went unstable writes "unstable" and no metric (apps/protocol_output.h)
  j["design"] = spec.name;
  j["description"] = spec.description;
  j["design_file"] = spec.source.empty() ? json(nullptr) : json(spec.source);
  j["severed"] = severed;
  j["time_at_severance_s"] = opt(severed, time_at_severance);
  j["travel_at_severance_m"] = opt(severed, travel_at_severance);
  j["peak_cutting_force_N"] = peak_force;
  j["travel_at_peak_force_m"] = travel_at_peak;
  j["cutting_energy_J"] = energy;
  j["tool_work_total_J"] = tool_work_total;
  j["peak_force_after_severance_N"] = opt(severed, peak_force_after_severance);
  j["broken_bonds"] = broken_bonds;
  json modes = json::object();
  for (const char* m : {"tension", "shear", "bending", "torsion"}) modes[m] = 0;
  for (const auto& [mode, k] : broken_by_mode) modes[mode] = k;
  j["broken_bonds_by_mode"] = modes;
  j["crush_zone_width_m"] = crush_zone_width;
  j["cut_position_m"] = breaks.empty() ? json(nullptr) : json(cut_position);
  j["broken_bonds_away_from_cut"] = broken_away_from_cut;
  j["peak_tool_torque_N_m"] = opt(peak_torque >= 0.0, peak_torque);
  j["peak_fruit_end_force_N"] = opt(spec.with_fruit, peak_fruit_force);
  j["peak_vine_end_force_N"] = peak_vine_force;
  j["fruit_weight_N"] = fruit_weight;
  const bool grip = spec.gripper.has_value();
  j["grip_force_set_N"] = opt(grip, grip_force_set);
  j["grip_force_mean_N"] = opt(grip && grip_hold_time >= 0.0, grip_force_mean);
  j["grip_force_relative_error"] =
      opt(grip && grip_hold_time >= 0.0, grip_force_set > 0.0 ? (grip_force_mean - grip_force_set) / grip_force_set : 0.0);
  j["grip_hold_time_s"] = opt(grip && grip_hold_time >= 0.0, grip_hold_time);
  j["grip_slip_max_m"] = opt(grip, slip_max);
  j["fruit_held"] = fruit_held ? json(*fruit_held) : json(nullptr);
  j["fruit_support_mean_after_severance_N"] = opt(fruit_held.has_value(), fruit_support_mean);
  j["fruit_support_late_max_N"] = opt(fruit_held.has_value(), fruit_support_late_max);
  j["fruit_fall_after_severance_m"] = opt(fruit_held.has_value(), fruit_fall);
  j["settle_time_s"] = spec.with_fruit ? json(spec.settle_time) : json(nullptr);
  j["observed_after_severance_s"] = opt(severed, observed_after_severance);
  json tl = json::array();
  for (const auto& t : tools)
    tl.push_back({{"name", t.name}, {"moving", t.moving}, {"rotary", t.rotary}, {"peak_force_N", t.peak_force},
                  {"peak_torque_N_m", t.rotary ? json(t.peak_torque) : json(nullptr)}, {"work_J", t.work}});
  j["tools"] = tl;
  j["particles"] = particles;
  j["bonds"] = bonds;
  j["fruit_attached_particles"] = attached;
  j["vine_fixed_particles"] = vine_fixed;
  j["steps"] = steps;
  j["neighbor_rebuilds"] = neighbor_rebuilds;
  j["dt_s"] = dt;
  j["end_time_s"] = end_time;
  j["max_time_s"] = spec.max_time;
  j["wall_s"] = wall_s;
  j["threads"] = threads;
  j["local_damping"] = spec.local_damping;
  j["bond_torque_feedback"] = spec.bond_torque_feedback;
  j["state_hash"] = hash_text(state_hash);
  j["resumed_from_step"] = resumed_from_step >= 0 ? json(resumed_from_step) : json(nullptr);
  dem::StalkSpec placed = spec.stalk;
  if (zone.placed) {
    placed.fine_centre = zone.centre;
    placed.fine_width = zone.width;
  }
  j["stalk"] = stalk_json(placed, stalk);
  j["cutting_zone"] = {{"placed", zone.placed}, {"note", zone.note}};
  if (zone.placed)
    j["cutting_zone"].update({{"swept_x_min_m", zone.x_min}, {"swept_x_max_m", zone.x_max},
                              {"centre_m", zone.centre}, {"width_m", zone.width}});
  j["bond"] = bond_json(spec.stalk.bond);
  return j;
}

std::string PickingResult::series_csv() const {
  std::ostringstream o;
  o.precision(9);
  o << "time_s,travel_m,cut_force_N,torque_N_m,work_J,grip_force_N,fruit_end_force_N,vine_end_force_N,"
       "fruit_drop_m,fruit_support_N,grip_slip_m,broken_bonds,pieces\n";
  for (const auto& p : curve)
    o << p.time << ',' << p.travel << ',' << p.cut_force << ',' << p.torque << ',' << p.work << ',' << p.grip_force
      << ',' << p.fruit_force << ',' << p.vine_force << ',' << p.fruit_drop << ',' << p.fruit_support << ',' << p.slip << ',' << p.broken << ','
      << p.pieces << '\n';
  return o.str();
}

}  // namespace stalklab::lab
