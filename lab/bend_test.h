// Three-point bending of the stalk (the paper's P/3PB test): two cylindrical supports span L3 under the stalk, a
// round probe pushes down at mid-span through the stroke. Output: the force–deflection curve, F_max and the bending
// strength sigma_c = 8 F_max L3 / (pi D^3) (paper eq. 9).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "dem/simulation.h"
#include "dem/stalk_builder.h"
#include "lab/checkpoint.h"
#include "lab/stalk_params.h"
#include "lab/three_point_rig.h"

namespace stalklab::lab {

inline constexpr double kPaperBendingStrength = 6.75e6;  // [Pa] Table 1 mean of 20 stalks

struct BendSpec {
  dem::StalkSpec stalk = default_stalk();  // the default stalk (lab/stalk_params.h); torque feedback on
  ThreePointRigSpec rig;          // span 30 mm, 2 mm supports and probe
  double stroke = 6e-3;           // [m] paper: 2 mm/s for 3 s
  // Quasi-static loading (DESIGN.md): the paper's 2 mm/s would take ~4e7 steps. The probe runs faster and the
  // particles carry Cundall local damping; every run reports its kinetic-to-work ratio, and --check-rate reruns at
  // half the speed and states the change in F_max. The rate effect is inertia and the damping's resistance to a
  // moving stalk, not the contact dashpots, and raw peaks catch the ringing's crests
  // (docs/calibration/bending_rate.md, examples/calibration/bending_rate_probes.sh): with restitution 1 at every
  // contact the filtered strength moves by no systematic amount (0.0-0.2 % at 0.1 and 0.05 m/s, either sign by
  // 0.7-3.5 % at 0.2 and 0.025 m/s); raw peaks sit 1-11 % above the filtered ones and scatter
  // with the speed; the filtered strength falls monotonically to a plateau that local damping 0.15-0.6 share
  // within 0.7 % at 0.025 m/s. On two packings (r 0.35 mm) 0.1 m/s reads 1.3-1.5 % above 0.025 m/s and
  // 0.05 m/s 0.3 %: the protocol runs at 0.05 m/s, the cheapest speed within 1 % of the quasi-static strength.
  double probe_speed = 0.05;      // [m/s]
  double local_damping = 0.3;     // Cundall alpha
  double ramp = 0.2e-3;           // [m] probe travel over which its speed ramps up linearly from zero;
                                  // runs use min(ramp, stroke / 5) so that short strokes keep a constant-speed part
  double effective_ramp() const { return ramp < 0.2 * stroke ? ramp : 0.2 * stroke; }
  LoadProfile profile() const { return {probe_speed, effective_ramp(), stroke}; }
  // The run ends once the stalk has failed: bonds have broken and the probe force has stayed below half its peak
  // over this much travel. The rest of the stroke only folds the broken stalk, so F_max and sigma_c are those of
  // the whole stroke unless the folded halves later carry more than the intact stalk did (the test
  // `BendTest.StopAfterFailureKeepsTheFullStrokePeak` checks a failing stalk against its full stroke). < 0: the whole
  // stroke (`stalklab bend --full-stroke`).
  double stop_after_failure = 1e-3;  // [m]
  bool bond_torque_feedback = true;
  // Restitution 1 at every contact (stalk-stalk and stalk-tool: no contact dashpots), to tell the contact damping's
  // share of a rate effect from inertia's (docs/calibration/bending_rate.md).
  bool elastic_contacts = false;
  double peak_filter_window = kPeakFilterWindow;  // [m] of probe travel (filtered_peak)
  // F_max from the raw samples instead (the protocol before the filter: a sample can catch the crest of the
  // stalk's ringing, 4-12 % above the filtered peak; docs/calibration/bending_rate.md).
  bool raw_peak = false;
  RigGeometry geometry = RigGeometry::kMesh;  // mesh rig, or analytic cylinders as the cross-check
  double dt = 0.0;                // [s], 0 = automatic
  int curve_points = 400;         // samples along the stroke
  void validate() const;          // throws std::invalid_argument naming the key
  // Every setting by name, the stalk's included (a checkpoint's settings, lab/checkpoint.h).
  nlohmann::json settings_json() const;
};

// The zero-speed limit of a figure that is linear in the loading speed, from runs at v and v/2 (Richardson
// extrapolation of first order): f(v/2) - (f(v) - f(v/2)). Bending of a failing stalk is linear below 0.2 m/s
// (BendSpec::probe_speed); --check-rate and calibrate's rate check report it.
inline double linear_zero_speed_limit(double at_v, double at_half_v) { return 2.0 * at_half_v - at_v; }

// Bending strength of a round beam, sigma_c = 8 F L3 / (pi D^3) [Pa] (paper eq. 9; F [N], span L3 and D [m]).
double bending_strength(double force, double span, double diameter);

struct CurvePoint {
  double deflection = 0.0;        // probe travel [m]
  double force = 0.0;             // probe reaction, upward [N]
  double kinetic = 0.0;           // particle kinetic energy [J]
  double work = 0.0;              // work done by the probe [J]
  int broken = 0;                 // broken bonds so far
  double force_mean = 0.0;        // probe reaction averaged over the steps since the previous point [N]
};

struct BendResult {
  std::vector<CurvePoint> curve;
  // The headline peak: through the stated filter (lab/loading.h filtered_peak) unless BendSpec::raw_peak.
  double f_max = 0.0;             // [N]
  double deflection_at_f_max = 0.0;  // [m]
  double sigma_c = 0.0;           // [Pa] 8 F_max L3 / (pi D^3)
  double f_max_raw = 0.0;         // [N] the largest raw sample (the reaction at one step)
  double deflection_at_f_max_raw = 0.0;  // [m]
  FilteredPeak filtered;          // the filtered peak, whichever the headline is
  double kinetic_to_work_max = 0.0;  // max KE/W over the samples past 10 % of the stroke
  double kinetic_to_work_to_peak_max = 0.0;  // the same up to the headline peak (lab/loading.h kQuasiStaticBound)
  bool quasi_static = true;  // kinetic_to_work_to_peak_max <= kQuasiStaticBound
  int particles = 0, bonds = 0, broken_bonds = 0;
  bool stopped_at_failure = false;   // the run ended before the stroke's end (BendSpec::stop_after_failure)
  double travel_end = 0.0;           // [m] probe travel at the run's end
  std::map<std::string, int> broken_by_mode;
  std::int64_t steps = 0;
  double dt = 0.0;                // [s]
  double wall_s = 0.0;
  int threads = 1;
  dem::TimeStepReport time_step;
  dem::StalkStats stalk;
  std::vector<dem::BreakEvent> breaks;
  BondUtilisation utilisation_at_f_max;  // how near the bonds were to breaking at the peak
  std::uint64_t state_hash = 0;   // Simulation::state_hash at the run's end
  std::int64_t resumed_from_step = -1;  // the stroke step of the checkpoint the run continued from; -1: none
  nlohmann::json summary(const BendSpec& spec) const;  // the summary.json object (keys carry units)
};

// progress(fraction of the stroke done, result so far); called about 100 times.
using BendProgress = std::function<void(double, const BendResult&)>;
// With `checkpoints` (lab/checkpoint.h): writes checkpoints as its policy says, or continues the run of a
// checkpoint (refused, CheckpointError, when its settings or stalk differ from `spec`); a continued run's result
// equals the uninterrupted run's but for wall_s and resumed_from_step. `on_step` sees only the steps it runs.
BendResult run_bend(const BendSpec& spec, const BendProgress& progress = {}, const StepObserver& on_step = {},
                    const RunCheckpoints& checkpoints = {}, const StalkObserver& on_stalk = {});

}  // namespace stalklab::lab
