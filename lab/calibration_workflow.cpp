#include "lab/calibration_workflow.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <tuple>

#include "lab/bend_test.h"
#include "lab/design_table.h"
#include "lab/shear_test.h"
#include "lab/tensile_test.h"

namespace stalklab::lab {

DesignLevels builtin_bending_levels() {
  return {{{"kn", 1.5e11, 2.5e11, 3.5e11}, {"kt", 0.4e11, 0.8e11, 1.2e11}, {"R_B", 0.14e-3, 0.16e-3, 0.18e-3}},
          {BondField::kNormalStiffness, BondField::kShearStiffness, BondField::kRadius}};
}

DesignLevels builtin_shear_levels() {
  return {{{"sigma_max", 0.8e7, 1.2e7, 1.6e7}, {"tau_max", 2.0e6, 4.0e6, 6.0e6}},
          {BondField::kTensileStrength, BondField::kShearStrength}};
}

BondField field_of_column(const std::string& column, const std::string& file) {
  auto starts = [&](const char* p) { return column.rfind(p, 0) == 0; };
  if (starts("kn")) return BondField::kNormalStiffness;
  if (starts("kt")) return BondField::kShearStiffness;
  if (starts("Rj") || starts("R_B") || starts("rb")) return BondField::kRadius;
  if (starts("sigma")) return BondField::kTensileStrength;
  if (starts("tau")) return BondField::kShearStrength;
  throw std::runtime_error(file + ": column '" + column +
                           "' names no bond parameter (valid prefixes: kn, kt, Rj or R_B, sigma, tau; SI units)");
}

DesignLevels levels_from_file(const std::string& file) {
  DesignLevels l;
  l.factors = factors_from_levels_table(read_design_table(file), "code");
  for (Factor& f : l.factors) {
    l.fields.push_back(field_of_column(f.name, file));
    f.name = to_string(l.fields.back());
  }
  return l;
}

namespace {
// first, first + 1, ... (n of them)
std::vector<std::uint64_t> consecutive_seeds(std::uint64_t first, int n) {
  std::vector<std::uint64_t> seeds;
  for (int s = 0; s < n; ++s) seeds.push_back(first + static_cast<std::uint64_t>(s));
  return seeds;
}
}  // namespace

std::vector<std::uint64_t> CalibrationPlan::tensile_verification_seeds() const {
  return consecutive_seeds(kVerificationFirstSeed, std::max(verify_seeds, elasticity_seeds));
}

std::vector<std::uint64_t> CalibrationPlan::verification_seeds() const {
  return consecutive_seeds(kVerificationFirstSeed, verify_seeds);
}

double paper_target(CalibTest test) {
  switch (test) {
    case CalibTest::kBending: return kPaperBendingStrength;
    case CalibTest::kShear: return kPaperShearForce;
    case CalibTest::kTensile: return kPaperYoungsModulus;
    case CalibTest::kPoisson: return kPaperPoissonRatio;
  }
  return 0.0;
}

double tolerance_of(CalibTest test) {
  switch (test) {
    case CalibTest::kBending: return kBendingTolerance;
    case CalibTest::kShear: return kShearTolerance;
    case CalibTest::kTensile: return kElasticityTolerance;
    case CalibTest::kPoisson: return kPoissonTolerance;
  }
  return 0.0;
}

ValidationVerdict validation_verdict(const std::vector<double>& bending, const std::vector<double>& shear,
                                     const std::vector<double>& tensile) {
  ValidationVerdict v;
  v.verified = true;
  const double none = std::numeric_limits<double>::quiet_NaN();
  for (auto [test, values, bound] : {std::tuple{CalibTest::kTensile, &tensile, none},
                                     std::tuple{CalibTest::kBending, &bending, kBendingCiBound},
                                     std::tuple{CalibTest::kShear, &shear, kShearCiBound}}) {
    ValidationCheck c;
    c.test = test;
    c.packings = static_cast<int>(values->size());
    c.target = paper_target(test);
    c.tolerance = tolerance_of(test);
    c.ci_bound = bound;
    if (values->empty()) {
      c.ci95_relative = none;
      v.checks.push_back(c);
      v.verified = false;
      continue;
    }
    double sd;
    mean_sd(*values, c.mean, sd);
    c.relative_error = c.mean / c.target - 1.0;
    c.ci95_relative = ci95_relative_of(*values, c.target);
    c.within_tolerance = std::abs(c.relative_error) <= c.tolerance;
    const bool has_ci = std::isfinite(c.ci95_relative);
    c.ci_within_bound = std::isnan(bound) || (has_ci && c.ci95_relative <= bound);
    c.target_in_ci = has_ci && std::abs(c.relative_error) <= c.ci95_relative;
    c.passed = c.within_tolerance && c.ci_within_bound && (std::isnan(bound) || c.target_in_ci);
    v.verified = v.verified && c.passed;
    v.checks.push_back(c);
  }
  return v;
}

nlohmann::json ValidationVerdict::to_json() const {
  nlohmann::json j = nlohmann::json::object();
  auto num = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
  for (const ValidationCheck& c : checks)
    j[to_string(c.test)] = {{"packings", c.packings}, {"mean", c.mean}, {"target", c.target},
                            {"relative_error", c.relative_error}, {"tolerance", c.tolerance},
                            {"ci95_relative", num(c.ci95_relative)}, {"ci95_bound", num(c.ci_bound)},
                            {"within_tolerance", c.within_tolerance}, {"ci_within_bound", c.ci_within_bound},
                            {"target_in_ci", c.target_in_ci}, {"passed", c.passed}};
  return j;
}

nlohmann::json SettingCalibration::to_json() const {
  nlohmann::json j;
  if (poisson_stage) j["poisson_stage"] = poisson_stage->to_json();
  if (elasticity_stage) j["elasticity_stage"] = elasticity_stage->to_json();
  if (strength_stage) j["strength_stage"] = strength_stage->to_json();
  if (zone_stage) {
    j["zone_stage"] = zone_stage->to_json();
    j["fine_radius_m"] = fine_radius;
  }
  for (const std::optional<DesignStageResult>* d : {&bending_design, &shear_design})
    if (*d) j[(*d)->spec.name + "_design"] = (*d)->to_json();
  if (direct) j["direct"] = direct->to_json();
  for (const std::optional<VerificationResult>* v :
       {&tensile_verification, &poisson_verification, &bending_verification, &shear_verification})
    if (*v) j[std::string("verification_") + to_string((*v)->test)] = (*v)->to_json();
  if (strength_bound) j["strength_scaling_bound"] = strength_bound->to_json();
  for (const RateCheck& c : rate_checks) {
    if (!c.ok) continue;
    nlohmann::json& rc = j[std::string("rate_check_") + to_string(c.test)];
    rc = {{"full_speed", c.full_speed}, {"half_speed", c.half_speed}, {"relative_change", c.relative_change}};
    if (c.linear_zero_speed) rc["linear_zero_speed"] = *c.linear_zero_speed;
  }
  j["bond"] = bond_to_json(bond);
  j["passed"] = passed;
  return j;
}

SettingCalibration calibrate_setting(const CalibrationPlan& plan, const dem::BondParams& start, bool torque_feedback,
                                     const Executor& run, const Executor& run_half_speed,
                                     CalibrationObserver* observer) {
  if (!plan.bending && !plan.shear && !plan.elasticity)
    throw std::invalid_argument("calibration plan: no test (bending, shear or the elasticity stage)");
  if (plan.sequential && !plan.elasticity)
    throw std::invalid_argument("calibration plan: the sequential plan starts with the elasticity stage");
  if (plan.poisson && !plan.elasticity)
    throw std::invalid_argument("calibration plan: the Poisson stage belongs to the elasticity stage");
  for (auto [name, n] : {std::pair{"elasticity_seeds", plan.elasticity_seeds}, {"strength_seeds", plan.strength_seeds},
                         {"scale_evaluations", plan.scale_evaluations}})
    if (n < 1) throw std::invalid_argument("calibration plan: " + std::string(name) + " " + std::to_string(n) + " (valid: >= 1)");
  if (plan.verify_seeds < 1)
    throw std::invalid_argument("calibration plan: verify_seeds " + std::to_string(plan.verify_seeds) +
                                " (valid: >= 1)");
  if (plan.zone_radius > 0.0 && (!plan.sequential || !plan.shear))
    throw std::invalid_argument("calibration plan: the zone stage belongs to the sequential plan with shear");
  if (plan.zone_radius > 0.0 && !(plan.zone_radius < 0.95 * plan.zone_radius_limit))
    throw std::invalid_argument("calibration plan: zone_radius " + std::to_string(plan.zone_radius * 1e3) +
                                " mm (valid: below 0.95 of the coarse particle radius, " +
                                std::to_string(plan.zone_radius_limit * 1e3) + " mm)");
  if (plan.check_rate && !run_half_speed)
    throw std::invalid_argument("calibration plan: a rate check needs a half-speed executor");
  CalibrationObserver none;
  CalibrationObserver& obs = observer ? *observer : none;
  SettingCalibration R;
  R.torque_feedback = torque_feedback;
  R.start = start;
  dem::BondParams bond = start;

  // `zone`: the stage scales this fine-zone radius [m] instead of `fields`, within [lower, upper] times it.
  struct ZoneKnob {
    double radius = 0.0, lower = 0.0, upper = 0.0;
  };
  auto scale_stage = [&](std::string name, CalibTest test, std::vector<BondField> fields, std::uint64_t first_seed,
                         int seeds, double exponent = 1.0, ZoneKnob zone = {}) {
    ScaleStageSpec spec;
    spec.exponent = exponent;
    spec.name = std::move(name);
    spec.test = test;
    spec.fields = std::move(fields);
    spec.start = bond;
    spec.seeds = consecutive_seeds(first_seed, seeds);
    spec.torque_feedback = torque_feedback;
    spec.target = paper_target(test);
    spec.tolerance = tolerance_of(test);
    spec.max_evaluations = plan.scale_evaluations;
    if (zone.radius > 0.0) {
      spec.fine_radius = zone.radius;
      spec.lower = zone.lower;
      spec.upper = zone.upper;
    }
    obs.scale_started(spec);
    ScaleStageResult r = run_scale_stage(spec, run);
    obs.scale_finished(r);
    bond = r.bond;
    return r;
  };
  // Poisson's ratio against k_t alone: nu ~ (k_t)^-0.38 between k_t/k_n 0.28 and 0.15 on the default packing.
  if (plan.poisson && !plan.verify_only)
    R.poisson_stage = scale_stage("poisson", CalibTest::kPoisson, {BondField::kShearStiffness}, kElasticityFirstSeed,
                                  plan.elasticity_seeds, -0.4);
  if (plan.elasticity && !plan.verify_only)
    R.elasticity_stage = scale_stage("elasticity", CalibTest::kTensile,
                                     {BondField::kNormalStiffness, BondField::kShearStiffness}, kElasticityFirstSeed,
                                     plan.elasticity_seeds);
  if (plan.sequential && plan.bending && !plan.verify_only)
    R.strength_stage = scale_stage("strength", CalibTest::kBending,
                                   {BondField::kTensileStrength, BondField::kShearStrength}, kStrengthFirstSeed,
                                   plan.strength_seeds);
  // The fine zone's radius to the blade force, the strengths just set (F_max ~ r^0.64: kBladeForceRadiusExponent).
  // The bounds keep the zone finer than the coarse body and no finer than a quarter of the start.
  if (plan.zone_radius > 0.0 && !plan.verify_only) {
    R.zone_stage = scale_stage("zone", CalibTest::kShear, {}, kZoneFirstSeed, plan.strength_seeds,
                               kBladeForceRadiusExponent,
                               {plan.zone_radius, 0.25, 0.95 * plan.zone_radius_limit / plan.zone_radius});
    R.fine_radius = R.zone_stage->fine_radius;
  } else if (plan.zone_radius > 0.0) {
    R.fine_radius = plan.zone_radius;  // --verify-only: the zone as given
  }

  auto design = [&](const DesignStageSpec& spec) {
    obs.design_started(spec);
    DesignStageResult r = run_design_stage(spec, run);
    obs.design_finished(r);
    bond = r.bond;
    return r;
  };
  if (plan.bending && plan.designs()) {
    dem::BondParams base = bond;
    if (plan.shear)  // strengths at the shear design's centre, where the shear stage will look
      for (std::size_t j = 0; j < plan.shear_levels.factors.size(); ++j)
        set(base, plan.shear_levels.fields[j], plan.shear_levels.factors[j].centre);
    R.bending_design = design(make_design_stage("bending", CalibTest::kBending, plan.bending_levels.fields,
                                                plan.bending_levels.factors, plan.bending_centre,
                                                kBendingDesignFirstSeed, base, torque_feedback,
                                                kPaperBendingStrength));
  }
  if (plan.shear && plan.designs()) {
    R.shear_design = design(make_design_stage("shear", CalibTest::kShear, plan.shear_levels.fields,
                                              plan.shear_levels.factors, plan.shear_centre, kShearDesignFirstSeed,
                                              bond, torque_feedback, kPaperShearForce));
  }
  if (plan.search()) {
    DirectStageSpec d;
    d.start = bond;
    const double lo = plan.designs() ? kDirectLowerAfterDesigns : kDirectLowerFromStart;
    const double hi = plan.designs() ? kDirectUpperAfterDesigns : kDirectUpperFromStart;
    // Three multipliers: the stiffness pair and the strength pair keep their ratios; the third moves k_t alone,
    // i.e. the ratio k_t/k_n, which sets how much of a bond's load an inclined bond carries in shear
    // (tau/sigma = (k_t/k_n) tan theta under affine strain). Both targets scale with tau_max alike, so only the
    // ratio can move bending against shear.
    d.variables = {{"stiffness (k_n, k_t)", {BondField::kNormalStiffness, BondField::kShearStiffness}, lo, hi},
                   {"strength (sigma_max, tau_max)", {BondField::kTensileStrength, BondField::kShearStrength}, lo, hi},
                   {"shear stiffness alone (k_t/k_n)", {BondField::kShearStiffness}, lo, hi}};
    for (CalibTest t : {CalibTest::kBending, CalibTest::kShear})
      d.targets.push_back({t, paper_target(t), tolerance_of(t)});
    d.seeds = consecutive_seeds(kDirectFirstSeed, plan.direct_seeds);
    d.torque_feedback = torque_feedback;
    d.max_evaluations = plan.max_evaluations;
    obs.direct_started(d);
    R.direct = run_direct_stage(d, run);
    obs.direct_finished(*R.direct);
    bond = R.direct->bond;
  }

  // Verification with packings that no stage above used.
  std::vector<CalibTest> tests;
  if (plan.elasticity) tests.push_back(CalibTest::kTensile);
  if (plan.poisson) tests.push_back(CalibTest::kPoisson);  // the tensile runs again, read for nu
  if (plan.bending) tests.push_back(CalibTest::kBending);
  if (plan.shear) tests.push_back(CalibTest::kShear);
  const std::vector<std::uint64_t> vseeds = plan.verification_seeds();
  R.passed = true;
  const std::vector<std::uint64_t> tseeds = plan.tensile_verification_seeds();
  // One batch for every test, so that the executor keeps its workers busy across tests. The Poisson reading is
  // the tensile runs' other response: the same runs, asked for after the batch (the executor's cache serves them;
  // in the batch they would be two jobs of one run folder).
  std::vector<std::vector<RunRequest>> parts;
  std::vector<RunRequest> batch;
  for (CalibTest t : tests) {
    const bool tensile = t == CalibTest::kTensile || t == CalibTest::kPoisson;
    parts.push_back(verification_requests(t, bond, torque_feedback, tensile ? tseeds : vseeds,
                                          t == CalibTest::kShear ? R.fine_radius : 0.0));
    obs.verification_started(t, tensile ? tseeds : vseeds);
    if (t != CalibTest::kPoisson) batch.insert(batch.end(), parts.back().begin(), parts.back().end());
  }
  const std::vector<RunResponse> responses = run(batch);
  if (responses.size() != batch.size())
    throw CalibrationError("verification: the executor returned " + std::to_string(responses.size()) +
                           " responses for " + std::to_string(batch.size()) + " runs");
  std::size_t at = 0;
  for (std::size_t k = 0; k < tests.size(); ++k) {
    const CalibTest t = tests[k];
    std::vector<RunResponse> part;
    if (t == CalibTest::kPoisson) {
      part = run(parts[k]);
    } else {
      part.assign(responses.begin() + static_cast<std::ptrdiff_t>(at),
                  responses.begin() + static_cast<std::ptrdiff_t>(at + parts[k].size()));
      at += parts[k].size();
    }
    const VerificationResult v = verification_of(parts[k], part, paper_target(t), tolerance_of(t));
    obs.verification_finished(v);
    R.passed = R.passed && v.passed;
    (t == CalibTest::kBending ? R.bending_verification
     : t == CalibTest::kShear ? R.shear_verification
     : t == CalibTest::kTensile ? R.tensile_verification : R.poisson_verification) = v;
  }
  // Whether a common strength factor could close both errors: the ratio of the two means decides it.
  if (R.bending_verification && R.shear_verification) {
    R.strength_bound = paper_strength_scaling_bound(R.bending_verification->mean, R.shear_verification->mean);
    if (R.strength_bound) obs.strength_bound_found(*R.strength_bound, *R.bending_verification, *R.shear_verification);
  }
  if (plan.check_rate) {
    std::vector<RunRequest> req;
    for (CalibTest t : tests)
      req.push_back({t, bond, kRateCheckSeed, torque_feedback, t == CalibTest::kShear ? R.fine_radius : 0.0});
    obs.rate_check_started(kRateCheckSeed);
    const std::vector<RunResponse> fast = run(req);   // the verification's runs again (a cache reuses them)
    const std::vector<RunResponse> slow = run_half_speed(req);
    if (fast.size() != req.size() || slow.size() != req.size())
      throw CalibrationError("rate check: the executors returned " + std::to_string(fast.size()) + " and " +
                             std::to_string(slow.size()) + " responses for " + std::to_string(req.size()) + " runs");
    for (std::size_t i = 0; i < req.size(); ++i) {
      RateCheck c;
      c.test = req[i].test;
      c.ok = slow[i].ok && fast[i].ok;
      if (!c.ok) {
        c.error = slow[i].error;
        R.rate_checks.push_back(c);
        continue;
      }
      c.full_speed = fast[i].value;
      c.half_speed = slow[i].value;
      c.relative_change = c.half_speed / c.full_speed - 1.0;
      if (c.test == CalibTest::kBending && !plan.bending_zero_speed)  // (with it, both are limits already)
        c.linear_zero_speed = linear_zero_speed_limit(c.full_speed, c.half_speed);
      R.rate_checks.push_back(c);
    }
    obs.rate_check_finished(R.rate_checks);
  }
  R.bond = bond;
  return R;
}

}  // namespace stalklab::lab
