// The calibration workflow (lab/calibration_workflow.h) driven by a synthetic stalk that logs every run it is asked
// for: which stages run and in what order, on which packing seeds, with which targets, tolerances and search bounds,
// and what verification and the rate check make of the responses.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "lab/bend_test.h"
#include "lab/calibration_workflow.h"
#include "lab/shear_test.h"
#include "lab/tensile_test.h"

namespace stalklab::lab {
namespace {

// One run the synthetic stalk was asked for.
struct LoggedRun {
  CalibTest test = CalibTest::kBending;
  std::uint64_t seed = 0;
  bool half_speed = false;
  bool torque_feedback = true;
  dem::BondParams bond;
  double fine_radius = 0.0;
};

// Responses are power laws of the bond parameters about the built-in levels' centres, equal to the paper's targets
// times `bending_at_centre` / `shear_at_centre` there, times a packing factor 1 + scatter * u(seed) with u in
// [-1, 1). The half-speed executor multiplies them by `half_speed_factor`.
struct SyntheticStalk {
  double bending_at_centre = 1.0, shear_at_centre = 1.0;
  // The tensile modulus: E at the centre's stiffness times (k_n)^0.7 (k_t)^0.1, so the stiffness pair's exponent
  // is 0.8 (not the search's first guess of 1) and the strengths do not enter.
  double tensile_at_centre = 0.2;
  double scatter = 0.01;
  double half_speed_factor = 0.97;
  std::string half_speed_error;          // non-empty: the half-speed bending runs fail with it
  std::vector<LoggedRun> log;

  double packing(std::uint64_t seed) const {
    const double u = static_cast<double>((seed * 2654435761u) % 1000u) / 500.0 - 1.0;
    return 1.0 + scatter * u;
  }
  double bending(const dem::BondParams& b) const {
    return kPaperBendingStrength * bending_at_centre * std::pow(b.normal_stiffness / 2.5e11, 0.6) *
           std::pow(b.radius / 0.16e-3, 0.5) * std::pow(b.tensile_strength / 1.2e7, 0.3);
  }
  double tensile(const dem::BondParams& b) const {
    return kPaperYoungsModulus * tensile_at_centre * std::pow(b.normal_stiffness / 2.5e11, 0.7) *
           std::pow(b.shear_stiffness / 0.8e11, 0.1);
  }
  // Poisson's ratio: 0.2 at the centre's k_t/k_n = 0.32, as (k_t/k_n)^-0.38 (the default packing's slope).
  double poisson(const dem::BondParams& b) const {
    return 0.2 * std::pow(b.shear_stiffness / b.normal_stiffness / 0.32, -0.38);
  }
  // A fine zone (radius r > 0) lowers the blade force as r / 0.2 mm, a steeper law than the zone stage's
  // first guess (0.64), so that its secant step shows.
  double shear(const dem::BondParams& b, double fine_radius = 0.0) const {
    return kPaperShearForce * shear_at_centre * std::pow(b.tensile_strength / 1.2e7, 0.7) *
           std::pow(b.shear_strength / 4.0e6, 0.25) * std::pow(b.shear_stiffness / 0.8e11, 0.1) *
           (fine_radius > 0.0 ? fine_radius / 0.2e-3 : 1.0);
  }
  Executor executor(bool half_speed) {
    return [this, half_speed](const std::vector<RunRequest>& req) {
      std::vector<RunResponse> res;
      for (const RunRequest& q : req) {
        log.push_back({q.test, q.seed, half_speed, q.torque_feedback, q.bond, q.fine_radius});
        RunResponse r;
        if (half_speed && q.test == CalibTest::kBending && !half_speed_error.empty()) {
          r.error = half_speed_error;
        } else {
          r.ok = true;
          const double v = q.test == CalibTest::kBending ? bending(q.bond)
                           : q.test == CalibTest::kShear ? shear(q.bond, q.fine_radius)
                           : q.test == CalibTest::kPoisson ? poisson(q.bond) : tensile(q.bond);
          r.value = v * packing(q.seed) *
                    (half_speed ? half_speed_factor : 1.0);
        }
        res.push_back(r);
      }
      return res;
    };
  }
};

// Records each callback with the number of runs logged when it came, so that a stage's runs are a slice of the log.
struct Recorder final : CalibrationObserver {
  explicit Recorder(const std::vector<LoggedRun>& runs) : log(&runs) {}
  const std::vector<LoggedRun>* log;
  std::vector<std::pair<std::string, std::size_t>> events;

  void note(std::string what) { events.emplace_back(std::move(what), log->size()); }
  void scale_started(const ScaleStageSpec& s) override { note(s.name + " stage started"); }
  void scale_finished(const ScaleStageResult& r) override { note(r.spec.name + " stage finished"); }
  void design_started(const DesignStageSpec& s) override { note(s.name + " design started"); }
  void design_finished(const DesignStageResult& r) override { note(r.spec.name + " design finished"); }
  void direct_started(const DirectStageSpec&) override { note("direct started"); }
  void direct_finished(const DirectStageResult&) override { note("direct finished"); }
  void verification_started(CalibTest t, const std::vector<std::uint64_t>&) override {
    note(std::string(to_string(t)) + " verification started");
  }
  void verification_finished(const VerificationResult& v) override {
    note(std::string(to_string(v.test)) + " verification finished");
  }
  void strength_bound_found(const StrengthScalingBound&, const VerificationResult&,
                            const VerificationResult&) override {
    note("strength bound");
  }
  void rate_check_started(std::uint64_t) override { note("rate check started"); }
  void rate_check_finished(const std::vector<RateCheck>&) override { note("rate check finished"); }

  std::vector<std::string> names() const {
    std::vector<std::string> n;
    for (const auto& e : events) n.push_back(e.first);
    return n;
  }
  // The runs logged between two events.
  std::vector<LoggedRun> between(const std::string& from, const std::string& to) const {
    std::size_t a = 0, b = 0;
    for (const auto& e : events) {
      if (e.first == from) a = e.second;
      if (e.first == to) b = e.second;
    }
    return {log->begin() + static_cast<std::ptrdiff_t>(a), log->begin() + static_cast<std::ptrdiff_t>(b)};
  }
};

// The built-in levels' centres (k_n, k_t, R_B; sigma_max, tau_max).
dem::BondParams centre_bond() {
  dem::BondParams b;
  for (const DesignLevels& l : {builtin_bending_levels(), builtin_shear_levels()})
    for (std::size_t j = 0; j < l.factors.size(); ++j) set(b, l.fields[j], l.factors[j].centre);
  return b;
}

std::set<std::string> keys_of(const nlohmann::json& j) {
  std::set<std::string> k;
  for (auto it = j.begin(); it != j.end(); ++it) k.insert(it.key());
  return k;
}

// The runs of `runs` that are of `test` (the verification runs its tests as one batch).
std::vector<LoggedRun> of_test(const std::vector<LoggedRun>& runs, CalibTest test) {
  std::vector<LoggedRun> r;
  for (const LoggedRun& q : runs)
    if (q.test == test) r.push_back(q);
  return r;
}

// Every run of `runs` is of `test` at full speed, and their seeds are first, first + 1, ... in order.
void expect_consecutive_seeds(const std::vector<LoggedRun>& runs, CalibTest test, std::uint64_t first,
                              std::size_t count, const char* stage) {
  ASSERT_EQ(runs.size(), count) << stage;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    EXPECT_EQ(runs[i].test, test) << stage << " run " << i;
    EXPECT_EQ(runs[i].seed, first + i) << stage << " run " << i;
    EXPECT_FALSE(runs[i].half_speed) << stage << " run " << i;
  }
}

TEST(CalibrationWorkflow, TheFullPlanRunsEveryStageInOrderOnItsOwnPackings) {
  SyntheticStalk stalk;
  Recorder rec(stalk.log);
  CalibrationPlan plan;
  plan.direct_seeds = 2;
  plan.max_evaluations = 8;
  const SettingCalibration r =
      calibrate_setting(plan, centre_bond(), false, stalk.executor(false), stalk.executor(true), &rec);

  EXPECT_EQ(rec.names(), (std::vector<std::string>{
                             "bending design started", "bending design finished", "shear design started",
                             "shear design finished", "direct started", "direct finished",
                             "bending verification started", "shear verification started",
                             "bending verification finished", "shear verification finished", "strength bound",
                             "rate check started", "rate check finished"}));
  // Seeds: each stage its own range; the design stages one packing per run (Box–Behnken: 12 + 3 centre runs;
  // 3x3: 9 with one centre run + 1 more).
  expect_consecutive_seeds(rec.between("bending design started", "bending design finished"), CalibTest::kBending,
                           1000, 15, "bending design");
  expect_consecutive_seeds(rec.between("shear design started", "shear design finished"), CalibTest::kShear, 2000,
                           10, "shear design");
  const std::vector<LoggedRun> direct = rec.between("direct started", "direct finished");
  ASSERT_FALSE(direct.empty());
  for (const LoggedRun& q : direct) EXPECT_TRUE(q.seed == 3000 || q.seed == 3001) << q.seed;
  expect_consecutive_seeds(of_test(rec.between("bending verification started", "bending verification finished"), CalibTest::kBending),
                           CalibTest::kBending, 1, 3, "bending verification");
  expect_consecutive_seeds(of_test(rec.between("shear verification started", "shear verification finished"), CalibTest::kShear),
                           CalibTest::kShear, 1, 3, "shear verification");
  ASSERT_TRUE(r.bending_design && r.shear_design && r.direct && r.bending_verification && r.shear_verification);
  EXPECT_EQ(r.direct->spec.seeds, (std::vector<std::uint64_t>{3000, 3001}));
  EXPECT_EQ(r.bending_verification->seeds, (std::vector<std::uint64_t>{1, 2, 3}));
  for (const LoggedRun& q : stalk.log) EXPECT_FALSE(q.torque_feedback);

  // The bending design holds the strengths at the shear design's centre; the shear design starts from the bending
  // answer's stiffness; the search from the shear answer; the verification checks the search's answer.
  EXPECT_EQ(r.bending_design->spec.base.tensile_strength, 1.2e7);
  EXPECT_EQ(r.bending_design->spec.base.shear_strength, 4.0e6);
  EXPECT_EQ(r.shear_design->spec.base.normal_stiffness, r.bending_design->bond.normal_stiffness);
  EXPECT_EQ(r.direct->spec.start.tensile_strength, r.shear_design->bond.tensile_strength);
  EXPECT_EQ(r.bond.normal_stiffness, r.direct->bond.normal_stiffness);
  for (const LoggedRun& q : rec.between("bending verification started", "shear verification finished"))
    EXPECT_EQ(q.bond.shear_strength, r.direct->bond.shear_strength);

  // Targets and tolerances: the paper's means within the calibration's tolerances, in the search and in the
  // verification alike; the search's multipliers within the bounds that follow the designs.
  EXPECT_EQ(r.bending_design->spec.target, kPaperBendingStrength);
  EXPECT_EQ(r.shear_design->spec.target, kPaperShearForce);
  ASSERT_EQ(r.direct->spec.targets.size(), 2u);
  EXPECT_EQ(r.direct->spec.targets[0].test, CalibTest::kBending);
  EXPECT_EQ(r.direct->spec.targets[0].target, kPaperBendingStrength);
  EXPECT_EQ(r.direct->spec.targets[0].tolerance, kBendingTolerance);
  EXPECT_EQ(r.direct->spec.targets[1].test, CalibTest::kShear);
  EXPECT_EQ(r.direct->spec.targets[1].target, kPaperShearForce);
  EXPECT_EQ(r.direct->spec.targets[1].tolerance, kShearTolerance);
  EXPECT_EQ(r.bending_verification->tolerance, 0.02);
  EXPECT_EQ(r.shear_verification->tolerance, 0.03);
  ASSERT_EQ(r.direct->spec.variables.size(), 3u);
  for (const DirectVariable& v : r.direct->spec.variables) {
    EXPECT_EQ(v.lower, 0.6) << v.name;
    EXPECT_EQ(v.upper, 1.6) << v.name;
  }

  // The rate check: the verification's first packing again, at both speeds; bending adds its zero-speed limit.
  const std::vector<LoggedRun> rate = rec.between("rate check started", "rate check finished");
  ASSERT_EQ(rate.size(), 4u);
  for (std::size_t i = 0; i < rate.size(); ++i) {
    EXPECT_EQ(rate[i].seed, 1u);
    EXPECT_EQ(rate[i].half_speed, i >= 2);  // full-speed batch first
  }
  ASSERT_EQ(r.rate_checks.size(), 2u);
  const RateCheck& rb = r.rate_checks[0];
  EXPECT_TRUE(rb.ok);
  EXPECT_NEAR(rb.relative_change, -0.03, 1e-12);
  ASSERT_TRUE(rb.linear_zero_speed);
  EXPECT_DOUBLE_EQ(*rb.linear_zero_speed, 2.0 * rb.half_speed - rb.full_speed);
  EXPECT_DOUBLE_EQ(rb.full_speed, r.bending_verification->values[0]);
  EXPECT_FALSE(r.rate_checks[1].linear_zero_speed);

  const nlohmann::json j = r.to_json();
  EXPECT_EQ(keys_of(j), (std::set<std::string>{"bending_design", "shear_design", "direct", "verification_bending",
                                                "verification_shear", "strength_scaling_bound", "rate_check_bending",
                                                "rate_check_shear", "bond", "passed"}));
  EXPECT_EQ(j["verification_shear"], r.shear_verification->to_json());
  EXPECT_EQ(j["direct"], r.direct->to_json());
  EXPECT_EQ(j["rate_check_bending"]["linear_zero_speed"].get<double>(), *rb.linear_zero_speed);
  EXPECT_FALSE(j["rate_check_shear"].contains("linear_zero_speed"));
  EXPECT_EQ(j["passed"].get<bool>(), r.passed);
}

// verify_only with a synthetic stalk that has no packing scatter: the mean is exactly the response at the start.
SettingCalibration verify_at(double bending_at_centre, double shear_at_centre) {
  SyntheticStalk stalk;
  stalk.scatter = 0.0;
  stalk.bending_at_centre = bending_at_centre;
  stalk.shear_at_centre = shear_at_centre;
  CalibrationPlan plan;
  plan.verify_only = true;
  plan.check_rate = false;
  plan.verify_seeds = 2;
  SettingCalibration r = calibrate_setting(plan, centre_bond(), true, stalk.executor(false), Executor{});
  EXPECT_EQ(stalk.log.size(), 4u);  // the verification's runs only
  for (const LoggedRun& q : stalk.log) EXPECT_LE(q.seed, 2u);
  return r;
}

TEST(CalibrationWorkflow, VerificationPassesOnlyWithinTheCalibrationsTolerances) {
  // bending within 2 %, shear within 3 %, both needed
  const SettingCalibration inside = verify_at(1.019, 0.971);
  EXPECT_TRUE(inside.bending_verification->passed);
  EXPECT_TRUE(inside.shear_verification->passed);
  EXPECT_TRUE(inside.passed);
  EXPECT_TRUE(inside.to_json()["passed"].get<bool>());
  EXPECT_FALSE(inside.bending_design || inside.shear_design || inside.direct);
  EXPECT_EQ(inside.bond.normal_stiffness, centre_bond().normal_stiffness);  // verified as it is

  const SettingCalibration bending_out = verify_at(1.021, 1.0);
  EXPECT_FALSE(bending_out.bending_verification->passed);
  EXPECT_TRUE(bending_out.shear_verification->passed);
  EXPECT_FALSE(bending_out.passed);
  EXPECT_FALSE(bending_out.to_json()["passed"].get<bool>());

  const SettingCalibration shear_out = verify_at(1.0, 1.031);
  EXPECT_TRUE(shear_out.bending_verification->passed);
  EXPECT_FALSE(shear_out.shear_verification->passed);
  EXPECT_FALSE(shear_out.passed);
  // 3 % shear error with 0 bending error: a common strength factor reaches both (ratio within the bound)
  ASSERT_TRUE(shear_out.strength_bound);
  EXPECT_TRUE(shear_out.strength_bound->reachable);
}

TEST(CalibrationWorkflow, DirectOnlySearchesWiderBoundsFromTheStart) {
  SyntheticStalk stalk;
  Recorder rec(stalk.log);
  CalibrationPlan plan;
  plan.direct_only = true;
  plan.check_rate = false;
  const dem::BondParams start = centre_bond();
  const SettingCalibration r = calibrate_setting(plan, start, true, stalk.executor(false), Executor{}, &rec);
  EXPECT_EQ(rec.names(), (std::vector<std::string>{
                             "direct started", "direct finished", "bending verification started",
                             "shear verification started", "bending verification finished",
                             "shear verification finished", "strength bound"}));
  ASSERT_TRUE(r.direct);
  EXPECT_EQ(r.direct->spec.start.normal_stiffness, start.normal_stiffness);
  EXPECT_EQ(r.direct->spec.seeds, (std::vector<std::uint64_t>{3000}));
  EXPECT_EQ(r.direct->spec.max_evaluations, 8);
  for (const DirectVariable& v : r.direct->spec.variables) {
    EXPECT_EQ(v.lower, 0.4) << v.name;
    EXPECT_EQ(v.upper, 2.5) << v.name;
  }
  EXPECT_EQ(keys_of(r.to_json()), (std::set<std::string>{"direct", "verification_bending", "verification_shear",
                                                          "strength_scaling_bound", "bond", "passed"}));
}

TEST(CalibrationWorkflow, ShearAloneRunsItsDesignFromTheStartAndNoSearch) {
  SyntheticStalk stalk;
  Recorder rec(stalk.log);
  CalibrationPlan plan;
  plan.bending = false;
  plan.bending_zero_speed = true;  // no limit of its own either way: shear has none
  const dem::BondParams start = centre_bond();
  const SettingCalibration r = calibrate_setting(plan, start, true, stalk.executor(false), stalk.executor(true), &rec);
  EXPECT_EQ(rec.names(), (std::vector<std::string>{"shear design started", "shear design finished",
                                                   "shear verification started", "shear verification finished",
                                                   "rate check started", "rate check finished"}));
  ASSERT_TRUE(r.shear_design);
  EXPECT_EQ(r.shear_design->spec.base.normal_stiffness, start.normal_stiffness);
  for (const LoggedRun& q : stalk.log) EXPECT_EQ(q.test, CalibTest::kShear);
  EXPECT_FALSE(r.direct || r.bending_verification || r.strength_bound);
  ASSERT_EQ(r.rate_checks.size(), 1u);
  EXPECT_EQ(keys_of(r.to_json()), (std::set<std::string>{"shear_design", "verification_shear", "rate_check_shear",
                                                          "bond", "passed"}));
}

TEST(CalibrationWorkflow, AFailedHalfSpeedRunIsReportedAndNotStored) {
  SyntheticStalk stalk;
  stalk.half_speed_error = "exit status 1";
  CalibrationPlan plan;
  plan.verify_only = true;
  plan.verify_seeds = 2;
  const SettingCalibration r =
      calibrate_setting(plan, centre_bond(), true, stalk.executor(false), stalk.executor(true));
  ASSERT_EQ(r.rate_checks.size(), 2u);
  EXPECT_FALSE(r.rate_checks[0].ok);
  EXPECT_EQ(r.rate_checks[0].error, "exit status 1");
  EXPECT_TRUE(r.rate_checks[1].ok);
  const nlohmann::json j = r.to_json();
  EXPECT_FALSE(j.contains("rate_check_bending"));
  EXPECT_TRUE(j.contains("rate_check_shear"));
}

TEST(CalibrationWorkflow, ZeroSpeedResponsesGetNoSecondLimit) {
  SyntheticStalk stalk;
  CalibrationPlan plan;
  plan.verify_only = true;
  plan.verify_seeds = 2;
  plan.bending_zero_speed = true;
  const SettingCalibration r =
      calibrate_setting(plan, centre_bond(), true, stalk.executor(false), stalk.executor(true));
  ASSERT_EQ(r.rate_checks.size(), 2u);
  EXPECT_TRUE(r.rate_checks[0].ok);
  EXPECT_FALSE(r.rate_checks[0].linear_zero_speed);
  EXPECT_FALSE(r.to_json()["rate_check_bending"].contains("linear_zero_speed"));
}

TEST(CalibrationWorkflow, PlansThatCannotRunAreRefused) {
  SyntheticStalk stalk;
  CalibrationPlan plan;
  plan.verify_only = true;
  EXPECT_THROW(calibrate_setting(plan, centre_bond(), true, stalk.executor(false), Executor{}), std::invalid_argument);
  plan.check_rate = false;
  plan.verify_seeds = 0;
  EXPECT_THROW(calibrate_setting(plan, centre_bond(), true, stalk.executor(false), Executor{}), std::invalid_argument);
  plan.verify_seeds = 2;
  plan.bending = plan.shear = false;
  EXPECT_THROW(calibrate_setting(plan, centre_bond(), true, stalk.executor(false), Executor{}), std::invalid_argument);
  plan.bending = true;
  plan.sequential = true;  // without the elasticity stage it starts from
  EXPECT_THROW(calibrate_setting(plan, centre_bond(), true, stalk.executor(false), Executor{}), std::invalid_argument);
  plan.elasticity = true;
  plan.elasticity_seeds = 0;
  EXPECT_THROW(calibrate_setting(plan, centre_bond(), true, stalk.executor(false), Executor{}), std::invalid_argument);
  EXPECT_TRUE(stalk.log.empty());
}

// The sequential plan (`calibrate targets`): the stiffness pair to the tensile modulus, then the strength pair to the
// bending strength, each on its own packings; no surface and no search; the three tests verified on packings 1..3;
// the rate check covers the tensile test too. The modulus (E ~ m^0.8 here) needs the secant step: x5 first (p = 1),
// then exactly on target; the strength (sigma_c ~ m^0.3, the synthetic law's sigma_max exponent) likewise.
TEST(CalibrationWorkflow, TheTargetsPlanGivesEachParameterItsOwnMeasurement) {
  SyntheticStalk stalk;
  stalk.scatter = 0.0;
  stalk.bending_at_centre = 0.5;
  Recorder rec(stalk.log);
  CalibrationPlan plan;
  plan.elasticity = plan.sequential = true;
  const dem::BondParams start = centre_bond();
  const SettingCalibration r = calibrate_setting(plan, start, true, stalk.executor(false), stalk.executor(true), &rec);
  EXPECT_EQ(rec.names(), (std::vector<std::string>{
                             "elasticity stage started", "elasticity stage finished", "strength stage started",
                             "strength stage finished", "tensile verification started",
                             "bending verification started", "shear verification started",
                             "tensile verification finished", "bending verification finished",
                             "shear verification finished", "strength bound", "rate check started",
                             "rate check finished"}));
  ASSERT_TRUE(r.elasticity_stage && r.strength_stage && r.tensile_verification && r.bending_verification &&
              r.shear_verification);
  EXPECT_FALSE(r.bending_design || r.shear_design || r.direct);
  const ScaleStageResult& e = *r.elasticity_stage;
  EXPECT_EQ(e.spec.test, CalibTest::kTensile);
  EXPECT_EQ(e.spec.target, kPaperYoungsModulus);
  EXPECT_EQ(e.spec.tolerance, kElasticityTolerance);
  EXPECT_EQ(e.spec.seeds.size(), 8u);
  EXPECT_EQ(e.spec.seeds.front(), 4000u);
  ASSERT_EQ(e.history.size(), 3u);
  EXPECT_NEAR(e.history[1].multiplier, 5.0, 1e-12);                    // 1 / 0.2 with p = 1
  EXPECT_NEAR(e.exponent, 0.8, 1e-12);                                 // the secant slope of the power law
  EXPECT_NEAR(e.history[2].multiplier, std::pow(5.0, 1.0 / 0.8), 1e-9);  // exact on a power law
  EXPECT_NEAR(e.history[2].relative_error, 0.0, 1e-12);
  EXPECT_TRUE(e.converged);
  // Only the stiffness pair moved, together: k_t/k_n and the strengths are the start's.
  EXPECT_NEAR(e.bond.shear_stiffness / e.bond.normal_stiffness, start.shear_stiffness / start.normal_stiffness, 1e-15);
  EXPECT_EQ(e.bond.tensile_strength, start.tensile_strength);
  EXPECT_EQ(e.bond.radius, start.radius);
  const ScaleStageResult& st = *r.strength_stage;
  EXPECT_EQ(st.spec.test, CalibTest::kBending);
  EXPECT_EQ(st.spec.start.normal_stiffness, e.bond.normal_stiffness);  // after the modulus
  EXPECT_EQ(st.spec.seeds, (std::vector<std::uint64_t>{1000, 1001}));
  EXPECT_TRUE(st.converged);
  EXPECT_EQ(st.bond.normal_stiffness, e.bond.normal_stiffness);        // the strength leaves the modulus alone
  EXPECT_NEAR(st.bond.shear_strength / st.bond.tensile_strength, start.shear_strength / start.tensile_strength, 1e-15);
  for (const LoggedRun& q : rec.between("elasticity stage started", "elasticity stage finished"))
    EXPECT_EQ(q.test, CalibTest::kTensile);
  for (const LoggedRun& q : rec.between("strength stage started", "strength stage finished")) {
    EXPECT_EQ(q.test, CalibTest::kBending);
    EXPECT_TRUE(q.seed == 1000 || q.seed == 1001) << q.seed;
  }
  expect_consecutive_seeds(of_test(rec.between("tensile verification started", "tensile verification finished"), CalibTest::kTensile),
                           CalibTest::kTensile, 1, 8, "tensile verification");  // at least elasticity_seeds
  EXPECT_TRUE(r.tensile_verification->passed);
  EXPECT_NEAR(r.tensile_verification->mean, kPaperYoungsModulus, 1e-6 * kPaperYoungsModulus);
  EXPECT_TRUE(r.bending_verification->passed);
  EXPECT_EQ(r.bond.normal_stiffness, st.bond.normal_stiffness);
  const std::vector<LoggedRun> rate = rec.between("rate check started", "rate check finished");
  ASSERT_EQ(rate.size(), 6u);  // tensile, bending, shear at both speeds
  EXPECT_EQ(rate[0].test, CalibTest::kTensile);
  ASSERT_EQ(r.rate_checks.size(), 3u);
  EXPECT_EQ(r.rate_checks[0].test, CalibTest::kTensile);
  EXPECT_FALSE(r.rate_checks[0].linear_zero_speed);
  const nlohmann::json j = r.to_json();
  EXPECT_EQ(keys_of(j), (std::set<std::string>{"elasticity_stage", "strength_stage", "verification_tensile",
                                                "verification_bending", "verification_shear", "strength_scaling_bound",
                                                "rate_check_tensile", "rate_check_bending", "rate_check_shear", "bond",
                                                "passed"}));
  EXPECT_EQ(j["elasticity_stage"]["evaluations"].size(), 3u);
  EXPECT_EQ(j["elasticity_stage"]["multiplier"].get<double>(), e.history[2].multiplier);
}

// The zone stage (`calibrate targets` with a zone radius): after the strength level, the fine zone's particle radius
// alone to the blade force, on its own packings (5000, 5001), from 0.06 mm with p = 0.64 first and then the secant
// slope (1 on this stalk); the bond set stays the strength stage's; the shear verification runs at the fitted
// radius, the bending and tensile runs on the coarse body (radius 0).
TEST(CalibrationWorkflow, TheZoneStageFitsTheFineRadiusToTheBladeForce) {
  SyntheticStalk stalk;
  stalk.scatter = 0.0;
  stalk.bending_at_centre = 0.5;
  stalk.shear_at_centre = 12.0;  // the coarse body's blade force, far above the target
  Recorder rec(stalk.log);
  CalibrationPlan plan;
  plan.elasticity = plan.sequential = true;
  plan.check_rate = false;
  plan.zone_radius = 0.06e-3;
  plan.zone_radius_limit = 0.2e-3;
  const SettingCalibration r = calibrate_setting(plan, centre_bond(), true, stalk.executor(false), Executor{}, &rec);
  EXPECT_EQ(rec.names(), (std::vector<std::string>{
                             "elasticity stage started", "elasticity stage finished", "strength stage started",
                             "strength stage finished", "zone stage started", "zone stage finished",
                             "tensile verification started", "bending verification started",
                             "shear verification started", "tensile verification finished",
                             "bending verification finished", "shear verification finished", "strength bound"}));
  ASSERT_TRUE(r.strength_stage && r.zone_stage && r.shear_verification);
  const ScaleStageResult& z = *r.zone_stage;
  EXPECT_EQ(z.spec.test, CalibTest::kShear);
  EXPECT_TRUE(z.spec.fields.empty());
  EXPECT_EQ(z.spec.fine_radius, 0.06e-3);
  EXPECT_EQ(z.spec.exponent, kBladeForceRadiusExponent);
  EXPECT_EQ(z.spec.seeds, (std::vector<std::uint64_t>{5000, 5001}));
  EXPECT_NEAR(z.spec.upper, 0.95 * 0.2 / 0.06, 1e-12);
  // The exact radius on this stalk: F(r) = F(0.06 mm) r / 0.06 mm = 8.62 N.
  const double f06 = stalk.shear(r.strength_stage->bond, 0.06e-3);
  const double exact = 0.06e-3 * kPaperShearForce / f06;
  ASSERT_EQ(z.history.size(), 3u) << z.to_json().dump();
  EXPECT_NEAR(z.history[1].multiplier, std::pow(kPaperShearForce / f06, 1.0 / 0.64), 1e-12);  // the first guess
  EXPECT_NEAR(z.exponent, 1.0, 1e-12);
  EXPECT_TRUE(z.converged);
  EXPECT_NEAR(r.fine_radius, exact, 1e-9 * exact);
  EXPECT_EQ(z.fine_radius, r.fine_radius);
  EXPECT_EQ(z.bond.tensile_strength, r.strength_stage->bond.tensile_strength);  // the bond set is left alone
  EXPECT_EQ(r.bond.tensile_strength, r.strength_stage->bond.tensile_strength);
  for (const LoggedRun& q : rec.between("zone stage started", "zone stage finished")) {
    EXPECT_EQ(q.test, CalibTest::kShear);
    EXPECT_GT(q.fine_radius, 0.0);
  }
  for (const LoggedRun& q : rec.between("tensile verification started", "shear verification finished"))
    EXPECT_EQ(q.fine_radius, q.test == CalibTest::kShear ? r.fine_radius : 0.0) << to_string(q.test);
  for (const LoggedRun& q : rec.between("elasticity stage started", "strength stage finished"))
    EXPECT_EQ(q.fine_radius, 0.0);
  EXPECT_TRUE(r.shear_verification->passed);
  EXPECT_NEAR(r.shear_verification->mean, kPaperShearForce, 1e-9 * kPaperShearForce);
  const nlohmann::json j = r.to_json();
  EXPECT_NEAR(j["fine_radius_m"].get<double>(), exact, 1e-9 * exact);
  EXPECT_EQ(j["zone_stage"]["fields"], nlohmann::json::array({"fine_radius"}));
  EXPECT_EQ(j["zone_stage"]["fine_radius_start_m"].get<double>(), 0.06e-3);

  // Refused: a zone stage outside the sequential plan, or one that starts at or above 0.95 of the coarse radius.
  CalibrationPlan bad = plan;
  bad.sequential = false;
  EXPECT_THROW(calibrate_setting(bad, centre_bond(), true, stalk.executor(false), Executor{}), std::invalid_argument);
  bad = plan;
  bad.zone_radius = 0.19e-3;
  EXPECT_THROW(calibrate_setting(bad, centre_bond(), true, stalk.executor(false), Executor{}), std::invalid_argument);
  bad = plan;
  bad.shear = false;
  EXPECT_THROW(calibrate_setting(bad, centre_bond(), true, stalk.executor(false), Executor{}), std::invalid_argument);
}

// The elasticity plan alone (`calibrate elasticity`): the modulus stage and its verification, nothing else.
TEST(CalibrationWorkflow, TheElasticityPlanRunsOnlyTheTensileTest) {
  SyntheticStalk stalk;
  Recorder rec(stalk.log);
  CalibrationPlan plan;
  plan.elasticity = true;
  plan.bending = plan.shear = false;
  plan.check_rate = false;
  const SettingCalibration r = calibrate_setting(plan, centre_bond(), true, stalk.executor(false), Executor{}, &rec);
  EXPECT_EQ(rec.names(), (std::vector<std::string>{"elasticity stage started", "elasticity stage finished",
                                                   "tensile verification started", "tensile verification finished"}));
  for (const LoggedRun& q : stalk.log) EXPECT_EQ(q.test, CalibTest::kTensile);
  // The packing factor (1 +- 1 %) is the same on the stage's packings at every evaluation: the verification on
  // packings 1..3 lands within their spread of the target.
  ASSERT_TRUE(r.tensile_verification);
  EXPECT_NEAR(r.tensile_verification->relative_error, 0.0, 0.02);
  EXPECT_TRUE(r.passed);
}

// --fit-poisson: k_t alone to Poisson's ratio 0.26 (a negative exponent: softer shear springs, larger nu), then the
// stiffness pair to the modulus, which keeps the ratio and so nu; both verified.
TEST(CalibrationWorkflow, ThePoissonStageSetsTheStiffnessRatioBeforeTheModulus) {
  SyntheticStalk stalk;
  stalk.scatter = 0.0;
  Recorder rec(stalk.log);
  CalibrationPlan plan;
  plan.elasticity = plan.poisson = true;
  plan.bending = plan.shear = false;
  plan.check_rate = false;
  const dem::BondParams start = centre_bond();
  const SettingCalibration r = calibrate_setting(plan, start, true, stalk.executor(false), Executor{}, &rec);
  EXPECT_EQ(rec.names(), (std::vector<std::string>{"poisson stage started", "poisson stage finished",
                                                   "elasticity stage started", "elasticity stage finished",
                                                   "tensile verification started", "poisson verification started",
                                                   "tensile verification finished", "poisson verification finished"}));
  ASSERT_TRUE(r.poisson_stage && r.elasticity_stage && r.poisson_verification && r.tensile_verification);
  const ScaleStageResult& p = *r.poisson_stage;
  EXPECT_EQ(p.spec.fields, (std::vector<BondField>{BondField::kShearStiffness}));
  EXPECT_EQ(p.spec.target, kPaperPoissonRatio);
  EXPECT_EQ(p.spec.seeds.size(), 8u);
  EXPECT_EQ(p.spec.seeds.back(), 4007u);
  // First step with p = -0.4: x 1.3^-2.5 = 0.519 gives nu 0.2567 (-1.3 %), within half the 5 % tolerance.
  ASSERT_EQ(p.history.size(), 2u);
  EXPECT_NEAR(p.history[1].multiplier, std::pow(1.3, -2.5), 1e-12);
  EXPECT_TRUE(p.converged);
  EXPECT_EQ(p.bond.normal_stiffness, start.normal_stiffness);
  const double ratio = p.bond.shear_stiffness / p.bond.normal_stiffness;
  EXPECT_NEAR(r.bond.shear_stiffness / r.bond.normal_stiffness, ratio, 1e-15);  // the modulus stage kept it
  EXPECT_TRUE(r.poisson_verification->passed);
  EXPECT_TRUE(r.tensile_verification->passed);
  EXPECT_NEAR(r.poisson_verification->mean, stalk.poisson(r.bond), 1e-15);
  EXPECT_TRUE(r.to_json().contains("poisson_stage"));
  EXPECT_TRUE(r.to_json().contains("verification_poisson"));
  plan.elasticity = false;  // the Poisson stage belongs to the elasticity stage
  plan.bending = true;
  EXPECT_THROW(calibrate_setting(plan, start, true, stalk.executor(false), Executor{}), std::invalid_argument);
}

// The power-law search of a scale stage: bounds, failures and bad specs.
TEST(ScaleStage, StopsAtItsBoundAndSaysItDidNotConverge) {
  SyntheticStalk stalk;
  stalk.scatter = 0.0;
  stalk.tensile_at_centre = 1e-3;  // E would need the stiffness x 5623 (0.8 power): beyond the bound x20
  ScaleStageSpec spec;
  spec.name = "elasticity";
  spec.test = CalibTest::kTensile;
  spec.fields = {BondField::kNormalStiffness, BondField::kShearStiffness};
  spec.start = centre_bond();
  spec.seeds = {7};
  spec.target = kPaperYoungsModulus;
  spec.max_evaluations = 6;
  const ScaleStageResult r = run_scale_stage(spec, stalk.executor(false));
  ASSERT_EQ(r.history.size(), 2u);  // x1, then the bound x20; pushed past it again: stop
  EXPECT_EQ(r.history[1].multiplier, spec.upper);
  EXPECT_EQ(r.best, 1u);
  EXPECT_FALSE(r.converged);
  EXPECT_NEAR(r.bond.normal_stiffness, 20.0 * spec.start.normal_stiffness, 1e-3);
  EXPECT_FALSE(r.to_json()["converged"].get<bool>());
}

TEST(ScaleStage, AFailedRunStopsTheStageAndABadSpecIsNamed) {
  ScaleStageSpec spec;
  spec.name = "strength";
  spec.test = CalibTest::kBending;
  spec.fields = {BondField::kTensileStrength};
  spec.seeds = {1, 2};
  spec.target = kPaperBendingStrength;
  const Executor failing = [](const std::vector<RunRequest>& req) {
    std::vector<RunResponse> res(req.size());
    res[0] = {true, 1e6, "", {}};
    res[1].error = "exit status 3";
    return res;
  };
  try {
    run_scale_stage(spec, failing);
    FAIL() << "no error";
  } catch (const CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("exit status 3"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("seed 2"), std::string::npos) << e.what();
  }
  for (auto change : {+[](ScaleStageSpec& s) { s.fields.clear(); }, +[](ScaleStageSpec& s) { s.seeds.clear(); },
                      +[](ScaleStageSpec& s) { s.target = -1; }, +[](ScaleStageSpec& s) { s.tolerance = 1.5; },
                      +[](ScaleStageSpec& s) { s.max_evaluations = 0; }, +[](ScaleStageSpec& s) { s.upper = 0.5; },
                      // a fine radius beside bond fields, and one for a test without a blade
                      +[](ScaleStageSpec& s) { s.fine_radius = 0.05e-3; },
                      +[](ScaleStageSpec& s) { s.fields.clear(); s.fine_radius = 0.05e-3; }}) {
    ScaleStageSpec bad = spec;
    change(bad);
    try {
      run_scale_stage(bad, failing);
      FAIL() << "no error";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("scale stage 'strength'"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("valid"), std::string::npos) << e.what();
    }
  }
}

// The verdict of `stalklab validate`: every mean within its tolerance; for bending and shear the 95 % interval of
// the mean within 3 % / 4 % of the target and holding the target. Values +-d around a mean m over four packings have
// SD d sqrt(4/3), so the half-width is t(3) d sqrt(4/3) / 2 = 3.182 * 0.5774 d = 1.837 d.
TEST(CalibrationWorkflow, ValidationVerdictNeedsEveryMeanAndNarrowIntervalsHoldingTheTargets) {
  auto around = [](double mean, double d) { return std::vector<double>{mean - d, mean + d, mean - d, mean + d}; };
  const double B = kPaperBendingStrength, S = kPaperShearForce, E = kPaperYoungsModulus;
  const ValidationVerdict good = validation_verdict(around(B, 0.01 * B), around(S, 0.01 * S), around(1.04 * E, 0.01 * E));
  EXPECT_TRUE(good.verified);
  ASSERT_EQ(good.checks.size(), 3u);
  EXPECT_EQ(good.checks[1].test, CalibTest::kBending);
  EXPECT_NEAR(good.checks[1].ci95_relative, 3.182446305 * 0.01 * std::sqrt(4.0 / 3.0) / 2.0, 1e-8);
  EXPECT_TRUE(good.checks[0].passed);  // E 4 % off: within 5 %, and no interval asked of it
  // bending 1.5 % off (within 2 %) with a 0.9 % interval: the target lies outside it
  const ValidationVerdict off = validation_verdict(around(1.015 * B, 0.005 * B), around(S, 0.01 * S), around(E, 0.0));
  EXPECT_FALSE(off.verified);
  EXPECT_TRUE(off.checks[1].within_tolerance);
  EXPECT_FALSE(off.checks[1].target_in_ci);
  // shear on target but scattered: a 4.6 % interval is over the 4 % bound
  const ValidationVerdict wide = validation_verdict(around(B, 0.0), around(S, 0.025 * S), around(E, 0.0));
  EXPECT_FALSE(wide.verified);
  EXPECT_FALSE(wide.checks[2].ci_within_bound);
  EXPECT_TRUE(wide.checks[1].passed);  // an exact mean has a zero interval that holds the target
  // E 6 % off, or no tensile runs at all
  EXPECT_FALSE(validation_verdict(around(B, 0.0), around(S, 0.0), around(1.06 * E, 0.0)).verified);
  const ValidationVerdict none = validation_verdict(around(B, 0.0), around(S, 0.0), {});
  EXPECT_FALSE(none.verified);
  EXPECT_TRUE(none.to_json()["tensile"]["ci95_relative"].is_null());
  EXPECT_FALSE(none.to_json()["tensile"]["passed"].get<bool>());
}

TEST(CalibrationWorkflow, LevelsNameTheBondParameters) {
  EXPECT_EQ(field_of_column("kn_N_per_m3", "t.csv"), BondField::kNormalStiffness);
  EXPECT_EQ(field_of_column("Rj_m", "t.csv"), BondField::kRadius);
  EXPECT_EQ(field_of_column("tau_max_Pa", "t.csv"), BondField::kShearStrength);
  try {
    field_of_column("density", "t.csv");
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("t.csv: column 'density'"), std::string::npos) << e.what();
  }
  for (const DesignLevels& l : {builtin_bending_levels(), builtin_shear_levels()}) {
    ASSERT_EQ(l.factors.size(), l.fields.size());
    for (std::size_t j = 0; j < l.fields.size(); ++j) EXPECT_EQ(l.factors[j].name, to_string(l.fields[j]));
  }
}

}  // namespace
}  // namespace stalklab::lab
