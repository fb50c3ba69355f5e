#include "lab/tensile_test.h"

#include <omp.h>

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include "dem/constants.h"
#include "lab/checkpoint.h"

namespace stalklab::lab {

dem::StalkSpec TensileSpec::tensile_stalk() {
  dem::StalkSpec s = default_stalk();
  s.length = 20e-3;
  return s;
}

void TensileSpec::validate() const {
  stalk.validate();
  auto bad = [](const char* key, double v, const std::string& valid) {
    throw std::invalid_argument(std::string("tensile.") + key + " = " + std::to_string(v) + " is invalid (valid: " +
                                valid + ")");
  };
  const double r = stalk.particle_radius;
  if (!(grip_length >= 2.0 * r)) bad("grip_length", grip_length, ">= 2 particle radii (" + std::to_string(2 * r) + " m)");
  // the grips and two extensometer slabs of +-r around L/2 -+ gauge/2 need room between them
  if (!(stalk.length - 2.0 * grip_length >= 8.0 * r))
    bad("grip_length", grip_length, "< (stalk length - 8 particle radii) / 2: the gauge section needs room");
  const double free = stalk.length - 2.0 * grip_length;
  if (!(gauge_length == 0.0 || (gauge_length >= 4.0 * r && gauge_length <= free - 2.0 * r)))
    bad("gauge_length", gauge_length, "0 (half the stalk) or from 4 particle radii to the grips' gap less 2 radii");
  if (gauge_length == 0.0 && 0.5 * stalk.length > free - 2.0 * r)
    bad("grip_length", grip_length, "grips that leave half the stalk as gauge length (or give tensile.gauge_length)");
  if (!(strain > 0.0 && strain <= 0.05)) bad("strain", strain, "0 < strain <= 0.05 (a small-strain test)");
  if (!(speed > 0.0)) bad("speed", speed, "> 0 m/s");
  if (!(ramp_fraction >= 0.0 && ramp_fraction <= 0.8)) bad("ramp_fraction", ramp_fraction, "0 to 0.8");
  if (!(local_damping >= 0.0 && local_damping < 1.0)) bad("local_damping", local_damping, "0 <= alpha < 1");
  if (curve_points < 10) bad("curve_points", curve_points, ">= 10");
}

nlohmann::json TensileSpec::settings_json() const {
  return {{"stalk", stalk_settings_json(stalk)}, {"grip_length", grip_length}, {"gauge_length", gauge_length},
          {"strain", strain},           {"speed", speed},             {"ramp_fraction", ramp_fraction},
          {"local_damping", local_damping}, {"bond_torque_feedback", bond_torque_feedback},
          {"dt", dt},                   {"curve_points", curve_points}};
}

LineFit fit_line(const std::vector<double>& x, const std::vector<double>& y) {
  LineFit f;
  const std::size_t n = std::min(x.size(), y.size());
  if (n < 2) return f;
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < n; ++i) {
    mx += x[i];
    my += y[i];
  }
  mx /= static_cast<double>(n);
  my /= static_cast<double>(n);
  double sxx = 0, sxy = 0, syy = 0;
  for (std::size_t i = 0; i < n; ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
    syy += (y[i] - my) * (y[i] - my);
  }
  if (!(sxx > 0.0)) return f;
  f.slope = sxy / sxx;
  f.intercept = my - f.slope * mx;
  f.r2 = syy > 0.0 ? sxy * sxy / (sxx * syy) : 0.0;
  return f;
}

TensileResult run_tensile(const TensileSpec& spec, const TensileProgress& progress, const StepObserver& on_step,
                          const StalkObserver& on_stalk) {
  spec.validate();
  const auto t0 = std::chrono::steady_clock::now();
  const dem::StalkModel stalk = dem::build_stalk(spec.stalk);
  if (on_stalk) on_stalk(stalk);
  const dem::Model& m = *stalk.model;
  const double L = spec.stalk.length, r = spec.stalk.particle_radius;

  // Grips, extensometer slabs and the gauge section, from the formation positions.
  std::vector<int> left, right, slab_a, slab_b, section;
  const double gauge = spec.gauge_length > 0.0 ? spec.gauge_length : 0.5 * L;
  const double xa = 0.5 * (L - gauge), xb = 0.5 * (L + gauge);
  double left_inner = -1e300, right_inner = 1e300;
  for (int i = 0; i < m.n_particles(); ++i) {
    const double x = m.initial_position[i].x;
    if (x <= spec.grip_length) {
      left.push_back(i);
      left_inner = std::max(left_inner, x);
    } else if (x >= L - spec.grip_length) {
      right.push_back(i);
      right_inner = std::min(right_inner, x);
    } else {
      if (std::abs(x - xa) <= r) slab_a.push_back(i);
      if (std::abs(x - xb) <= r) slab_b.push_back(i);
      if (x > xa && x < xb) section.push_back(i);
    }
  }
  if (left.empty() || right.empty() || slab_a.empty() || slab_b.empty() || section.size() < 3)
    throw std::invalid_argument("tensile: the stalk (" + std::to_string(m.n_particles()) +
                                " particles) leaves a grip, an extensometer slab or the gauge section empty; give a "
                                "longer stalk or smaller particles");
  auto mean_x = [&m](const std::vector<int>& ids, const std::vector<dem::Vec3>& pos) {
    double s = 0.0;
    for (int i : ids) s += pos[i].x;
    return s / static_cast<double>(ids.size());
  };
  const double gauge0 = mean_x(slab_b, m.initial_position) - mean_x(slab_a, m.initial_position);
  const double gap = right_inner - left_inner;
  double rho2 = 0.0;  // sum of rho_i^2 over the section
  for (int i : section) rho2 += m.initial_position[i].y * m.initial_position[i].y + m.initial_position[i].z * m.initial_position[i].z;

  dem::SimulationSettings set;
  set.dt = spec.dt;
  set.gravity = {0.0, 0.0, 0.0};  // a segment held at both ends: its weight is not part of the test
  set.local_damping = spec.local_damping;
  set.bond_torque_feedback = spec.bond_torque_feedback;
  set.time_step.max_relative_speed = spec.speed;
  dem::Simulation sim(stalk.model, set);
  for (int i : left) sim.state().fixed[i] = 1;
  for (int i : right) sim.state().fixed[i] = 1;
  sim.initialize();

  TensileResult res;
  record_run_start(res, sim, stalk.stats, omp_get_max_threads());
  res.grip_gap = gap;
  res.gauge_length = gauge0;
  res.gripped_left = static_cast<int>(left.size());
  res.gripped_right = static_cast<int>(right.size());
  res.gauge_particles = static_cast<int>(slab_a.size() + slab_b.size());
  res.section_particles = static_cast<int>(section.size());

  const double travel = spec.strain * gap;
  const LoadProfile profile{spec.speed, spec.ramp_fraction * travel, travel};
  const double area = 0.25 * dem::kPi * spec.stalk.diameter * spec.stalk.diameter;
  auto sum_fx = [&sim](const std::vector<int>& ids) {
    double s = 0.0;
    for (int i : ids) s += sim.state().force[i].x;
    return s;
  };
  // Tension positive: the stalk pulls the right grip back (-x) and the left one forward (+x).
  auto reaction = [&] { return 0.5 * (sum_fx(left) - sum_fx(right)); };
  double work = 0.0;
  StrokeDriver driver;
  driver.before_step = [&](double t_mid) {
    const double v = profile.speed_at(t_mid);
    work += -sum_fx(right) * v * sim.dt();  // the right grip's force over this step's travel
    for (int i : right) {
      sim.state().velocity[i] = {v, 0.0, 0.0};
      sim.state().angular_velocity[i] = {0.0, 0.0, 0.0};
    }
  };
  driver.force = reaction;
  driver.work = [&work] { return work; };

  auto sample = [&](const StrokeSample& s) {
    TensilePoint p;
    p.time = s.time;
    p.travel = s.travel;
    p.force = s.force;
    p.force_mean = s.force_mean;
    p.stress = s.force / area;
    const std::vector<dem::Vec3>& pos = sim.state().position;
    p.strain = (mean_x(slab_b, pos) - mean_x(slab_a, pos) - gauge0) / gauge0;
    double drho = 0.0;
    for (int i : section) {
      const dem::Vec3& q0 = m.initial_position[i];
      const double rho0 = std::hypot(q0.y, q0.z), rho = std::hypot(pos[i].y, pos[i].z);
      drho += (rho - rho0) * rho0;
    }
    p.lateral_strain = drho / rho2;
    p.kinetic = s.kinetic;
    p.work = s.work;
    p.broken = s.broken;
    res.curve.push_back(p);
  };
  auto report = [&](double fraction, std::int64_t steps) {
    if (!progress) return;
    res.steps = steps;
    res.broken_bonds = static_cast<int>(sim.breaks().size());
    res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    progress(fraction, res);
  };
  res.steps = run_stroke(sim, profile, driver, spec.curve_points, sample, report, on_step);

  // The fits, over the samples past the ramp.
  std::vector<double> eps, sig, lat, eps_grips, sig_mean;
  for (const TensilePoint& p : res.curve) {
    if (p.travel < profile.ramp * (1.0 + 1e-9) || p.travel <= 0.0) continue;
    eps.push_back(p.strain);
    sig.push_back(p.force_mean / area);
    lat.push_back(p.lateral_strain);
    eps_grips.push_back(p.travel / gap);
  }
  const LineFit e = fit_line(eps, sig);
  res.youngs_modulus = e.slope;
  res.youngs_modulus_r2 = e.r2;
  res.youngs_modulus_grips = fit_line(eps_grips, sig).slope;
  res.poisson_ratio = -fit_line(eps, lat).slope;
  // the whole stroke counts as loading up to its "peak", the last sample
  record_run_end(res, sim, travel, travel, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                 [](const TensilePoint& p) { return p.travel; });
  res.state_hash = sim.state_hash();
  return res;
}

nlohmann::json TensileResult::summary(const TensileSpec& spec) const {
  nlohmann::json j;
  j["test"] = "uniaxial_tension";
  j["status"] = "ok";
  j["E_Pa"] = youngs_modulus;
  j["E_paper_Pa"] = kPaperYoungsModulus;
  j["E_relative_error"] = (youngs_modulus - kPaperYoungsModulus) / kPaperYoungsModulus;
  j["E_fit_r2"] = youngs_modulus_r2;
  j["E_from_grips_Pa"] = youngs_modulus_grips;
  j["nu"] = poisson_ratio;
  j["nu_paper"] = kPaperPoissonRatio;
  j["strain"] = spec.strain;
  j["grip_length_m"] = spec.grip_length;
  j["grip_gap_m"] = grip_gap;
  j["gauge_length_m"] = gauge_length;
  j["gripped_particles"] = gripped_left + gripped_right;
  j["gauge_slab_particles"] = gauge_particles;
  j["gauge_section_particles"] = section_particles;
  j["section_area_m2"] = 0.25 * dem::kPi * spec.stalk.diameter * spec.stalk.diameter;
  j["broken_bonds"] = broken_bonds;
  j["broken_bonds_by_mode"] = broken_by_mode;
  add_run_record(j, *this);
  j["grip_speed_m_per_s"] = spec.speed;
  j["local_damping"] = spec.local_damping;
  j["bond_torque_feedback"] = spec.bond_torque_feedback;
  j["density_scale"] = spec.stalk.density_scale;
  j["state_hash"] = hash_text(state_hash);
  j["stalk"] = stalk_json(spec.stalk, stalk);
  j["bond"] = bond_json(spec.stalk.bond);
  return j;
}

}  // namespace stalklab::lab
