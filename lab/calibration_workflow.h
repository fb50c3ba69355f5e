// The calibration workflow of one bond torque-feedback setting: which stages of lab/calibration.h run, on which
// factor levels, packing seeds, search bounds, targets and tolerances, and the verification and loading-rate check
// that follow them. `stalklab calibrate` (apps/cmd_calibrate.cpp) runs it with separate processes and prints its
// progress and report; tests run it with synthetic executors.
//
// Order of the stages (each optional, as the plan says):
//   0. elasticity: optionally first k_t alone until Poisson's ratio is 0.26 (the ratio k_t/k_n sets it: 0.19 at
//      0.28, 0.24 at 0.15, 0.30 at 0.05 on the default packing), then the stiffness pair (k_n, k_t) scaled together
//      until the tensile modulus is E = 3.25e8 Pa (lab/tensile_test.h; their ratio, so Poisson's ratio, stays);
//   1. bending response-surface stage: Box–Behnken over (k_n, k_t, R_B), strengths held at the shear levels' centre;
//   2. shear response-surface stage: 3x3 over (sigma_max, tau_max), stiffness from stage 1;
//   3. direct search on the simulator, both targets at once (needs both tests);
//   4. verification of the result on packings no stage used, one test after the other;
//   5. the strength-scaling bound of the two verified means (both tests only);
//   6. the loading-rate check: the verification's first packing again at half the loading speed.
// The sequential plan (`stalklab calibrate targets`) gives each parameter its own measurement: stage 0, then the
// bending strength by one strength multiplier (sigma_max, tau_max together; a scale stage, lab/calibration.h),
// which leaves the modulus alone; no response surface and no direct search (both move the stiffness, which the
// modulus has fixed). The shear force's parameter is the fine zone's particle radius (a bond set does not hold
// it): with CalibrationPlan::zone_radius > 0 a zone stage scales it until the blade force is 8.62 N (bending and
// tensile runs stay on the coarse body: neither depends on the particle size, docs/calibration/bond_ratio_study.md),
// and the shear verification runs at the fitted radius; without it the shear force is verified as the stalk is.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "dem/model.h"
#include "lab/calibration.h"
#include "lab/doe.h"

namespace stalklab::lab {

// ---- packing seeds ----
// Every stage draws its packings from a range of its own, so that no packing serves two stages and the
// verification's packings (1..N) are ones that nothing was fitted or searched on. A design stage takes one seed per
// run (first seed, first seed + 1, ...); the ranges leave room for 999 runs or packings each.
inline constexpr std::uint64_t kBendingDesignFirstSeed = 1000;
inline constexpr std::uint64_t kShearDesignFirstSeed = 2000;
inline constexpr std::uint64_t kDirectFirstSeed = 3000;
inline constexpr std::uint64_t kVerificationFirstSeed = 1;
inline constexpr std::uint64_t kElasticityFirstSeed = 4000;  // the Poisson stage's too (the same tensile runs)
// The sequential plan's strength stage uses the bending design's range (a plan has one or the other).
inline constexpr std::uint64_t kStrengthFirstSeed = kBendingDesignFirstSeed;
inline constexpr std::uint64_t kZoneFirstSeed = 5000;     // the sequential plan's fine-zone stage
// The rate check reruns the verification's first packing, whose full-speed run the verification made already.
inline constexpr std::uint64_t kRateCheckSeed = kVerificationFirstSeed;

// ---- bounds of the direct search's multipliers (relative to its start bond set) ----
// From the response surfaces' answer the search stays near it; from a start file alone it may have to go further.
inline constexpr double kDirectLowerAfterDesigns = 0.6, kDirectUpperAfterDesigns = 1.6;
inline constexpr double kDirectLowerFromStart = 0.4, kDirectUpperFromStart = 2.5;

// ---- factor levels of a response-surface stage ----
struct DesignLevels {
  std::vector<Factor> factors;           // natural units (SI), named as to_string(BondField)
  std::vector<BondField> fields;         // the bond parameter each factor sets (one per factor)
};

// Built-in levels for StalkLab's default stalk (random packing, r = 0.2 mm). The paper's levels (Tables 3 and 6)
// were chosen for EDEM and its packing; on this stalk they give a bending strength about 2.7 times and a shear
// force about 10 times the measured ones (docs/validation/edem_crosscheck.md), so the design is centred where
// this engine meets the targets (found with single runs, see the calibration report). levels_from_file takes the
// paper's own tables instead.
DesignLevels builtin_bending_levels();   // k_n, k_t [N/m^3], R_B [m]
DesignLevels builtin_shear_levels();     // sigma_max, tau_max [Pa]

// The bond parameter a levels-table column names, by its prefix (kn, kt, Rj or R_B or rb, sigma, tau; SI values).
// Throws std::runtime_error naming the file, the column and the valid prefixes.
BondField field_of_column(const std::string& column, const std::string& file);

// A levels table (lab/design_table.h, a "code" column of -1/0/1 and one column per factor, e.g. the paper's
// Table 3 or Table 6); each factor is renamed after the bond parameter it sets.
DesignLevels levels_from_file(const std::string& file);

// ---- the plan ----
struct CalibrationPlan {
  bool bending = true;                   // calibrate and verify the bending strength (target 6.75 MPa)
  bool shear = true;                     // calibrate and verify the maximum shear force (target 8.62 N)
  bool elasticity = false;               // stage 0 and the tensile verification (target E = 3.25e8 Pa within 5 %)
  bool poisson = false;                  // with elasticity: k_t/k_n to Poisson's ratio 0.26 (5 %) first, and verified
  bool sequential = false;               // bending by a strength multiplier after stage 0; shear verified only
  bool direct_only = false;              // no response-surface stages: the direct search starts from the start set
  bool verify_only = false;              // no designs and no search: verify the start set as it is
  DesignLevels bending_levels = builtin_bending_levels();
  DesignLevels shear_levels = builtin_shear_levels();
  int bending_centre = 3;                // centre runs of the bending design (>= 1; each its own packing)
  int shear_centre = 2;                  // centre runs of the shear design (>= 1)
  int direct_seeds = 1;                  // packings averaged per direct-search evaluation (>= 1)
  int max_evaluations = 8;               // direct-search budget (simulator evaluations); 0: no direct search
  // Packings of every elasticity-stage evaluation (>= 1). The tensile modulus scatters by about 4 % between packings
  // of the default stalk (eight packings: 315 to 350 MPa at one bond set), and a tensile run is cheap (a 20 mm
  // segment, half a minute), so the stage and the tensile verification use eight.
  int elasticity_seeds = 8;
  int strength_seeds = 2;                // packings of every strength-stage and zone-stage evaluation (>= 1)
  // The sequential plan's zone stage: the fine zone's particle radius it starts from [m] (> 0 adds the stage to a
  // plan with shear; 0: none) and the coarse particle radius, which the zone must stay below (0.95 of it at most).
  double zone_radius = 0.0;
  double zone_radius_limit = 0.0;
  int scale_evaluations = 4;             // evaluations of each scale stage at most (>= 1)
  int verify_seeds = 3;                  // packings of the verification (>= 1): seeds 1..verify_seeds
  bool check_rate = true;                // the loading-rate check after the verification
  // The executor's bending responses are already linear zero-speed limits (of a run at the probe speed and one at
  // half of it), so the rate check adds no limit of its own.
  bool bending_zero_speed = false;

  bool designs() const { return !direct_only && !verify_only && !sequential; }
  bool search() const { return bending && shear && max_evaluations > 0 && !verify_only && !sequential; }
  std::vector<std::uint64_t> verification_seeds() const;  // kVerificationFirstSeed, +1, ... (verify_seeds of them)
  // The tensile (and Poisson) verification's: as many as the larger of verify_seeds and elasticity_seeds.
  std::vector<std::uint64_t> tensile_verification_seeds() const;
};

// The paper's target of a test (sigma_c [Pa], F_max [N] or E [Pa]) and the calibration's relative tolerance on it.
inline constexpr double kElasticityTolerance = 0.05;
inline constexpr double kPoissonTolerance = 0.05;       // relative: 0.247 to 0.273
double paper_target(CalibTest test);
double tolerance_of(CalibTest test);     // kBendingTolerance or kShearTolerance

// ---- the verdict on a set of measurements (stalklab validate) ----
// A stalk is verified against every measurement when each test's mean over the packings lies within its tolerance
// (tensile E 5 %, bending 2 %, shear 3 %), and for bending and shear the 95 % confidence half-width of the mean is
// at most kBendingCiBound / kShearCiBound of the target with the target inside the interval (enough packings that
// the means say something). Each test needs two packings or more for an interval.
inline constexpr double kBendingCiBound = 0.03;
inline constexpr double kShearCiBound = 0.04;

struct ValidationCheck {
  CalibTest test = CalibTest::kBending;
  int packings = 0;
  double mean = 0.0, target = 0.0, relative_error = 0.0, tolerance = 0.0;
  double ci95_relative = 0.0;            // NaN with fewer than two packings
  double ci_bound = 0.0;                 // NaN: no bound on the interval (tensile)
  bool within_tolerance = false, ci_within_bound = false, target_in_ci = false;
  bool passed = false;
};

struct ValidationVerdict {
  std::vector<ValidationCheck> checks;   // tensile, bending, shear (those with values)
  bool verified = false;                 // every test present and passed
  nlohmann::json to_json() const;        // {"tensile": {...}, "bending": {...}, "shear": {...}}
};

// The verdict on the three tests' values (E [Pa], sigma_c [Pa], F_max [N]); a test without values fails.
ValidationVerdict validation_verdict(const std::vector<double>& bending, const std::vector<double>& shear,
                                     const std::vector<double>& tensile);

// ---- the result ----
// One test of the loading-rate check: the verification's first packing at full and at half the loading speed.
struct RateCheck {
  CalibTest test = CalibTest::kBending;
  bool ok = false;                       // both runs succeeded
  std::string error;                     // the half-speed run's error when !ok (empty if only the full one failed)
  double full_speed = 0.0;               // response at the protocol's speed (sigma_c [Pa] or F_max [N])
  double half_speed = 0.0;               // response at half of it
  double relative_change = 0.0;          // half_speed / full_speed - 1
  // Bending only (and only when the responses are not limits already): linear_zero_speed_limit of the two [Pa].
  std::optional<double> linear_zero_speed;
};

struct SettingCalibration {
  bool torque_feedback = true;
  dem::BondParams start;                 // the bond set the workflow started from
  std::optional<ScaleStageResult> poisson_stage, elasticity_stage, strength_stage, zone_stage;
  double fine_radius = 0.0;              // [m] the zone stage's radius, the shear verification's (0: no zone stage)
  std::optional<DesignStageResult> bending_design, shear_design;
  std::optional<DirectStageResult> direct;
  std::optional<VerificationResult> bending_verification, shear_verification, tensile_verification,
      poisson_verification;
  std::optional<StrengthScalingBound> strength_bound;  // both tests verified and both means positive
  std::vector<RateCheck> rate_checks;    // bending first; empty when the plan has no rate check
  dem::BondParams bond;                  // the result: the last stage's bond set, the one verified
  bool passed = false;                   // every verified test within its tolerance

  // The setting's object in calibration.json: "poisson_stage", "elasticity_stage", "strength_stage", "zone_stage"
  // with "fine_radius_m", "<stage>_design", "direct", "verification_<test>",
  // "strength_scaling_bound", "rate_check_<test>" (successful checks only) where present, "bond", "passed".
  nlohmann::json to_json() const;
};

// Called as the stages start and finish (from the calling thread, between executor batches), so that a caller
// can report progress and keep each stage's outputs as soon as it exists. Every method does nothing by default.
class CalibrationObserver {
 public:
  virtual ~CalibrationObserver() = default;
  virtual void scale_started(const ScaleStageSpec& /*spec*/) {}
  virtual void scale_finished(const ScaleStageResult& /*result*/) {}
  virtual void design_started(const DesignStageSpec& /*spec*/) {}
  virtual void design_finished(const DesignStageResult& /*result*/) {}
  virtual void direct_started(const DirectStageSpec& /*spec*/) {}
  virtual void direct_finished(const DirectStageResult& /*result*/) {}
  virtual void verification_started(CalibTest /*test*/, const std::vector<std::uint64_t>& /*seeds*/) {}
  virtual void verification_finished(const VerificationResult& /*result*/) {}
  virtual void strength_bound_found(const StrengthScalingBound& /*bound*/, const VerificationResult& /*bending*/,
                                    const VerificationResult& /*shear*/) {}
  virtual void rate_check_started(std::uint64_t /*seed*/) {}
  virtual void rate_check_finished(const std::vector<RateCheck>& /*checks*/) {}
};

// Runs the plan for one torque-feedback setting from `start`: every run through `run`, the rate check's
// half-speed runs (both tests at half the loading speed) through `run_half_speed`, which may be empty when the
// plan has no rate check. Throws CalibrationError when a stage's runs fail (lab/calibration.h) and
// std::invalid_argument for a plan without a test, with verify_seeds (or a scale stage's seeds or evaluations) < 1,
// a sequential plan without the elasticity stage, a zone stage outside a sequential plan with shear or without a
// zone_radius_limit above zone_radius / 0.95, or a rate check but no half-speed executor. The verification's
// tests run as one batch (the executor runs them side by side).
SettingCalibration calibrate_setting(const CalibrationPlan& plan, const dem::BondParams& start, bool torque_feedback,
                                     const Executor& run, const Executor& run_half_speed,
                                     CalibrationObserver* observer = nullptr);

}  // namespace stalklab::lab
