// Calibration of the stalk's bond parameters against the paper's measurements, with StalkLab's own engine.
//
// The paper's method (its section 2.4), rerun: a Box–Behnken design on three-point bending over (k_n, k_t, R_B),
// a 3x3 design on shear over (sigma_max, tau_max), quadratic response surfaces, and the factor settings that
// minimise the relative error to the measured bending strength (6.75 MPa) and maximum shear force (8.62 N).
// StalkLab adds what the paper lacks:
//   - every run builds its own random packing (its own seed), and the centre point is repeated with different
//     seeds, so the residual holds the packing scatter and the lack-of-fit test has pure error to compare with;
//   - the two stages interact (weaker bonds also make the stalk fail earlier in bending), so a direct bounded
//     derivative-free search on the simulator itself (NLopt BOBYQA, lab/optimize.h) solves both targets at once,
//     starting from the surfaces' answer; each of its evaluations averages several packing seeds;
//   - the uncertainty of each parameter that the packing scatter implies;
//   - verification: the simulator rerun at the result with packing seeds not used before.
//
// This file is the method; it runs simulations through an Executor, so that tests drive it with synthetic
// responses and `stalklab calibrate` with separate processes (apps/cmd_calibrate.cpp).
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "dem/model.h"
#include "lab/doe.h"
#include "lab/optimize.h"
#include "lab/rsm.h"

namespace stalklab::lab {

// The protocols a calibration runs: three-point bending (response sigma_c [Pa]), the blade shear test (F_max [N])
// and the tensile test (lab/tensile_test.h), read for Young's modulus E [Pa] (kTensile) or for Poisson's ratio
// (kPoisson: the same run, its other response).
enum class CalibTest { kBending, kShear, kTensile, kPoisson };
const char* to_string(CalibTest t);       // "bending", "shear", "tensile", "poisson"
const char* response_key(CalibTest t);    // the summary.json key of the response: sigma_c_Pa, F_max_N, E_Pa, nu

// A bond parameter that a factor sets.
enum class BondField { kNormalStiffness, kShearStiffness, kRadius, kTensileStrength, kShearStrength };
const char* to_string(BondField f);      // "kn", "kt", "R_B", "sigma_max", "tau_max"
const char* unit_of(BondField f);        // "N/m^3", "m", "Pa"
double get(const dem::BondParams& b, BondField f);
void set(dem::BondParams& b, BondField f, double value);
// The five calibrated fields, keyed with their units (kn_N_per_m3, kt_N_per_m3, sigma_max_Pa, tau_max_Pa, R_B_m).
nlohmann::json bond_to_json(const dem::BondParams& b);

// One simulator run a stage asks for.
struct RunRequest {
  CalibTest test = CalibTest::kBending;
  dem::BondParams bond;
  std::uint64_t seed = 1;                // packing seed
  bool torque_feedback = true;
  // Shear only: the particle radius of the fine zone the blade cuts through [m] (dem::StalkSpec::fine_radius);
  // 0: the stalk as the executor's stalk spec builds it. The zone stage varies it; bending and tensile runs keep 0.
  double fine_radius = 0.0;
};

struct RunResponse {
  bool ok = false;
  double value = 0.0;                    // bending: sigma_c [Pa]; shear: F_max [N]; tensile: E [Pa]
  std::string error;                     // when !ok
  nlohmann::json summary;                // the run's summary.json (may be empty)
};

// Runs a batch (in parallel where it can) and returns one response per request, in order.
using Executor = std::function<std::vector<RunResponse>(const std::vector<RunRequest>&)>;

// A stage's runs did not all succeed: the fit is not made on the rest (the failed runs are listed).
class CalibrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// ---- response-surface stage ----
struct DesignStageSpec {
  std::string name;                      // "bending" or "shear"
  CalibTest test = CalibTest::kBending;
  std::vector<BondField> fields;         // one per factor
  std::vector<Factor> factors;           // natural units (SI)
  Eigen::MatrixXd coded;                 // the design, coded units (rows = runs)
  std::vector<std::uint64_t> seeds;      // packing seed of each run (centre repeats differ)
  dem::BondParams base;                  // the other bond parameters
  bool torque_feedback = true;
  double target = 0.0;                   // sigma_c [Pa] or F_max [N]
  ModelKind model = ModelKind::kQuadratic;
};

// A Box–Behnken design (k = 3) or a 3^k full factorial (k = 2), with `n_centre` centre runs in all, and a
// distinct packing seed for every run (first_seed, first_seed + 1, ...).
DesignStageSpec make_design_stage(std::string name, CalibTest test, std::vector<BondField> fields,
                                  std::vector<Factor> factors, int n_centre, std::uint64_t first_seed,
                                  const dem::BondParams& base, bool torque_feedback, double target);

struct ParameterSpread {
  std::string name;                      // factor name
  double value = 0.0;                    // natural units
  double sd = 0.0;                       // 1-sigma that the seed scatter implies (this factor alone)
};

struct DesignStageResult {
  DesignStageSpec spec;
  Eigen::MatrixXd natural;               // the design in natural units
  std::vector<RunResponse> responses;
  ResponseSurface surface;               // in coded units
  TargetSearchResult optimum;            // coded
  std::vector<double> optimum_natural;
  dem::BondParams bond;                  // base with the optimum's factors
  double seed_sd = 0.0;                  // SD of the centre repeats (pure error), response units
  std::vector<ParameterSpread> spread;   // per factor: seed_sd / |d response / d factor| at the optimum
  nlohmann::json to_json() const;
};

// Runs the design through `run`, fits, and finds the setting that meets the target. Throws CalibrationError
// naming the failed runs when any run fails (the others stay wherever the executor keeps them).
DesignStageResult run_design_stage(const DesignStageSpec& spec, const Executor& run);

// ---- direct stage: both targets at once on the simulator ----
struct DirectVariable {
  std::string name;                      // e.g. "stiffness", "strength"
  std::vector<BondField> fields;         // multiplied together (their ratios stay)
  double lower = 0.5, upper = 2.0;       // bounds of the multiplier
};

struct DirectTarget {
  CalibTest test = CalibTest::kBending;
  double target = 0.0;
  double tolerance = 0.02;               // relative; the search stops once every target is within half of it
};

struct DirectStageSpec {
  dem::BondParams start;                 // multipliers are relative to this
  std::vector<DirectVariable> variables;
  std::vector<DirectTarget> targets;
  std::vector<std::uint64_t> seeds;      // each evaluation averages these packings (common to all evaluations)
  bool torque_feedback = true;
  int max_evaluations = 12;
  double initial_step = 0.15;            // fraction of each log-multiplier range
};

struct DirectEvaluation {
  std::vector<double> multipliers;
  std::vector<double> means;             // per target, mean over seeds
  std::vector<double> sds;               // per target, SD over seeds
  double objective = 0.0;                // sum of squared relative errors
};

struct DirectStageResult {
  DirectStageSpec spec;
  std::vector<DirectEvaluation> history;
  std::size_t best = 0;                  // index into history
  dem::BondParams bond;                  // at the best point
  std::vector<ParameterSpread> spread;   // per variable: from the local Jacobian and the seed SD of the mean
  std::string status;                    // NLopt's
  nlohmann::json to_json() const;
};

DirectStageResult run_direct_stage(const DirectStageSpec& spec, const Executor& run);

// ---- scale stage: one target, one multiplier ----
// One response set by one multiplier of a group of bond fields (their ratios stay): the stiffness pair (k_n, k_t)
// sets the tensile modulus, the strength pair (sigma_max, tau_max) the bending strength. Or, instead of bond
// fields, the fine zone's particle radius (ScaleStageSpec::fine_radius > 0): it sets the blade force, which goes
// like r^0.64 at fixed strengths while the bending strength does not depend on r (kBladeForceRadiusExponent). Each evaluation averages
// the same packings (common random numbers, so that the packing scatter does not move the search). The search
// assumes a power law, response ~ m^p: the first step takes p = spec.exponent (1 for both pairs: a bonded network's
// modulus is linear in the bond stiffness at a fixed k_t/k_n, and an elastic-brittle network's failure load is
// linear in a common strength factor; about -0.4 for Poisson's ratio against k_t alone), every later one the secant
// slope of log response on log m of the last two evaluations (its magnitude kept within [0.2, 5] |p| and its sign
// p's, so that noise cannot send it far). It stops once the mean is within half the
// tolerance (so that the verification on other packings has the other half for the packing scatter) or after
// max_evaluations. Multipliers stay within [lower, upper].
struct ScaleStageSpec {
  std::string name;                      // "elasticity", "strength"
  CalibTest test = CalibTest::kTensile;
  std::vector<BondField> fields;         // multiplied together (empty when fine_radius > 0)
  dem::BondParams start;                 // the multiplier is relative to this
  // > 0: the stage multiplies this fine-zone particle radius [m] (RunRequest::fine_radius) instead of bond fields;
  // shear only, the bond set stays `start`.
  double fine_radius = 0.0;
  std::vector<std::uint64_t> seeds;      // packings of every evaluation
  bool torque_feedback = true;
  double target = 0.0;                   // response units (E [Pa], sigma_c [Pa], F_max [N])
  double tolerance = 0.05;               // relative; the stage aims at half of it
  double exponent = 1.0;                 // d log(response) / d log(m) assumed for the first step (!= 0)
  int max_evaluations = 4;               // >= 1
  double lower = 0.05, upper = 20.0;     // bounds of the multiplier
  // Throws std::invalid_argument naming the field and what would be valid.
  void validate() const;
};

struct ScaleEvaluation {
  double multiplier = 1.0;
  std::vector<RunResponse> responses;    // one per seed
  double mean = 0.0, sd = 0.0;           // of the responses' values
  double relative_error = 0.0;           // mean / target - 1
};

struct ScaleStageResult {
  ScaleStageSpec spec;
  std::vector<ScaleEvaluation> history;
  std::size_t best = 0;                  // the evaluation nearest the target
  dem::BondParams bond;                  // start with the best multiplier
  double fine_radius = 0.0;              // [m] the spec's fine radius times the best multiplier (0: a bond stage)
  double exponent = 0.0;                 // the last secant slope measured (NaN with one evaluation)
  bool converged = false;                // the best mean is within half the tolerance
  nlohmann::json to_json() const;
};

// The blade force's exponent in the particle radius at fixed bond strengths, F_max ~ r^0.64 (measured over
// r = 0.12-0.4 mm: docs/calibration/bond_ratio_study.md); the zone stage's first step.
inline constexpr double kBladeForceRadiusExponent = 0.64;

// Throws CalibrationError naming the failed runs when a run fails, std::invalid_argument for a bad spec.
ScaleStageResult run_scale_stage(const ScaleStageSpec& spec, const Executor& run);

// ---- verification ----
struct VerificationResult {
  CalibTest test = CalibTest::kBending;
  double target = 0.0, tolerance = 0.0;
  std::vector<std::uint64_t> seeds;
  std::vector<double> values;
  double mean = 0.0, sd = 0.0, relative_error = 0.0;
  bool passed = false;                   // |relative_error| <= tolerance
  // What the packing scatter allows one to say: the 95 % confidence half-width of the mean (Student t, n - 1
  // DOF; NaN for one packing), as a fraction of the target, and the packings at which that half-width would
  // equal the tolerance at this scatter (normal approximation; 0 when unknown).
  double ci95_relative = std::numeric_limits<double>::quiet_NaN();
  int packings_for_tolerance = 0;
  nlohmann::json to_json() const;
};

// The runs of one test's verification: one request per seed (fine_radius as RunRequest's).
std::vector<RunRequest> verification_requests(CalibTest test, const dem::BondParams& bond, bool torque_feedback,
                                              const std::vector<std::uint64_t>& seeds, double fine_radius = 0.0);
// The verification of those requests' responses (throws CalibrationError naming the failed runs).
VerificationResult verification_of(const std::vector<RunRequest>& requests, const std::vector<RunResponse>& responses,
                                   double target, double tolerance);
VerificationResult verify(CalibTest test, const dem::BondParams& bond, bool torque_feedback,
                          const std::vector<std::uint64_t>& seeds, double target, double tolerance,
                          const Executor& run, double fine_radius = 0.0);

// The calibration's acceptance tolerances on the paper's two means (issue: bending within 2 %, shear within 3 %).
inline constexpr double kBendingTolerance = 0.02;
inline constexpr double kShearTolerance = 0.03;

// What scaling sigma_max and tau_max together can reach when both tests are verified.
//
// Both protocols end in bond breaks, so a common strength factor s multiplies both responses alike (measured:
// docs/calibration/bond_ratio_study.md). With a = bending mean / target and b = shear mean / target, the errors
// after scaling are s a - 1 and s b - 1. Their largest magnitude is smallest at s = 2 / (a + b), where both equal
// +-(a - b) / (a + b): the ratio q = bending / shear of the means against the targets' q*, e = |q - q*| / (q + q*).
// Both tolerances can be met by some s exactly when [(1 - t_a) / a, (1 + t_a) / a] and [(1 - t_b) / b,
// (1 + t_b) / b] overlap, that is when q / q* lies in [(1 - t_a) / (1 + t_b), (1 + t_a) / (1 - t_b)].
struct StrengthScalingBound {
  double ratio = 0.0;           // q: bending mean / shear mean (Pa/N)
  double target_ratio = 0.0;    // q*: bending target / shear target
  double best_scale = 0.0;      // s = 2 / (a + b)
  double best_error = 0.0;      // e: |error| of both tests at best_scale
  double ratio_low = 0.0, ratio_high = 0.0;  // the q range in which both tolerances are reachable
  bool reachable = false;       // some s meets both tolerances
  double scale_low = 0.0, scale_high = 0.0;  // those s (valid only when reachable)
  nlohmann::json to_json() const;
};

// Throws std::invalid_argument unless the means and targets are positive and the tolerances lie in [0, 1).
StrengthScalingBound strength_scaling_bound(double bending_mean, double bending_target, double bending_tolerance,
                                            double shear_mean, double shear_target, double shear_tolerance);

// The bound against the paper's two targets and the calibration's tolerances; none when a mean is not positive
// (e.g. a blade that met no force), since such a pair has no ratio.
std::optional<StrengthScalingBound> paper_strength_scaling_bound(double bending_mean, double shear_mean);

// The 95 % confidence half-width of the mean of `values` (Student t, n - 1 DOF) in their units, and as a fraction of
// `target`; NaN for fewer than two values.
double ci95_half_width(const std::vector<double>& values);
double ci95_relative_of(const std::vector<double>& values, double target);
inline constexpr double kNormal975 = 1.959963985;  // the normal distribution's 97.5 % quantile (two-sided 95 %)

// Mean and sample standard deviation (0 for fewer than two values).
void mean_sd(const std::vector<double>& v, double& mean, double& sd);

}  // namespace stalklab::lab
