#include "lab/loading.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "dem/bond_law.h"
#include "dem/constants.h"
#include "dem/strength_scatter.h"
#include "lab/checkpoint.h"
#include "common/units.h"

namespace stalklab::lab {

double LoadProfile::speed_at(double t) const {
  const double tr = ramp_time();
  if (t <= 0.0) return 0.0;
  if (t < tr) return speed * t / tr;
  return t < duration() ? speed : 0.0;
}

double LoadProfile::travel_at(double t) const {
  const double tr = ramp_time();
  if (t <= 0.0) return 0.0;
  if (t < tr) return 0.5 * speed * t * t / tr;
  return std::min(stroke, ramp + speed * (t - tr));
}

dem::MeshMotionFn descending_motion(const geometry::RigidTransform& start, const LoadProfile& profile, double t0) {
  return [start, profile, t0](double t) {
    dem::MeshMotion m;
    m.world_from_mesh = start;
    m.world_from_mesh.translation.z() -= profile.travel_at(t - t0);
    m.velocity = {0.0, 0.0, -profile.speed_at(t - t0)};
    return m;
  };
}

MechanicalEnergy mechanical_energy(const dem::Simulation& sim) {
  const dem::Energies e = sim.energies();
  const dem::Model& m = sim.model();
  const dem::State& st = sim.state();
  const dem::Vec3 g = sim.settings().gravity;
  double potential = 0.0;
  for (int i = 0; i < st.n_particles(); ++i) potential -= (m.mass[i] / m.mass_scale[i]) * dot(g, st.position[i]);
  return {e.kinetic, e.bond + e.contact, potential};
}

std::optional<dem::HealthProblem> energy_problem(const StrokeSample& s, double stroke, std::int64_t step,
                                                 const MechanicalEnergy& start, const MechanicalEnergy& now) {
  if (s.travel < kEnergyCheckFromStroke * stroke) return std::nullopt;
  const double gain = now.total() - start.total();
  const double allowed = s.work + kEnergyCheckMargin * (std::abs(s.work) + start.stored + now.stored + start.kinetic) +
                         kEnergyCheckFloor;
  if (!(gain > allowed) && std::isfinite(gain)) return std::nullopt;
  dem::HealthProblem p;
  p.step = step;
  p.time = s.time;
  char what[400];
  std::snprintf(what, sizeof what,
                "the particles' mechanical energy grew by %.4g J since the stroke began (kinetic %.4g J, stored %.4g "
                "J now), more than the work the tool has put in, %.4g J, allows (%.4g J with the integrator's margin), "
                "at %.3f mm of travel",
                gain, now.kinetic, now.stored, s.work, allowed, s.travel * 1e3);
  p.what = what;
  p.cause = "the run created energy: the integration diverged (a time step too large for a stiffness or a mass "
            "scaling) or a body was placed overlapping the stalk";
  return p;
}

std::int64_t run_stroke(dem::Simulation& sim, const LoadProfile& profile, const StrokeDriver& driver, int points,
                        const std::function<void(const StrokeSample&)>& sample,
                        const std::function<void(double, std::int64_t)>& progress, const StepObserver& on_step,
                        const StrokeCheckpointing* checkpointing) {
  sim.initialize();
  const double dt = sim.dt();
  const StrokeProgress* resume = checkpointing ? checkpointing->resume : nullptr;
  const double t_start = resume ? resume->t_start : sim.state().time;
  const auto total = static_cast<std::int64_t>(std::ceil(profile.duration() / dt));
  const std::int64_t every = std::max<std::int64_t>(1, total / std::max(1, points));
  const std::int64_t report_every = std::max<std::int64_t>(1, total / 100);
  double force_sum = resume ? resume->force_sum : 0.0;  // reaction summed over the steps since the last sample [N]
  std::int64_t force_steps = resume ? resume->force_steps : 0;
  const std::int64_t k_first = resume ? resume->step + 1 : 1;
  if (resume && (resume->step < 1 || resume->step >= total))
    throw std::invalid_argument("run_stroke: a checkpoint at stroke step " + std::to_string(resume->step) +
                                " does not lie inside this stroke of " + std::to_string(total) + " steps");
  const CheckpointPolicy* policy = checkpointing && checkpointing->policy.enabled() ? &checkpointing->policy : nullptr;
  auto last_write = std::chrono::steady_clock::now();
  // The energy check's reference (energy_problem): the particles' mechanical energy at the stroke's start.
  MechanicalEnergy energy_start = resume ? resume->energy_start : mechanical_energy(sim);
  for (std::int64_t k = k_first; k <= total; ++k) {
    if (driver.before_step) driver.before_step((static_cast<double>(k) - 0.5) * dt);
    sim.step();
    if (sample) {
      force_sum += driver.force();
      ++force_steps;
    }
    if (on_step) {
      const double t = sim.state().time - t_start;
      on_step(sim, t, profile.travel_at(t), k == total);
    }
    if (sample && (k % every == 0 || k == total)) {
      StrokeSample s;
      s.time = sim.state().time - t_start;
      s.travel = profile.travel_at(s.time);
      s.force = driver.force();
      s.force_mean = force_sum / static_cast<double>(force_steps);
      force_sum = 0.0;
      force_steps = 0;
      s.kinetic = sim.kinetic_energy();
      s.work = driver.work();
      s.broken = static_cast<int>(sim.breaks().size());
      if (sim.settings().health.enabled)
        if (auto problem = energy_problem(s, profile.stroke, sim.state().step, energy_start, mechanical_energy(sim)))
          throw dem::InstabilityError(*problem);
      sample(s);
      if (driver.finished && k < total && driver.finished()) {
        if (on_step) on_step(sim, s.time, s.travel, true);
        if (progress) progress(1.0, k);
        return k;
      }
    }
    if (progress && (k % report_every == 0 || k == total)) progress(static_cast<double>(k) / total, k);
    // A checkpoint after a step's records, never after the last step (the run's outputs follow at once).
    if (policy && k < total) {
      const auto now = std::chrono::steady_clock::now();
      const bool by_steps = policy->every_steps > 0 && k % policy->every_steps == 0;
      const bool by_time = policy->every_s > 0.0 && std::chrono::duration<double>(now - last_write).count() >= policy->every_s;
      const int stop = policy->stop ? policy->stop->load(std::memory_order_relaxed) : 0;
      if (by_steps || by_time || stop != 0) {
        checkpointing->write({k, t_start, force_sum, force_steps, energy_start});
        last_write = std::chrono::steady_clock::now();
        if (stop != 0) throw RunInterrupted(k, stop);
        if (policy->after_write && policy->after_write(k)) throw RunInterrupted(k);
      }
    }
  }
  return total;
}

FilteredPeak filtered_peak(const std::vector<double>& travel, const std::vector<double>& force_mean, double window) {
  FilteredPeak best;
  const std::size_t n = std::min(travel.size(), force_mean.size());
  std::size_t lo = 0, hi = 0;  // samples within +-window/2 of sample k: [lo, hi)
  for (std::size_t k = 0; k < n; ++k) {
    while (hi < n && travel[hi] <= travel[k] + 0.5 * window) ++hi;
    while (travel[lo] < travel[k] - 0.5 * window) ++lo;
    double sum = 0.0;  // summed afresh (a running sum would carry the rounding of every sample it passed)
    for (std::size_t q = lo; q < hi; ++q) sum += force_mean[q];
    const double f = sum / static_cast<double>(hi - lo);
    if (k == 0 || f > best.force) best = {f, travel[k]};
  }
  return best;
}

std::string peak_filter_description(double window, double stroke, int points) {
  char buf[200];
  std::snprintf(buf, sizeof buf, "reaction averaged over each %.4g mm sample interval, then a centred moving average "
                "over %.4g mm of travel", 1e3 * stroke / std::max(1, points), 1e3 * window);
  return buf;
}

dem::StalkSpec with_elastic_contacts(dem::StalkSpec stalk) {
  stalk.self.restitution = 1.0;
  stalk.stalk_tool.restitution = 1.0;
  for (auto& t : stalk.extra_tools) t.stalk_contact.restitution = 1.0;
  return stalk;
}

BondUtilisation bond_utilisation(const dem::Simulation& sim) {
  const dem::Model& m = sim.model();
  const dem::State& s = sim.state();
  BondUtilisation u;
  for (int b = 0; b < m.n_bonds(); ++b) {
    if (s.bond_broken[b]) continue;
    const dem::BondConstants& c = m.bond_constants(b);
    const dem::BondMemory mem{s.bond_fn[b], s.bond_ft[b], s.bond_mn[b], s.bond_mt[b], s.bond_normal[b]};
    const double s_axial = -mem.fn * c.inv_area, s_bend = norm(mem.mt) * c.bend_scale;
    const double t_shear = norm(mem.ft) * c.inv_area, t_twist = std::abs(mem.mn) * c.twist_scale;
    const double sr = (s_axial + s_bend) / c.sigma_max, tr = (t_shear + t_twist) / c.tau_max;
    if (sr > u.sigma_ratio) {
      u.sigma_ratio = sr;
      u.sigma_bond = b;
      u.sigma_mode = s_axial >= s_bend ? "tension" : "bending";
    }
    if (tr > u.tau_ratio) {
      u.tau_ratio = tr;
      u.tau_bond = b;
      u.tau_mode = t_shear >= t_twist ? "shear" : "torsion";
    }
  }
  return u;
}

nlohmann::json BondUtilisation::to_json() const {
  return {{"sigma_over_sigma_max", sigma_ratio}, {"sigma_bond", sigma_bond}, {"sigma_dominant", sigma_mode},
          {"tau_over_tau_max", tau_ratio},       {"tau_bond", tau_bond},     {"tau_dominant", tau_mode}};
}

nlohmann::json stalk_json(const dem::StalkSpec& spec, const dem::StalkStats& stats) {
  nlohmann::json j = {{"diameter_m", spec.diameter},
          {"length_m", spec.length},
          {"particle_radius_m", spec.particle_radius},
          {"packing", dem::to_string(spec.packing)},
          {"seed", spec.seed},
          {"particles", stats.particles},
          {"bonds", stats.bonds},
          {"mean_coordination", stats.mean_coordination},
          {"solid_fraction", stats.solid_fraction},
          {"model_mass_kg", stats.model_mass},
          {"scaled_mass_kg", stats.scaled_mass},
          {"real_mass_kg", stats.real_mass},
          {"rind_thickness_m", spec.rind_thickness},
          {"rind_bond_stiffness_factor", spec.rind_stiffness_factor},
          {"rind_bond_strength_factor", spec.rind_strength_factor},
          {"axial_bond_angle_deg", units::degrees(spec.axial_bond_angle)},
          {"axial_bond_normal_stiffness_factor", spec.axial_normal_stiffness_factor},
          {"axial_bond_tensile_strength_factor", spec.axial_tensile_strength_factor}};
  // The model extensions, named only when on (a run without them writes what it always wrote).
  std::vector<std::string> extensions;
  const double L = spec.length;
  if (spec.taper != 0.0) {
    extensions.push_back("taper");
    j["taper"] = {{"t", spec.taper},
                  {"diameter_at_x0_m", spec.diameter_at(0.0)},
                  {"diameter_at_mid_m", spec.diameter_at(0.5 * L)},
                  {"diameter_at_xL_m", spec.diameter_at(L)}};
  }
  if (spec.ovality != 0.0) {
    const double e = spec.ovality;
    extensions.push_back("ovality");
    j["ovality"] = {{"e", e},
                    {"semi_axis_y_m", spec.half_width_y(0.5 * L)},
                    {"semi_axis_z_m", spec.half_width_z(0.5 * L)},
                    {"second_moment_y_over_round", (1.0 - e) / (1.0 + e)},
                    {"second_moment_z_over_round", (1.0 + e) / (1.0 - e)}};
  }
  if (spec.has_strength_scatter()) {
    extensions.push_back("strength_scatter");
    j["strength_scatter"] = {{"distribution", "weibull, mean 1"},
                             {"weibull_modulus", spec.strength_weibull_modulus},
                             {"seed", spec.strength_weibull_seed},
                             {"cv_closed_form", dem::weibull_cv(spec.strength_weibull_modulus)},
                             {"factor_mean", stats.strength_factor_mean},
                             {"factor_cv", stats.strength_factor_cv}};
  }
  if (!extensions.empty()) j["model_extensions"] = extensions;
  if (spec.has_fine_zone())
    j["fine_zone"] = {{"particle_radius_m", spec.fine_radius},
                      {"width_m", spec.fine_width},
                      {"transition_m", spec.fine_transition},
                      {"centre_m", spec.fine_zone_centre()},
                      {"particles", stats.fine_particles},
                      {"mass_scaling", spec.fine_mass_scaling},
                      {"max_mass_factor", stats.max_mass_factor}};
  return j;
}

std::string describe_model_extensions(const dem::StalkSpec& spec) {
  std::string out;
  char buf[240];
  auto add = [&](const char* text) { out += (out.empty() ? "" : "; ") + std::string(text); };
  if (spec.taper != 0.0) {
    std::snprintf(buf, sizeof buf, "taper t = %.4g (D %.3f mm at x = 0, %.3f mm at x = L)", spec.taper,
                  spec.diameter_at(0.0) * 1e3, spec.diameter_at(spec.length) * 1e3);
    add(buf);
  }
  if (spec.ovality != 0.0) {
    const double e = spec.ovality;
    std::snprintf(buf, sizeof buf, "ovality e = %.4g (semi-axes %.3f mm along y, %.3f mm along z; I_y x %.4g)", e,
                  spec.half_width_y(0.5 * spec.length) * 1e3, spec.half_width_z(0.5 * spec.length) * 1e3,
                  (1.0 - e) / (1.0 + e));
    add(buf);
  }
  if (spec.has_strength_scatter()) {
    std::snprintf(buf, sizeof buf, "bond-strength scatter: Weibull m = %.4g, mean 1, CV %.4g (seed %llu)",
                  spec.strength_weibull_modulus, dem::weibull_cv(spec.strength_weibull_modulus),
                  static_cast<unsigned long long>(spec.strength_weibull_seed));
    add(buf);
  }
  return out;
}

nlohmann::json bond_json(const dem::BondParams& bond) {
  return {{"kn_N_per_m3", bond.normal_stiffness},
          {"kt_N_per_m3", bond.shear_stiffness},
          {"sigma_max_Pa", bond.tensile_strength},
          {"tau_max_Pa", bond.shear_strength},
          {"radius_m", bond.radius}};
}

}  // namespace stalklab::lab
