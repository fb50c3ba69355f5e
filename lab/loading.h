// The loading of the quasi-static lab protocols: a tool driven down (-z) through a stroke with a speed that ramps
// up linearly from zero over the first `ramp` of travel, then stays constant. The same closed form drives an
// analytic wall (its velocity is set at each step's mid-point) and a mesh body (its pose at each step's time), so
// the two rigs load the stalk identically.
#pragma once

#include <algorithm>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "dem/health.h"
#include "dem/mesh_body.h"
#include "dem/simulation.h"
#include "dem/stalk_builder.h"

namespace stalklab::lab {

// A run counts as quasi-static when the particles' kinetic energy stays below this fraction of the tool's work over
// the loading, from 10 % of the stroke to the headline peak (`kinetic_to_work_to_peak_max`, `quasi_static` in
// summary.json). The peak is what a protocol measures, and it is set by the state up to it; after the peak the
// stalk fails, and a failure under displacement control releases stored elastic energy as motion (the fragments
// spring back), in a real specimen as in the model, so the post-peak ratio (`kinetic_to_work_max`, the whole run past
// 10 %) is reported but does not decide. Consumers (calibrate, sweep, compare) refuse a run with `quasi_static:
// false` unless told otherwise (apps/output.h refuse_invalid_run).
inline constexpr double kQuasiStaticBound = 0.05;
// A run cannot create energy: past this fraction of the stroke, a gain of mechanical energy beyond the tool's work
// stops the run as unstable (energy_problem below; run_stroke checks it at every sample).
inline constexpr double kEnergyCheckFromStroke = 0.1;

struct LoadProfile {
  double speed = 0.4;    // [m/s] > 0, after the ramp
  double ramp = 0.2e-3;  // [m] >= 0, travel over which the speed grows linearly from zero
  double stroke = 6e-3;  // [m] > 0, total travel
  double ramp_time() const { return 2.0 * ramp / speed; }                        // [s]
  double duration() const { return ramp_time() + (stroke - ramp) / speed; }      // [s]
  double speed_at(double t) const;   // [m/s] at time t >= 0 since the start (0 after the stroke)
  double travel_at(double t) const;  // [m] at time t, clamped to the stroke
};

// A mesh body's motion: translation `start` moved down by travel_at(t - t0) along -z.
dem::MeshMotionFn descending_motion(const geometry::RigidTransform& start, const LoadProfile& profile, double t0 = 0.0);

// One sample of a stroke.
struct StrokeSample {
  double time = 0.0;     // [s]
  double travel = 0.0;   // [m] tool travel since the start
  double force = 0.0;    // [N] upward reaction of the particles on the tool, at the sample's step
  double force_mean = 0.0;  // [N] the reaction averaged over every step since the previous sample
  double kinetic = 0.0;  // [J] particle kinetic energy
  double work = 0.0;     // [J] work done by the tool on the particles
  int broken = 0;        // bonds broken so far
};

// The energy check (a run cannot create energy). The particles' mechanical energy, kinetic + stored (bonds and
// particle-pair contacts, Simulation::energies) + gravitational potential (of the unscaled masses, which gravity acts
// on), can grow only by the tool's work W: past kEnergyCheckFromStroke of `stroke`, a gain
//   (E - E_start) - W > kEnergyCheckMargin (W + U_start + U + K_start) + kEnergyCheckFloor
// is energy created, the mark of a diverging integration. The margin covers velocity Verlet's step-point energy
// oscillation, O((omega dt)^2), about 5 % of the stored energy at the default step (tests/dem/test_engine.cpp);
// damping, contact dissipation and the wall contacts' unstored energy only widen it. The floor, 1e-15 J, is below
// the kinetic energy of one 0.05 mm particle creeping at 1 mm/s; it keeps round-off at rest from tripping it.
struct MechanicalEnergy {
  double kinetic = 0.0;    // [J] translational + rotational (scaled masses)
  double stored = 0.0;     // [J] bonds + particle-pair contacts
  double potential = 0.0;  // [J] gravity, -sum m_i g . x_i of the unscaled masses
  double total() const { return kinetic + stored + potential; }
};
MechanicalEnergy mechanical_energy(const dem::Simulation& sim);
inline constexpr double kEnergyCheckMargin = 0.1;
inline constexpr double kEnergyCheckFloor = 1e-15;  // [J]
// A problem when the sample's energy `now` (with the tool's work s.work) breaks the balance above against `start`;
// none otherwise (also none before kEnergyCheckFromStroke of the stroke).
std::optional<dem::HealthProblem> energy_problem(const StrokeSample& s, double stroke, std::int64_t step,
                                                 const MechanicalEnergy& start, const MechanicalEnergy& now);

struct StrokeDriver {
  // Called before each step with the step's mid-point time (from the start of the stroke); sets wall speeds.
  std::function<void(double t_mid)> before_step;
  // Reads the tool: upward reaction [N] and work done on the particles [J].
  std::function<double()> force;
  std::function<double()> work;
  // Optional: checked after each sample; true ends the stroke there (e.g. a shear run once the stalk is severed).
  std::function<bool()> finished;
};

// Called after every step with the time since the start of the stroke [s], the tool travel [m] and whether it was
// the last step (frames, snapshots). Must be cheap when it has nothing to do.
using StepObserver = std::function<void(const dem::Simulation&, double time_s, double travel_m, bool last)>;
// Called once with the stalk a run built, before its stroke (the command line prints its line from it, so that a
// run builds its stalk once).
using StalkObserver = std::function<void(const dem::StalkModel&)>;

struct StrokeCheckpointing;  // lab/checkpoint.h

// Runs the stroke on `sim` (initialised), calling `sample` about `points` times evenly over the steps,
// `progress(fraction)` about 100 times and `on_step` after every step. Returns the number of steps taken.
// With `checkpointing`: writes checkpoints as its policy says (after a step's sample and progress, through its
// `write`), and, given its `resume`, continues a stroke from the step after the checkpoint's (the caller has
// restored the Simulation and its own records).
std::int64_t run_stroke(dem::Simulation& sim, const LoadProfile& profile, const StrokeDriver& driver, int points,
                        const std::function<void(const StrokeSample&)>& sample,
                        const std::function<void(double, std::int64_t)>& progress, const StepObserver& on_step = {},
                        const StrokeCheckpointing* checkpointing = nullptr);

// How close the intact bonds are to their EDEM breakage criteria (dem/bond_law.h): the largest sigma / sigma_max
// and tau / tau_max over the bonds, the bond that holds each, and the dominant term there. Evidence for runs in
// which bonds do (or do not) break.
struct BondUtilisation {
  double sigma_ratio = 0.0;        // [-] max over intact bonds of sigma / sigma_max
  double tau_ratio = 0.0;          // [-] max of tau / tau_max
  int sigma_bond = -1, tau_bond = -1;
  std::string sigma_mode, tau_mode;  // tension | bending, shear | torsion
  nlohmann::json to_json() const;
};
BondUtilisation bond_utilisation(const dem::Simulation& sim);

// Bookkeeping shared by the protocol results (BendResult, ShearResult: fields particles, bonds, stalk, dt,
// time_step, threads, steps, breaks, broken_bonds, broken_by_mode, wall_s, curve of points with work and kinetic).
// Before the stroke: the model's sizes and the time step.
template <class Result>
void record_run_start(Result& r, const dem::Simulation& sim, const dem::StalkStats& stats, int threads) {
  r.particles = stats.particles;
  r.bonds = stats.bonds;
  r.stalk = stats;
  r.dt = sim.dt();
  r.time_step = sim.time_step_report();
  r.threads = threads;
}
// The run's bookkeeping in its summary.json (the same keys in every protocol's): sizes, steps and their cost, the
// time step and its limit, wall time, threads and the quasi-static check.
template <class Result>
void add_run_record(nlohmann::json& j, const Result& r) {
  j["particles"] = r.particles;
  j["bonds"] = r.bonds;
  j["steps"] = r.steps;
  j["particle_steps"] = static_cast<double>(r.particles) * static_cast<double>(r.steps);
  j["dt_s"] = r.dt;
  j["dt_limit_s"] = r.time_step.limit;
  j["dt_limiting_term"] = r.time_step.limiting;
  j["wall_s"] = r.wall_s;
  j["threads"] = r.threads;
  j["kinetic_to_work_max"] = r.kinetic_to_work_max;
  j["kinetic_to_work_to_peak_max"] = r.kinetic_to_work_to_peak_max;
  j["kinetic_to_work_bound"] = kQuasiStaticBound;
  j["quasi_static"] = r.quasi_static;
}
// The largest kinetic-to-work ratio over the samples past kEnergyCheckFromStroke of the stroke: over the whole run
// and up to the headline peak at `peak_travel` (`travel_of(point)` reads a curve point's tool travel; points carry
// `kinetic` and `work`).
struct KineticToWork {
  double max = 0.0;          // the whole run
  double to_peak_max = 0.0;  // up to the peak: decides quasi_static against kQuasiStaticBound
  bool quasi_static() const { return to_peak_max <= kQuasiStaticBound; }
};
template <class Point, class TravelOf>
KineticToWork kinetic_to_work(const std::vector<Point>& curve, double stroke, double peak_travel, TravelOf travel_of) {
  KineticToWork k;
  for (const auto& p : curve) {
    const double travel = travel_of(p);
    if (travel < kEnergyCheckFromStroke * stroke || p.work <= 0.0) continue;
    k.max = std::max(k.max, p.kinetic / p.work);
    if (travel <= peak_travel) k.to_peak_max = std::max(k.to_peak_max, p.kinetic / p.work);
  }
  return k;
}

// After the stroke: the break log by mode, the wall time, and the kinetic-to-work ratios (kinetic_to_work).
template <class Result, class TravelOf>
void record_run_end(Result& r, const dem::Simulation& sim, double stroke, double peak_travel, double wall_s,
                    TravelOf travel_of) {
  const KineticToWork k = kinetic_to_work(r.curve, stroke, peak_travel, travel_of);
  r.kinetic_to_work_max = k.max;
  r.kinetic_to_work_to_peak_max = k.to_peak_max;
  r.quasi_static = k.quasi_static();
  r.breaks = sim.breaks();
  r.broken_bonds = static_cast<int>(r.breaks.size());
  for (const auto& b : r.breaks) ++r.broken_by_mode[dem::to_string(b.mode)];
  r.wall_s = wall_s;
}

// The peak of a force curve through a stated low-pass filter: the reaction averaged over every step of each
// sample interval (StrokeSample::force_mean), then a centred moving average over `window` of travel [m]. A load
// cell reads the same way (its electronics average; Instron and texture analysers sample at 0.1-1 kHz), and the
// filter takes out the ringing of the stalk's first modes (~1 ms) and the contact chatter that a raw sample can
// catch at its crest. Returns the peak and its travel. Needs travel ascending.
struct FilteredPeak {
  double force = 0.0;    // [N]
  double travel = 0.0;   // [m]
};
FilteredPeak filtered_peak(const std::vector<double>& travel, const std::vector<double>& force_mean, double window);
// The same for a protocol's curve: points with force_mean, travel_of(point) their travel [m].
template <class Point, class TravelOf>
FilteredPeak filtered_peak_of(const std::vector<Point>& curve, TravelOf travel_of, double window) {
  std::vector<double> travel, force_mean;
  for (const Point& p : curve) travel.push_back(travel_of(p)), force_mean.push_back(p.force_mean);
  return filtered_peak(travel, force_mean, window);
}
inline constexpr double kPeakFilterWindow = 0.1e-3;  // [m] of tool travel (1 ms at 0.1 m/s)
// The filter in words, for summary.json.
std::string peak_filter_description(double window, double stroke, int points);
// The stalk with restitution 1 at its contacts (with itself and with every tool material): no contact dashpots.
dem::StalkSpec with_elastic_contacts(dem::StalkSpec stalk);

// The stalk and bond blocks of every protocol's summary.json (keys carry units).
nlohmann::json stalk_json(const dem::StalkSpec& spec, const dem::StalkStats& stats);
nlohmann::json bond_json(const dem::BondParams& bond);
// The stalk's model extensions that are on (taper, ovality, bond-strength scatter), in words for a run's log;
// empty when none is. stalk_json names them under "model_extensions", each with its own block.
std::string describe_model_extensions(const dem::StalkSpec& spec);

}  // namespace stalklab::lab
