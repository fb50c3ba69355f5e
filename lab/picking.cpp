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

namespace stalklab::lab {
namespace {

dem::Vec3 to_vec3(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// A stalk–tool interaction for a tool material that brings none: the paper's stalk–steel values.
dem::InteractionProperties contact_of(const effectors::ToolMaterial& m, const dem::StalkSpec& stalk) {
  return m.stalk_contact ? *m.stalk_contact : stalk.stalk_tool;
}

// The fruit's weight is ramped onto its particles over the first two thirds of settle_time and held at full load
// for the last third, so that the local damping takes out what the ramp set ringing before the fruit body is
// placed on the stretched stalk.
constexpr double kSettleRampFraction = 2.0 / 3.0;

// The share of the fruit's weight that the settling load carries at time t [s]: 0 to 1 over the ramp, then 1.
double settle_ramp(double t, double settle_time) { return std::min(1.0, t / (kSettleRampFraction * settle_time)); }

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

PickingResult run_picking(const PickingSpec& spec, const PickingObserver& observer) {
  spec.validate();
  const auto t0 = std::chrono::steady_clock::now();
  dem::StalkSpec st = spec.stalk;
  // Every tool and the gripper get their own material (contact stiffness, friction) in the model.
  for (const auto& t : spec.tools) st.extra_tools.push_back({t.material.material, contact_of(t.material, spec.stalk)});
  if (spec.gripper) st.extra_tools.push_back({spec.gripper->material.material, contact_of(spec.gripper->material, spec.stalk)});
  const dem::StalkModel stalk = dem::build_stalk(st);
  dem::SimulationSettings set;
  set.dt = spec.dt;
  set.gravity = {-spec.gravity, 0.0, 0.0};
  set.local_damping = spec.local_damping;
  set.bond_torque_feedback = spec.bond_torque_feedback;
  dem::Simulation sim(stalk.model, set);
  const dem::Model& model = sim.model();
  dem::State& s = sim.state();
  const int n = model.n_particles();

  PickingResult res;
  res.particles = stalk.stats.particles;
  res.bonds = stalk.stats.bonds;
  res.stalk = stalk.stats;
  double x_lo = std::numeric_limits<double>::max(), x_hi = -x_lo;
  for (int i = 0; i < n; ++i) {
    x_lo = std::min(x_lo, s.position[i].x);
    x_hi = std::max(x_hi, s.position[i].x);
  }
  // The vine end is held: those particles keep their (zero) velocity.
  std::vector<int> vine;
  for (int i = 0; i < n; ++i)
    if (s.position[i].x > x_hi - spec.vine_hold_length) {
      s.fixed[i] = 1;
      vine.push_back(i);
    }
  res.vine_fixed = static_cast<int>(vine.size());

  // Tools.
  std::vector<effectors::Tool> tools;
  std::vector<int> body;
  for (std::size_t k = 0; k < spec.tools.size(); ++k) {
    tools.push_back(effectors::build_tool(spec.tools[k]));
    body.push_back(sim.add_mesh_body(effectors::to_mesh_body(tools.back(), stalk.extra_tool_materials[k], spec.max_time)));
    PickingToolResult tr;
    tr.name = spec.tools[k].name;
    tr.moving = spec.tools[k].kinematics.motion().kind() != effectors::Motion::Kind::kFixed;
    tr.rotary = turns(spec.tools[k].kinematics, spec.max_time);
    if (tr.moving && res.lead_tool < 0) res.lead_tool = static_cast<int>(k);
    res.tools.push_back(tr);
  }
  auto travel_at = [&spec](double t) { return lead_travel(spec, t); };

  // Gripper.
  std::unique_ptr<effectors::Gripper> gripper;
  if (spec.gripper) {
    gripper = std::make_unique<effectors::Gripper>(*spec.gripper);
    gripper->attach(sim, stalk.extra_tool_materials.back());
    res.grip_force_set = spec.gripper->force_limit;
  }

  // Fruit: its surface touches the stalk end; bonded to the end particles with the bonds' normal stiffness. Until
  // settle_time its weight is a ramped load on those particles; then the body is placed (place_fruit).
  std::shared_ptr<effectors::FruitBody> fruit;
  Eigen::Vector3d fruit_x0 = Eigen::Vector3d::Zero();
  std::vector<int> attached;
  if (spec.with_fruit) {
    for (int i = 0; i < n; ++i)
      if (s.position[i].x < x_lo + spec.fruit_attach_length) attached.push_back(i);
    if (attached.empty()) throw std::invalid_argument("picking.fruit_attach_length: no particle near the fruit end");
    res.attached = static_cast<int>(attached.size());
    res.fruit_weight = spec.fruit.mass * spec.gravity;
  }
  auto fruit_centre_now = [&] {  // where the fruit's surface touches the stalk end as the particles are now
    double lo = std::numeric_limits<double>::max();
    for (int i = 0; i < n; ++i) lo = std::min(lo, s.position[i].x - model.radius[i]);
    return Eigen::Vector3d(lo - spec.fruit.semi_axes.x(), 0.0, 0.0);
  };
  auto place_fruit = [&] {
    effectors::FruitSpec f = spec.fruit;
    f.gravity = Eigen::Vector3d(-spec.gravity, 0.0, 0.0);
    f.world_from_fruit = geometry::RigidTransform::from_translation(fruit_centre_now());
    if (!(f.attach_stiffness > 0.0))
      f.attach_stiffness = spec.stalk.bond.normal_stiffness * 3.14159265358979323846 * spec.stalk.bond.radius *
                           spec.stalk.bond.radius;
    fruit = std::make_shared<effectors::FruitBody>(f);
    for (int i : attached) s.external_force[i] = dem::Vec3{};
    fruit->attach_particles(attached, s);
    fruit_x0 = fruit->position();
    if (gripper && spec.gripper_grips_fruit) {
      std::vector<int> pad_index;
      for (int finger = 0; finger < 2; ++finger) {
        const int b = gripper->body(finger);
        pad_index.push_back(fruit->add_kinematic_mesh(gripper->pad_mesh(),
                                                      [&sim, b](double) { return sim.mesh_motion(b); }));
      }
      effectors::FruitBody* fp = fruit.get();
      gripper->set_extra_reaction([fp, pad_index](int finger) { return fp->contact_force(pad_index[finger]); });
    }
    sim.add_coupling(fruit);
  };
  auto settle_load = [&](double t) {  // the fruit's weight on its particles while it settles
    const double ramp = settle_ramp(t, spec.settle_time);
    const dem::Vec3 f{-ramp * res.fruit_weight / static_cast<double>(attached.size()), 0.0, 0.0};
    for (int i : attached) s.external_force[i] = f;
  };
  if (spec.with_fruit && spec.settle_time <= 0.0) place_fruit();
  sim.initialize();
  res.dt = sim.dt();
  res.threads = omp_get_max_threads();

  const auto steps_max = static_cast<std::int64_t>(std::ceil(spec.max_time / sim.dt()));
  const std::int64_t sample_every = std::max<std::int64_t>(1, steps_max / spec.curve_points);
  const std::int64_t progress_every = std::max<std::int64_t>(1, steps_max / 100);
  std::vector<int> gripped;
  double gripped_x0 = 0.0, grip_sum = 0.0, drop_at_severance = 0.0;
  int grip_n = 0;
  auto mean_x = [&](const std::vector<int>& idx) {
    double m = 0.0;
    for (int i : idx) m += s.position[i].x;
    return idx.empty() ? 0.0 : m / static_cast<double>(idx.size());
  };
  auto sample = [&](double t) {
    PickingSample p;
    p.time = t;
    p.travel = travel_at(t);
    for (std::size_t k = 0; k < tools.size(); ++k) {
      PickingToolResult& tr = res.tools[k];
      const double f = norm(sim.mesh_force(body[k]));
      tr.peak_force = std::max(tr.peak_force, f);
      if (tr.moving) p.cut_force = std::max(p.cut_force, f);
      if (tr.rotary) {
        const double tq = norm(sim.mesh_torque(body[k], to_vec3(effectors::reference_point_world(tools[k], t))));
        tr.peak_torque = std::max(tr.peak_torque, tq);
        p.torque = std::max(p.torque, tq);
      }
      if (tr.moving) p.work += sim.mesh_work(body[k]);
    }
    dem::Vec3 vf;
    for (int i : vine) vf += s.force[i];
    p.vine_force = norm(vf);
    if (spec.with_fruit && !fruit) {
      p.fruit_force = res.fruit_weight * settle_ramp(t, spec.settle_time);  // the settling load
    } else if (fruit) {
      p.fruit_force = fruit->stalk_force().norm();
      p.fruit_drop = fruit_x0.x() - fruit->position().x();
      p.fruit_support = fruit->stalk_force().x();
      for (int k = 0; k < fruit->n_kinematic_meshes(); ++k) p.fruit_support += fruit->kinematic_body_force_on(k).x();
    }
    if (gripper) {
      p.grip_force = gripper->grip_force();
      if (gripper->holding()) {
        if (gripped.empty()) {
          const double half = 0.5 * spec.gripper->pad_size.x();
          for (int i = 0; i < n; ++i)
            if (std::abs(s.position[i].x - spec.gripper->centre.x()) < half) gripped.push_back(i);
          gripped_x0 = mean_x(gripped);
          res.grip_hold_time = gripper->hold_start_time();
        }
        p.slip = mean_x(gripped) - gripped_x0;
        res.slip_max = std::max(res.slip_max, std::abs(p.slip));
        grip_sum += p.grip_force;
        ++grip_n;
      }
    }
    p.broken = static_cast<int>(sim.breaks().size());
    const bool cutting = !res.severed;  // this sample is part of the cut (up to and including severance)
    const Severance sev = detect_severance(sim, spec.severance);
    p.pieces = sev.pieces;
    if (sev.severed() && !res.severed) {
      res.severed = true;
      res.time_at_severance = t;
      res.travel_at_severance = p.travel;
      drop_at_severance = p.fruit_drop;
      res.energy = p.work;
    }
    if (cutting && p.cut_force > res.peak_force) {
      res.peak_force = p.cut_force;
      res.travel_at_peak = p.travel;
    }
    if (!cutting) res.peak_force_after_severance = std::max(res.peak_force_after_severance, p.cut_force);
    res.peak_fruit_force = std::max(res.peak_fruit_force, p.fruit_force);
    res.peak_vine_force = std::max(res.peak_vine_force, p.vine_force);
    res.curve.push_back(p);
  };

  sample(s.time);
  std::int64_t step = 0;
  for (; step < steps_max; ++step) {
    if (spec.with_fruit && !fruit) {
      if (s.time >= spec.settle_time) place_fruit();
      else settle_load(s.time + sim.dt());
    }
    sim.step();
    const double t = s.time;
    const bool at_sample = (step + 1) % sample_every == 0;
    if (at_sample) sample(t);
    const bool done = res.severed && t >= res.time_at_severance + spec.observe_after_severance;
    const bool last = done || step + 1 == steps_max;
    if (observer.step) {
      PickingStepInfo info;
      info.time = t;
      info.travel = travel_at(t);
      if (fruit) {
        info.has_fruit = true;
        info.fruit_centre = fruit->position();
        info.fruit_semi_axes = spec.fruit.semi_axes;
      } else if (spec.with_fruit) {  // settling: drawn where it will be placed
        info.has_fruit = true;
        info.fruit_centre = fruit_centre_now();
        info.fruit_semi_axes = spec.fruit.semi_axes;
      }
      observer.step(sim, info, last);
    }
    if (observer.progress && (step + 1) % progress_every == 0) {
      res.steps = step + 1;
      res.broken_bonds = static_cast<int>(sim.breaks().size());
      res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      observer.progress(std::min(1.0, t / spec.max_time), res);
    }
    if (done) {
      ++step;
      break;
    }
  }
  if (res.curve.back().time < s.time) sample(s.time);
  res.steps = step;
  res.neighbor_rebuilds = sim.neighbor_rebuilds();
  res.end_time = s.time;
  for (std::size_t k = 0; k < tools.size(); ++k) {
    res.tools[k].work = sim.mesh_work(body[k]);
    if (res.tools[k].moving) res.tool_work_total += res.tools[k].work;
    if (res.tools[k].rotary) res.peak_torque = std::max(res.peak_torque, res.tools[k].peak_torque);
  }
  if (!res.severed) res.energy = res.tool_work_total;
  if (grip_n > 0) res.grip_force_mean = grip_sum / grip_n;
  if (res.severed && fruit) {
    const double T = s.time - res.time_at_severance;
    res.observed_after_severance = T;
    res.fruit_fall = res.curve.back().fruit_drop - drop_at_severance;
    double sum = 0.0;
    int k = 0, late = 0;
    const double half = res.time_at_severance + 0.5 * T;
    for (const auto& p : res.curve) {
      if (p.time <= res.time_at_severance) continue;
      sum += p.fruit_support;
      ++k;
      if (p.time >= half) {
        res.fruit_support_late_max = late == 0 ? p.fruit_support : std::max(res.fruit_support_late_max, p.fruit_support);
        ++late;
      }
    }
    res.fruit_support_mean = k > 0 ? sum / k : 0.0;
    if (T > 0.0 && late > 0 && res.fruit_weight > 0.0)
      res.fruit_held = res.fruit_support_late_max >= 0.5 * res.fruit_weight;
  }
  for (const auto& b : sim.breaks()) ++res.broken_by_mode[dem::to_string(b.mode)];
  res.broken_bonds = static_cast<int>(sim.breaks().size());
  res.breaks = sim.breaks();
  // The crush zone is that of the cut: breaks within two stalk diameters of the median break. Breaks further
  // away (the stalk bent over a clamp: the vine holder, the gripper's pad edge) are counted apart.
  if (!res.breaks.empty()) {
    std::vector<double> xs;
    for (const auto& b : res.breaks) xs.push_back(b.position.x);
    std::nth_element(xs.begin(), xs.begin() + static_cast<std::ptrdiff_t>(xs.size() / 2), xs.end());
    const double median = xs[xs.size() / 2];
    std::vector<dem::BreakEvent> near;
    for (const auto& b : res.breaks)
      if (std::abs(b.position.x - median) <= 2.0 * spec.stalk.diameter) near.push_back(b);
    res.cut_position = median;
    res.broken_away_from_cut = static_cast<int>(res.breaks.size() - near.size());
    res.crush_zone_width = crush_zone_width(near);
  }
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

nlohmann::json PickingResult::summary(const PickingSpec& spec) const {
  using nlohmann::json;
  auto opt = [](bool has, double v) { return has ? json(v) : json(nullptr); };
  json j;
  j["test"] = "picking";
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
  j["stalk"] = stalk_json(spec.stalk, stalk);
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
