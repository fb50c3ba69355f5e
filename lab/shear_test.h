// Shear test of the stalk (the paper's P/MORS test, Fig. 9-10): the stalk lies across a support split by a slot;
// a razor blade (edge along y, the stalk along x) comes down at mid-length through the stalk and into the slot,
// 6 mm of stroke (2 mm/s for 3 s in the paper). Output: force–travel curve, F_max and its travel, cutting energy
// (the blade's work), severance (lab/severance.h) with its travel, broken bonds by mode, crush-zone width.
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
#include "geometry/mesh_generators.h"
#include "lab/loading.h"
#include "lab/severance.h"
#include "common/units.h"

namespace stalklab::lab {

inline constexpr double kPaperShearForce = 8.62;  // [N] measured mean maximum shear force (data README)

struct ShearRigSpec {
  geometry::ShearBladeParams blade = default_blade();  // razor blade (P/MORS-like)
  double slot = 1.0e-3;            // [m] gap in the support under the blade, across x; > blade thickness
  double support_length = 20e-3;   // [m] of each support half along x
  double support_width = 12e-3;    // [m] along y
  double support_thickness = 4e-3; // [m] along z; deeper than the blade goes (stroke - stalk diameter)
  dem::MaterialIndex material = 1;
  static geometry::ShearBladeParams default_blade() {
    geometry::ShearBladeParams b;
    b.width = 10e-3;               // covers the stalk (3.68 mm) with margin
    b.height = 8e-3;
    b.thickness = 0.3e-3;          // razor blade
    b.wedge_angle = units::radians(20.0);
    b.edge_radius = 0.0;
    return b;
  }
};

struct ShearSpec {
  dem::StalkSpec stalk = default_stalk();  // the default stalk (lab/stalk_params.h); torque feedback on
  ShearRigSpec rig;
  double stroke = 6e-3;            // [m]
  // [m/s] Slower than bending: the blade squeezes particles aside at deep overlaps, and the contact damping and
  // inertia of that flow make F_max rate-dependent above about 0.1 m/s (default stalk: 114.8 N at 0.4 m/s,
  // 89.7 N at 0.2 m/s, 84.2 N at 0.1 m/s). --check-rate reruns at half this speed.
  double blade_speed = 0.1;
  double local_damping = 0.3;      // Cundall alpha
  double ramp = 0.2e-3;            // [m] speed ramp (as BendSpec::ramp)
  bool bond_torque_feedback = true;
  bool elastic_contacts = false;   // restitution 1 at every contact (as BendSpec::elastic_contacts)
  double peak_filter_window = kPeakFilterWindow;  // [m] of blade travel (filtered_peak)
  bool raw_peak = false;           // F_max from the raw samples (as BendSpec::raw_peak)
  double dt = 0.0;                 // [s], 0 = automatic
  int curve_points = 400;
  SeveranceSpec severance;
  // [m] Once severed, the blade goes on this much further and the run ends (the rest of the stroke only moves
  // the pieces apart); < 0 runs the whole stroke.
  double stop_after_severance = 0.25e-3;
  double effective_ramp() const { return ramp < 0.2 * stroke ? ramp : 0.2 * stroke; }
  LoadProfile profile() const { return {blade_speed, effective_ramp(), stroke}; }
  void validate() const;           // throws std::invalid_argument naming the key
  // Every setting by name, the stalk's included (a checkpoint's settings, lab/checkpoint.h).
  nlohmann::json settings_json() const;
};

struct ShearPoint {
  double travel = 0.0;             // [m] blade travel from first touch
  double force = 0.0;              // [N] upward reaction on the blade
  double kinetic = 0.0;            // [J]
  double work = 0.0;               // [J] blade work on the particles
  int broken = 0;
  int pieces = 1;                  // pieces of substance of the stalk
  double force_mean = 0.0;         // [N] reaction averaged over the steps since the previous point
};

struct ShearResult {
  std::vector<ShearPoint> curve;
  // The headline peak: through the stated filter (lab/loading.h filtered_peak) unless ShearSpec::raw_peak.
  double f_max = 0.0;              // [N]
  double travel_at_f_max = 0.0;    // [m]
  double f_max_raw = 0.0;          // [N] the largest raw sample
  double travel_at_f_max_raw = 0.0;  // [m]
  FilteredPeak filtered;           // the filtered peak, whichever the headline is
  double energy = 0.0;             // [J] integral of blade power over the stroke
  bool severed = false;
  double travel_at_severance = -1.0;  // [m], -1 when not severed
  double time_at_severance = -1.0;    // [s]
  double travel_end = 0.0;         // [m] blade travel when the run ended (< stroke: stopped after severance)
  double crush_zone_width = 0.0;   // [m] 5-95 % spread of the broken bonds' x positions
  double kinetic_to_work_max = 0.0;
  double kinetic_to_work_to_peak_max = 0.0;  // the same up to the headline peak (lab/loading.h kQuasiStaticBound)
  bool quasi_static = true;  // kinetic_to_work_to_peak_max <= kQuasiStaticBound
  int particles = 0, bonds = 0, broken_bonds = 0;
  std::map<std::string, int> broken_by_mode;
  std::int64_t steps = 0;
  double dt = 0.0, wall_s = 0.0;
  int threads = 1;
  dem::TimeStepReport time_step;
  dem::StalkStats stalk;
  std::vector<dem::BreakEvent> breaks;
  BondUtilisation utilisation_at_f_max;  // how near the bonds were to breaking at the peak
  std::uint64_t state_hash = 0;    // Simulation::state_hash at the run's end
  std::int64_t resumed_from_step = -1;  // the stroke step of the checkpoint the run continued from; -1: none
  nlohmann::json summary(const ShearSpec& spec) const;
};

// Spread along x of the broken bonds between the 5th and 95th percentiles [m]; 0 with fewer than two.
double crush_zone_width(const std::vector<dem::BreakEvent>& breaks);

// What a run hands to a caller that wants to look at it while it runs (frames, snapshots).
struct ShearObserver {
  std::function<void(double fraction, const ShearResult&)> progress;   // about 100 times
  std::function<void(const dem::Simulation&, double travel)> sample;  // at every curve point
  StepObserver step;                                                  // after every step
  StalkObserver stalk;                                                // once, the stalk built, before the stroke
};

// With `checkpoints` (lab/checkpoint.h): writes checkpoints as its policy says, or continues the run of a
// checkpoint (refused, CheckpointError, when its settings or stalk differ from `spec`); a continued run's result
// equals the uninterrupted run's but for wall_s and resumed_from_step. The observer sees only the steps it runs.
ShearResult run_shear(const ShearSpec& spec, const ShearObserver& observer = {}, const RunCheckpoints& checkpoints = {});

}  // namespace stalklab::lab
