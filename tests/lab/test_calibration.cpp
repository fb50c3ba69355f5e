// The calibration method (lab/calibration.h) driven by synthetic simulators with known answers, and the stalk
// parameter file (lab/stalk_params.h).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>
#include <string>

#include "lab/calibration.h"
#include "lab/stalk_params.h"

namespace stalklab::lab {
namespace {

// Deterministic "packing scatter": a normal deviate from the seed.
double seed_noise(std::uint64_t seed, double sd) {
  std::mt19937_64 g(seed * 7919 + 17);
  // Box–Muller on the generator's raw bits (portable)
  const double u1 = (static_cast<double>(g() >> 11) + 0.5) / 9007199254740992.0;
  const double u2 = (static_cast<double>(g() >> 11) + 0.5) / 9007199254740992.0;
  return sd * std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

// A synthetic bending strength: a known quadratic in the coded bond factors of the bending levels below.
const std::vector<Factor> kBendLevels = {{"kn", 1e11, 2e11, 3e11}, {"kt", 0.5e11, 1e11, 1.5e11}, {"R_B", 1.4e-4, 1.6e-4, 1.8e-4}};
double true_bending(const dem::BondParams& b) {
  const double x1 = kBendLevels[0].to_coded(b.normal_stiffness), x2 = kBendLevels[1].to_coded(b.shear_stiffness),
               x3 = kBendLevels[2].to_coded(b.radius);
  return 1e6 * (6.0 + 2.0 * x1 + 0.8 * x2 + 1.2 * x3 + 0.3 * x1 * x2 - 0.4 * x1 * x1 + 0.2 * x3 * x3);
}

// A synthetic pair of tests in which stiffness mostly sets bending and strength mostly sets shear.
double true_shear(const dem::BondParams& b) {
  return 9.0 * std::pow(b.tensile_strength / 1.5e7, 0.8) * std::pow(b.shear_strength / 3e6, 0.15) *
         std::pow(b.normal_stiffness / 2e11, 0.1);
}
double true_bending_power(const dem::BondParams& b) {
  return 6.5e6 * std::pow(b.normal_stiffness / 2e11, 0.9) * std::pow(b.tensile_strength / 1.5e7, 0.15);
}

Executor synthetic(double bend_sd, double shear_sd, bool power_bending, int* calls = nullptr) {
  return [=](const std::vector<RunRequest>& req) {
    std::vector<RunResponse> out;
    for (const RunRequest& q : req) {
      if (calls) ++*calls;
      RunResponse r;
      r.ok = true;
      if (q.test == CalibTest::kBending) {
        r.value = (power_bending ? true_bending_power(q.bond) : true_bending(q.bond)) + seed_noise(q.seed, bend_sd);
      } else {
        r.value = true_shear(q.bond) + seed_noise(q.seed, shear_sd);
      }
      out.push_back(r);
    }
    return out;
  };
}

dem::BondParams base_bond() {
  dem::BondParams b;
  b.normal_stiffness = 2e11;
  b.shear_stiffness = 1e11;
  b.radius = 1.6e-4;
  b.tensile_strength = 1.5e7;
  b.shear_strength = 3e6;
  return b;
}

TEST(Calibration, BoxBehnkenStageRecoversANoisyQuadraticAndMeetsTheTarget) {
  const DesignStageSpec spec = make_design_stage(
      "bending", CalibTest::kBending,
      {BondField::kNormalStiffness, BondField::kShearStiffness, BondField::kRadius}, kBendLevels, 5, 100, base_bond(),
      true, 6.75e6);
  ASSERT_EQ(spec.coded.rows(), 17);  // 12 edge runs + 5 centre runs
  // every run has its own packing seed, the centre repeats included
  for (std::size_t i = 1; i < spec.seeds.size(); ++i) EXPECT_NE(spec.seeds[i], spec.seeds[i - 1]);
  const DesignStageResult r = run_design_stage(spec, synthetic(0.05e6, 0.0, false));
  // true coefficients inside their 95 % intervals
  const std::vector<std::pair<std::string, double>> truth = {
      {"1", 6.0e6}, {"kn", 2.0e6}, {"kt", 0.8e6}, {"R_B", 1.2e6}, {"kn*kt", 0.3e6}, {"kn*R_B", 0.0}, {"kt*R_B", 0.0},
      {"kn^2", -0.4e6}, {"kt^2", 0.0}, {"R_B^2", 0.2e6}};
  for (const auto& [term, value] : truth) {
    const Coefficient& c = r.surface.coefficient(term);
    EXPECT_LE(c.ci_low, value) << term;
    EXPECT_GE(c.ci_high, value) << term;
  }
  // pure error exists (centre repeats with different seeds) and lack of fit is tested
  EXPECT_NO_THROW(r.surface.anova_row("Pure error"));
  EXPECT_GT(r.seed_sd, 0.0);
  // the optimum meets the target on the surface and, nearly, on the true function
  EXPECT_TRUE(r.optimum.target_met);
  EXPECT_NEAR(true_bending(r.bond) / 6.75e6, 1.0, 0.02);
  EXPECT_EQ(r.bond.tensile_strength, base_bond().tensile_strength);  // the other parameters are kept
  for (const ParameterSpread& p : r.spread) EXPECT_GT(p.sd, 0.0) << p.name;
}

TEST(Calibration, ThreeByThreeStageWithCentreRepeats) {
  const DesignStageSpec spec = make_design_stage("shear", CalibTest::kShear,
                                                 {BondField::kTensileStrength, BondField::kShearStrength},
                                                 {{"sigma_max", 1e7, 1.5e7, 2e7}, {"tau_max", 1e6, 3e6, 5e6}}, 3, 200,
                                                 base_bond(), true, 8.62);
  ASSERT_EQ(spec.coded.rows(), 11);  // 9 + 2 more centre runs
  int centre = 0;
  for (int i = 0; i < spec.coded.rows(); ++i) centre += spec.coded.row(i).cwiseAbs().maxCoeff() == 0.0;
  EXPECT_EQ(centre, 3);
  const DesignStageResult r = run_design_stage(spec, synthetic(0.0, 0.05, false));
  EXPECT_TRUE(r.optimum.target_met);
  EXPECT_NEAR(true_shear(r.bond) / 8.62, 1.0, 0.02);
}

TEST(Calibration, AFailedRunIsReportedNotSilentlyRefitted) {
  const DesignStageSpec spec = make_design_stage(
      "bending", CalibTest::kBending,
      {BondField::kNormalStiffness, BondField::kShearStiffness, BondField::kRadius}, kBendLevels, 3, 100, base_bond(),
      true, 6.75e6);
  int calls = 0;
  const Executor good = synthetic(0.05e6, 0.0, false, &calls);
  const Executor one_fails = [&](const std::vector<RunRequest>& req) {
    std::vector<RunResponse> r = good(req);
    r[4].ok = false;
    r[4].error = "exit status 1; log ends: out of memory";
    return r;
  };
  try {
    run_design_stage(spec, one_fails);
    FAIL() << "a design with a failed run was fitted";
  } catch (const CalibrationError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("1 of 15 runs failed"), std::string::npos) << m;
    EXPECT_NE(m.find("run 5"), std::string::npos) << m;
    EXPECT_NE(m.find("seed 104"), std::string::npos) << m;
    EXPECT_NE(m.find("out of memory"), std::string::npos) << m;
  }
  // a NaN response is a failure too
  const Executor nan_run = [&](const std::vector<RunRequest>& req) {
    std::vector<RunResponse> r = good(req);
    r[0].value = std::nan("");
    return r;
  };
  EXPECT_THROW(run_design_stage(spec, nan_run), CalibrationError);
}

TEST(Calibration, DirectStageSolvesBothTargetsOnTheSimulator) {
  DirectStageSpec d;
  d.start = base_bond();
  d.variables = {{"stiffness", {BondField::kNormalStiffness, BondField::kShearStiffness}, 0.6, 1.6},
                 {"strength", {BondField::kTensileStrength, BondField::kShearStrength}, 0.6, 1.6}};
  d.targets = {{CalibTest::kBending, 6.75e6, 0.02}, {CalibTest::kShear, 8.62, 0.03}};
  d.seeds = {1, 2};
  d.max_evaluations = 30;
  int calls = 0;
  const DirectStageResult r = run_direct_stage(d, synthetic(0.01e6, 0.01, true, &calls));
  ASSERT_FALSE(r.history.empty());
  EXPECT_LE(static_cast<int>(r.history.size()), 30);
  EXPECT_EQ(calls, 4 * static_cast<int>(r.history.size()));  // 2 tests x 2 seeds per evaluation
  const DirectEvaluation& best = r.history[r.best];
  EXPECT_NEAR(best.means[0] / 6.75e6, 1.0, 0.01);
  EXPECT_NEAR(best.means[1] / 8.62, 1.0, 0.015);
  EXPECT_NEAR(true_bending_power(r.bond) / 6.75e6, 1.0, 0.02);
  EXPECT_NEAR(true_shear(r.bond) / 8.62, 1.0, 0.03);
  // ratios inside each group are kept
  EXPECT_NEAR(r.bond.shear_stiffness / r.bond.normal_stiffness, 0.5, 1e-12);
  EXPECT_NEAR(r.bond.shear_strength / r.bond.tensile_strength, 0.2, 1e-12);
  for (const ParameterSpread& p : r.spread) {
    EXPECT_TRUE(std::isfinite(p.sd)) << p.name;
    EXPECT_GT(p.sd, 0.0) << p.name;
  }
}

TEST(Calibration, VerificationPassesAndFailsOnTheTolerance) {
  const Executor run = synthetic(0.0, 0.1, false);
  dem::BondParams b = base_bond();
  const double f = true_shear(b);
  const VerificationResult ok = verify(CalibTest::kShear, b, true, {1, 2, 3, 4, 5}, f, 0.03, run);
  EXPECT_TRUE(ok.passed);
  EXPECT_EQ(ok.values.size(), 5u);
  EXPECT_GT(ok.sd, 0.0);
  const VerificationResult bad = verify(CalibTest::kShear, b, true, {1, 2, 3, 4, 5}, 1.1 * f, 0.03, run);
  EXPECT_FALSE(bad.passed);
  EXPECT_NEAR(bad.relative_error, ok.mean / (1.1 * f) - 1.0, 1e-12);
  // The confidence half-width of the mean: Student t with 4 DOF (t_0.975 = 2.776445) times SD / sqrt(5).
  EXPECT_NEAR(ok.ci95_relative, 2.776445 * ok.sd / std::sqrt(5.0) / f, 1e-6 * ok.ci95_relative);
  // Packings for a 95 % half-width equal to the tolerance: (1.96 SD / (tol target))^2, rounded up.
  const double k = 1.959963985 * ok.sd / (0.03 * f);
  EXPECT_EQ(ok.packings_for_tolerance, static_cast<int>(std::ceil(k * k)));
  const VerificationResult one = verify(CalibTest::kShear, b, true, {1}, f, 0.03, run);
  EXPECT_TRUE(std::isnan(one.ci95_relative));
  EXPECT_EQ(one.packings_for_tolerance, 0);
}

// The best a common strength factor can do, against a scan over the factor.
TEST(Calibration, StrengthScalingBoundIsTheMinimaxOfACommonFactor) {
  const double sb_t = 6.75e6, fs_t = 8.62, tb = 0.02, ts = 0.03;
  const auto scan = [&](double bm, double fm, double& best, double& lo, double& hi) {
    best = 1e9;
    lo = 1e9;
    hi = -1e9;
    for (int k = 0; k <= 400000; ++k) {
      const double s = 0.2 + 2.8 * k / 400000.0;
      const double eb = s * bm / sb_t - 1.0, es = s * fm / fs_t - 1.0;
      best = std::min(best, std::max(std::abs(eb), std::abs(es)));
      if (std::abs(eb) <= tb && std::abs(es) <= ts) {
        lo = std::min(lo, s);
        hi = std::max(hi, s);
      }
    }
  };
  // The committed set's verification means (seeds 1-3): far from the targets' ratio.
  const StrengthScalingBound far = strength_scaling_bound(4.485e6, sb_t, tb, 11.05, fs_t, ts);
  const double q = 4.485e6 / 11.05, qs = sb_t / fs_t;
  EXPECT_NEAR(far.ratio, q, 1e-9 * q);
  EXPECT_NEAR(far.target_ratio, qs, 1e-9 * qs);
  EXPECT_NEAR(far.best_error, (qs - q) / (qs + q), 1e-12);
  EXPECT_NEAR(far.best_scale * 4.485e6 / sb_t - 1.0, -far.best_error, 1e-12);
  EXPECT_NEAR(far.best_scale * 11.05 / fs_t - 1.0, far.best_error, 1e-12);
  EXPECT_NEAR(far.ratio_low, qs * 0.98 / 1.03, 1e-9 * qs);
  EXPECT_NEAR(far.ratio_high, qs * 1.02 / 0.97, 1e-9 * qs);
  EXPECT_FALSE(far.reachable);
  double best, lo, hi;
  scan(4.485e6, 11.05, best, lo, hi);
  EXPECT_NEAR(best, far.best_error, 1e-4);
  EXPECT_GT(lo, hi);  // no factor meets both
  // A pair whose ratio is inside the window: the scan's feasible factors are the bound's interval.
  const StrengthScalingBound near = strength_scaling_bound(6.0e6, sb_t, tb, 7.9, fs_t, ts);
  EXPECT_TRUE(near.reachable);
  EXPECT_GE(near.ratio, near.ratio_low);
  EXPECT_LE(near.ratio, near.ratio_high);
  scan(6.0e6, 7.9, best, lo, hi);
  EXPECT_NEAR(lo, near.scale_low, 1e-4);
  EXPECT_NEAR(hi, near.scale_high, 1e-4);
  EXPECT_NEAR(best, near.best_error, 1e-4);
  // Just outside the window's lower edge: out of reach.
  EXPECT_FALSE(strength_scaling_bound(qs * 0.98 / 1.03 * 0.999 * 8.0, sb_t, tb, 8.0, fs_t, ts).reachable);
  EXPECT_TRUE(strength_scaling_bound(qs * 0.98 / 1.03 * 1.001 * 8.0, sb_t, tb, 8.0, fs_t, ts).reachable);
  // Against the paper's targets and the calibration's tolerances: the same bound, and none without a ratio.
  const std::optional<StrengthScalingBound> paper = paper_strength_scaling_bound(4.485e6, 11.05);
  ASSERT_TRUE(paper.has_value());
  EXPECT_DOUBLE_EQ(paper->best_error, far.best_error);
  EXPECT_DOUBLE_EQ(paper->ratio_low, far.ratio_low);
  EXPECT_FALSE(paper_strength_scaling_bound(4.485e6, 0.0).has_value());
  EXPECT_FALSE(paper_strength_scaling_bound(-1.0, 11.05).has_value());
  // Bad input names what is wrong.
  EXPECT_THROW(strength_scaling_bound(-1.0, sb_t, tb, 8.0, fs_t, ts), std::invalid_argument);
  EXPECT_THROW(strength_scaling_bound(6e6, sb_t, tb, 8.0, fs_t, 1.0), std::invalid_argument);
  try {
    strength_scaling_bound(6e6, sb_t, tb, 0.0, fs_t, ts);
    FAIL() << "a zero shear mean was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("shear mean"), std::string::npos) << e.what();
  }
}

// ---- the stalk parameter file ----

TEST(StalkParams, RoundTripKeepsEveryValue) {
  StalkParameters p;
  p.spec.packing = dem::Packing::kRandomDense;
  p.spec.seed = 7;
  p.spec.bond.normal_stiffness = 2.345678912e11;
  p.spec.bond.shear_stiffness = 8.1e10;
  p.spec.bond.tensile_strength = 1.23456789e7;
  p.spec.bond.shear_strength = 4.5e6;
  p.spec.bond.radius = 0.1612345e-3;
  dem::BondParams off = p.spec.bond;
  off.tensile_strength = 9.9e6;
  p.bond_feedback_off = off;
  p.provenance["method"] = "stalklab calibrate all";
  p.spec.rind_thickness = 0.45e-3;
  p.spec.rind_stiffness_factor = 1.5;
  p.spec.rind_strength_factor = 2.25;
  p.spec.axial_bond_angle = 0.5;
  p.spec.axial_normal_stiffness_factor = 3.5;
  p.spec.axial_tensile_strength_factor = 4.5;
  p.spec.fine_radius = 0.1e-3;
  p.spec.fine_width = 3e-3;
  p.spec.fine_transition = 1e-3;
  const std::string text = to_stalk_toml(p, "test file\nsecond line");
  const StalkParameters q = parse_stalk_toml(text, "x.toml");
  EXPECT_EQ(q.source, "x.toml");
  EXPECT_EQ(q.spec.packing, dem::Packing::kRandomDense);
  EXPECT_EQ(q.spec.seed, 7u);
  EXPECT_DOUBLE_EQ(q.spec.bond.normal_stiffness, p.spec.bond.normal_stiffness);
  EXPECT_DOUBLE_EQ(q.spec.bond.tensile_strength, p.spec.bond.tensile_strength);
  EXPECT_NEAR(q.spec.bond.radius, p.spec.bond.radius, 1e-15);
  EXPECT_DOUBLE_EQ(q.spec.diameter, p.spec.diameter);
  ASSERT_TRUE(q.bond_feedback_off.has_value());
  EXPECT_DOUBLE_EQ(q.for_feedback(false).bond.tensile_strength, 9.9e6);
  EXPECT_DOUBLE_EQ(q.for_feedback(true).bond.tensile_strength, p.spec.bond.tensile_strength);
  EXPECT_EQ(q.provenance.at("method"), "stalklab calibrate all");
  EXPECT_NEAR(q.spec.rind_thickness, 0.45e-3, 1e-15);
  EXPECT_DOUBLE_EQ(q.spec.rind_stiffness_factor, 1.5);
  EXPECT_DOUBLE_EQ(q.for_feedback(false).rind_strength_factor, 2.25);  // the rind factors apply to both bond sets
  EXPECT_NEAR(q.spec.axial_bond_angle, 0.5, 1e-9);
  EXPECT_DOUBLE_EQ(q.spec.axial_normal_stiffness_factor, 3.5);
  EXPECT_DOUBLE_EQ(q.for_feedback(false).axial_tensile_strength_factor, 4.5);
  EXPECT_NEAR(q.spec.fine_radius, 0.1e-3, 1e-15);
  EXPECT_NEAR(q.spec.fine_width, 3e-3, 1e-15);
  EXPECT_NEAR(q.spec.fine_transition, 1e-3, 1e-15);
  EXPECT_LT(q.spec.fine_centre, 0.0);  // mid-length: not written
  EXPECT_EQ(text.find("centre_mm"), std::string::npos);
  EXPECT_FALSE(q.spec.fine_zone_cutting_only);  // every protocol builds it: not written
  EXPECT_EQ(text.find("protocols"), std::string::npos);
  // A cutting zone (calibrate targets writes one) says so and reads back as one.
  p.spec.fine_zone_cutting_only = true;
  const std::string cutting = to_stalk_toml(p, "cutting zone");
  EXPECT_NE(cutting.find("protocols = \"cutting\""), std::string::npos) << cutting;
  EXPECT_TRUE(parse_stalk_toml(cutting, "c.toml").spec.fine_zone_cutting_only);
  EXPECT_FALSE(parse_stalk_toml("[stalk]\npacking = \"random\"\n[fine_zone]\nparticle_radius_mm = 0.1\n"
                                "protocols = \"all\"\n", "a.toml").spec.fine_zone_cutting_only);
}

// The model extensions (taper, ovality, bond-strength scatter) are [stalk] keys: read, and written back only when
// on, so that a file without them reads and writes as before.
TEST(StalkParams, ModelExtensionsRoundTripAndAreWrittenOnlyWhenOn) {
  StalkParameters p;
  p.spec.taper = -0.125;
  p.spec.ovality = 0.0625;
  p.spec.strength_weibull_modulus = 4.5;
  p.spec.strength_weibull_seed = 11;
  const std::string text = to_stalk_toml(p, "extensions");
  const StalkParameters q = parse_stalk_toml(text, "x.toml");
  EXPECT_EQ(q.spec.taper, -0.125);
  EXPECT_EQ(q.spec.ovality, 0.0625);
  EXPECT_EQ(q.spec.strength_weibull_modulus, 4.5);
  EXPECT_EQ(q.spec.strength_weibull_seed, 11u);
  EXPECT_EQ(q.for_feedback(false).taper, -0.125);  // geometry and scatter hold for both bond sets

  const std::string plain = to_stalk_toml(StalkParameters{}, "plain");
  for (const char* key : {"taper", "ovality", "weibull_modulus", "weibull_seed"})
    EXPECT_EQ(plain.find(key), std::string::npos) << key;
  const StalkParameters r = parse_stalk_toml("[stalk]\ntaper = 0.2\nweibull_modulus = 8\n", "y.toml");
  EXPECT_EQ(r.spec.taper, 0.2);
  EXPECT_EQ(r.spec.ovality, 0.0);
  EXPECT_EQ(r.spec.strength_weibull_modulus, 8.0);
  EXPECT_EQ(r.spec.strength_weibull_seed, 1u);
}

// The EDEM-compatibility bond options (dem/bond_law.h) are [bond] keys: read, and written back only when set.
TEST(StalkParams, EdemBondOptionsRoundTripAndAreWrittenOnlyWhenSet) {
  StalkParameters p;
  p.spec.bond.normal_criterion = dem::NormalCriterion::kAxialMagnitude;
  p.spec.bond.separation_loss_scale = 1.125;
  const std::string text = to_stalk_toml(p, "edem");
  const StalkParameters q = parse_stalk_toml(text, "x.toml");
  EXPECT_EQ(q.spec.bond.normal_criterion, dem::NormalCriterion::kAxialMagnitude);
  EXPECT_EQ(q.spec.bond.separation_loss_scale, 1.125);
  const std::string plain = to_stalk_toml(StalkParameters{}, "plain");
  for (const char* key : {"normal_criterion", "separation_loss_scale"})
    EXPECT_EQ(plain.find(key), std::string::npos) << key;
  for (const char* bad : {"[bond]\nnormal_criterion = \"axial\"\n", "[bond]\nseparation_loss_scale = 0.5\n"}) {
    try {
      parse_stalk_toml(bad, "bad.toml");
      FAIL() << "accepted: " << bad;
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find("bad.toml:bond."), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("valid"), std::string::npos) << e.what();
    }
  }
}

TEST(StalkParams, AbsentKeysKeepTheBaseAndOffInheritsBond) {
  const StalkParameters q = parse_stalk_toml("[bond]\ntensile_strength_Pa = 2e7\n[bond_feedback_off]\nshear_strength_Pa = 1e6\n",
                                             "y.toml");
  const dem::StalkSpec builtin;
  EXPECT_DOUBLE_EQ(q.spec.bond.normal_stiffness, builtin.bond.normal_stiffness);
  EXPECT_DOUBLE_EQ(q.spec.bond.tensile_strength, 2e7);
  EXPECT_DOUBLE_EQ(q.for_feedback(false).bond.tensile_strength, 2e7);
  EXPECT_DOUBLE_EQ(q.for_feedback(false).bond.shear_strength, 1e6);
  EXPECT_DOUBLE_EQ(q.for_feedback(true).bond.shear_strength, builtin.bond.shear_strength);
}

void expect_error(const std::string& text, const std::string& what) {
  try {
    parse_stalk_toml(text, "bad.toml");
    FAIL() << "accepted: " << text;
  } catch (const StalkParamsError& e) {
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

TEST(StalkParams, BadFilesNameFileTableAndKey) {
  expect_error("[bond]\nnormal_stiffnes_N_per_m3 = 1e11\n", "bad.toml:bond.normal_stiffnes_N_per_m3: unknown key");
  expect_error("[bond]\nnormal_stiffness_N_per_m3 = -1e11\n", "bad.toml:bond.normal_stiffness_N_per_m3: -1e+11 is out of range (valid: > 0 N/m^3)");
  expect_error("[bond]\nradius_mm = \"big\"\n", "bad.toml:bond.radius_mm: expected a number");
  expect_error("[stalk]\npacking = \"hex\"\n", "bad.toml:stalk.packing: 'hex' is not valid (valid: fcc, random)");
  expect_error("[stalk]\nsolid_fraction = 0.9\n", "bad.toml: stalk.solid_fraction = 0.9 is invalid (valid: 0.2 < phi <= 0.64)");
  expect_error("[stalks]\n", "unknown key 'stalks'");
  expect_error("[rind]\nstrength_factor = 0\n", "bad.toml:rind.strength_factor: 0 is out of range (valid: 0 < factor < 1000)");
  expect_error("[rind]\nthickness = 0.3\n", "bad.toml:rind.thickness: unknown key");
  expect_error("[axial]\nangle_deg = 95\n", "bad.toml:axial.angle_deg: out of range");
  expect_error("[axial]\ntensile_strength_factor = 0\n", "bad.toml:axial.tensile_strength_factor: 0 is out of range");
  const std::string random = "[stalk]\npacking = \"random\"\n";
  expect_error(random + "[fine_zone]\nparticle_radius_mm = 0.2\n",
               "bad.toml:fine_zone.particle_radius_mm: must be below [stalk] particle_radius_mm = 0.2");
  expect_error("[stalk]\npacking = \"fcc\"\n[fine_zone]\nparticle_radius_mm = 0.1\n",
               "bad.toml:fine_zone.particle_radius_mm: a fine zone needs [stalk] packing = \"random\"");
  expect_error(random + "[fine_zone]\nparticle_radius_mm = 0.1\nwidth_mm = 42\n",
               "bad.toml:fine_zone.width_mm: width_mm + 2 transition_mm must not exceed");
  expect_error(random + "[fine_zone]\nparticle_radius_mm = 0.1\ntransition_mm = -1\n",
               "bad.toml:fine_zone.transition_mm: -1 is out of range");
  expect_error(random + "[fine_zone]\nparticle_radius_mm = 0.1\ncentre_mm = 50\n",
               "bad.toml:fine_zone.centre_mm: must lie within the stalk");
  expect_error(random + "[fine_zone]\nradius_mm = 0.1\n", "bad.toml:fine_zone.radius_mm: unknown key");
  expect_error(random + "[fine_zone]\nparticle_radius_mm = 0.1\nprotocols = \"bend\"\n",
               "bad.toml:fine_zone.protocols: 'bend' is not valid (valid: all, cutting)");
  expect_error("[stalk]\ntaper = 1\n", "bad.toml:stalk.taper: 1 is out of range (valid: -1 < t < 1");
  expect_error("[stalk]\novality = 0.5\n", "bad.toml:stalk.ovality: 0.5 is out of range (valid: 0 <= e < 0.5");
  expect_error("[stalk]\nweibull_modulus = 0.3\n", "bad.toml:stalk.weibull_modulus: out of range (valid: 0 (no scatter) or 0.5 <= m <= 1000)");
  expect_error("[stalk]\nweibull_modulus = -2\n", "bad.toml:stalk.weibull_modulus: -2 is out of range");
  expect_error("[stalk]\nweibull_seed = -1\n", "bad.toml:stalk.weibull_seed");
  expect_error("[stalk]\nparticle_radius_mm = 0.8\ntaper = 0.9\novality = 0.4\n",
               "bad.toml: stalk.taper = 0.9 is invalid (valid: a narrowest stalk width");
  expect_error("[bond\n", "bad.toml:1:");
  expect_error("bond = 3\n", "expected a table [bond]");
  EXPECT_THROW(load_stalk_toml("/nonexistent/stalk.toml"), StalkParamsError);
}

TEST(StalkParams, TheDefaultStalkIsTheCommittedFile) {
  const StalkParameters& p = default_stalk_parameters();
  // The repository carries calibration/stalk.toml; the default stalk of the protocols is read from it.
  EXPECT_EQ(p.source.rfind("built-in", 0), std::string::npos) << p.source;
  EXPECT_NE(p.source.find("calibration/stalk.toml"), std::string::npos) << p.source;
  EXPECT_EQ(p.provenance.count("method"), 1u) << "the default file is written by stalklab calibrate";
  EXPECT_EQ(default_stalk().bond.normal_stiffness, p.spec.bond.normal_stiffness);
}

}  // namespace
}  // namespace stalklab::lab
