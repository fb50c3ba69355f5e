// Uniaxial tension of a stalk segment at small strain: the elastic targets of the calibration (issue "Calibration
// to every measurement": E = 3.25e8 Pa, Poisson's ratio 0.26; the paper measured them on 20 mm segments). The
// particles whose centres lie within `grip_length` of either end are held by the grips (dem::State::fixed): the left
// grip stays, the right one moves along +x at the profile's speed (ramped). Output: the stress–strain curve and
//   E  = slope of sigma = F / A (A = pi D^2 / 4, the nominal section) against the gauge strain,
//   nu = -slope of the lateral strain against the gauge strain,
// both least-squares fits over the samples past the ramp. The strains are measured as an extensometer does, away
// from the grips: the gauge strain from the mean axial displacement of the particles in two slabs at
// x = L/2 -+ gauge/2, the lateral strain from the radial displacement of the particles between them (the uniform
// radial strain that fits them best, sum d_i rho_i / sum rho_i^2). The grips' reaction F is the mean of the two
// grips' (equal in a quasi-static run). The strain from the grips' travel over their gap is reported beside it.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "dem/simulation.h"
#include "dem/stalk_builder.h"
#include "lab/loading.h"
#include "lab/stalk_params.h"

namespace stalklab::lab {

inline constexpr double kPaperYoungsModulus = 3.25e8;  // [Pa] paper: tensile tests of the stalk
inline constexpr double kPaperPoissonRatio = 0.26;     // [-] paper

struct TensileSpec {
  dem::StalkSpec stalk = tensile_stalk();  // the default stalk, 20 mm long (the paper's segments)
  double grip_length = 2e-3;     // [m] particles with centres within this of an end are gripped
  double gauge_length = 0.0;     // [m] extensometer slab distance; 0: half the stalk's length
  double strain = 2e-3;          // [-] grip travel over the grips' gap at the end of the stroke (small strain)
  double speed = 0.01;           // [m/s] grip speed after the ramp (quasi-static: see docs/protocols.md)
  double ramp_fraction = 0.2;    // [-] of the travel over which the speed ramps up; the fits start past it
  double local_damping = 0.3;    // Cundall alpha
  bool bond_torque_feedback = true;
  double dt = 0.0;               // [s], 0 = automatic
  int curve_points = 200;
  static dem::StalkSpec tensile_stalk();
  // Throws std::invalid_argument naming the setting ("tensile.grip_length", ...) and what would be valid.
  void validate() const;
  nlohmann::json settings_json() const;
};

struct TensilePoint {
  double time = 0.0;            // [s]
  double travel = 0.0;          // [m] right grip's travel
  double force = 0.0;           // [N] mean of the two grips' reactions (tension positive)
  double force_mean = 0.0;      // [N] the same, averaged over the steps since the previous sample
  double stress = 0.0;          // [Pa] force / nominal section
  double strain = 0.0;          // [-] gauge (extensometer) strain
  double lateral_strain = 0.0;  // [-] radial strain of the gauge section
  double kinetic = 0.0;         // [J]
  double work = 0.0;            // [J] grips' work on the particles
  int broken = 0;
};

struct TensileResult {
  std::vector<TensilePoint> curve;
  double youngs_modulus = 0.0;         // [Pa] fit of stress on gauge strain past the ramp
  double youngs_modulus_r2 = 0.0;      // coefficient of determination of that fit
  double youngs_modulus_grips = 0.0;   // [Pa] the same against the grips' travel / their gap
  double poisson_ratio = 0.0;          // [-] -fit of lateral on gauge strain
  double grip_gap = 0.0;               // [m] between the grips' innermost particle centres
  double gauge_length = 0.0;           // [m] between the slabs' mean initial positions
  int gripped_left = 0, gripped_right = 0, gauge_particles = 0, section_particles = 0;
  int particles = 0, bonds = 0;
  dem::StalkStats stalk;
  double dt = 0.0;
  dem::TimeStepReport time_step;
  int threads = 1;
  std::int64_t steps = 0;
  std::vector<dem::BreakEvent> breaks;
  int broken_bonds = 0;
  std::map<std::string, int> broken_by_mode;
  double wall_s = 0.0;
  double kinetic_to_work_max = 0.0;
  double kinetic_to_work_to_peak_max = 0.0;  // over the whole stroke (the last sample is the "peak")
  bool quasi_static = true;
  std::uint64_t state_hash = 0;
  nlohmann::json summary(const TensileSpec& spec) const;  // the summary.json object (keys carry units)
};

// progress(fraction of the stroke done, result so far); called about 100 times.
using TensileProgress = std::function<void(double, const TensileResult&)>;
TensileResult run_tensile(const TensileSpec& spec, const TensileProgress& progress = {}, const StepObserver& on_step = {},
                          const StalkObserver& on_stalk = {});

// The least-squares line y = a + b x through (x_i, y_i): slope b, intercept a and R^2 (1 for a perfect fit; 0 when
// y is constant). Fewer than two points, or x constant: slope 0.
struct LineFit {
  double slope = 0.0, intercept = 0.0, r2 = 0.0;
};
LineFit fit_line(const std::vector<double>& x, const std::vector<double>& y);

}  // namespace stalklab::lab
