// The diagnosis on a surrogate of known responses (no engine runs): synthetic residuals made from a known effect
// plus Gaussian noise must give that effect back with its parameters; pure noise must name nothing; a candidate
// the base knobs span must be flagged; the SHA-256 of the blind test's key commitment against FIPS 180-4 vectors.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "gap/blindtest.h"
#include "gap/diagnose.h"
#include "gap/effects.h"

namespace stalklab::gap {
namespace {

// Responses per knob (b1 per feature: elastic, peak, displacement at peak, post-peak energy, secondary ratio).
Surrogate known_surrogate() {
  Surrogate sg;
  sg.test = TestKind::kBend;
  sg.packings = 6;
  sg.base.fill(0.0);
  sg.packing_sd = {0.03, 0.03, 0.03, 0.05, 0.02};
  const double b1[kKnobCount][kFeatureCount] = {
      {1.0, 0.3, -0.7, 0.2, 0.0},    // stiffness
      {0.0, 1.0, 0.9, 1.0, 0.0},     // strength
      {0.1, 0.2, 0.1, 0.3, 0.0},     // diameter
      {0.5, 0.2, -0.3, 0.1, 0.05},   // rind stiffness
      {0.0, 0.4, 0.3, -0.4, 0.2},    // rind strength
      {0.0, -0.3, -0.2, 0.6, 0.1},   // weibull
      {-0.2, -0.3, 0.25, 0.0, 0.0},  // taper
      {-0.9, -0.6, 0.5, -0.1, 0.0},  // ovality
  };
  for (int k = 0; k < kKnobCount; ++k)
    for (int f = 0; f < kFeatureCount; ++f) sg.response[k][f] = {b1[k][f], 0.0};
  return sg;
}

struct Synthetic {
  Dataset data;
  std::vector<int> rows;
  std::vector<MeasuredSample> measured;
  std::vector<FeatureValues> truth;  // the effect's contribution per sample
};

Synthetic make_data(const std::string& effect, const std::vector<double>& theta, int n, std::uint64_t seed,
                    bool vary_speed = true) {
  const Surrogate sg = known_surrogate();
  Synthetic s;
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> moist(39.5, 46.0), logv(std::log(0.5e-3), std::log(10e-3));
  s.data.numeric_covariates = {"moisture"};
  s.data.group_covariates = {"batch"};
  for (int i = 0; i < n; ++i) {
    Sample x;
    x.id = "S" + std::to_string(i);
    x.diameter = 3.68e-3;
    x.span = 30e-3;
    x.speed = vary_speed ? std::exp(logv(g)) : 2e-3;
    x.numeric["moisture"] = moist(g);
    x.labels["batch"] = std::string(1, static_cast<char>('A' + i % 4));
    s.data.samples.push_back(x);
    s.rows.push_back(i);
  }
  const std::vector<SampleContext> ctx = sample_contexts(s.data);
  std::normal_distribution<double> nd(0.0, 1.0);
  for (int i = 0; i < n; ++i) {
    FeatureValues c{};
    if (effect != "none") c = sg.delta(effect_by_id(effect).knobs(theta, ctx[i]));
    MeasuredSample m;
    for (int f = 0; f < kFeatureCount; ++f) m.y[f] = c[f] + sg.packing_sd[f] * nd(g);
    s.measured.push_back(m);
    s.truth.push_back(c);
  }
  return s;
}

DiagnosisOptions quick_options() {
  DiagnosisOptions o;
  o.bootstrap = 400;
  o.permutations = 400;
  o.include_decoy = true;
  return o;
}

const CandidateResult& find(const Diagnosis& d, const std::string& id) {
  for (const CandidateResult& c : d.ranking)
    if (c.effect == id) return c;
  throw std::runtime_error("no candidate " + id);
}

TEST(GapDiagnosis, KnobResponseIsQuadraticInsideItsLevelsAndLinearBeyond) {
  Surrogate sg = known_surrogate();
  sg.response[0][0] = {0.8, 0.5};
  KnobLevels u{};
  u[0] = 0.3;  // inside the stiffness levels (+-0.4)
  EXPECT_NEAR(sg.delta(u)[0], 0.8 * 0.3 + 0.5 * 0.09, 1e-12);
  u[0] = 0.6;  // beyond: g(0.4) + g'(0.4) (0.6 - 0.4)
  EXPECT_NEAR(sg.delta(u)[0], 0.8 * 0.4 + 0.5 * 0.16 + (0.8 + 2 * 0.5 * 0.4) * 0.2, 1e-12);
}

TEST(GapDiagnosis, BeamModulusFeatureIsTheClosedForm) {
  CurveFeatures cf;
  cf.stiffness = 2000.0;  // N/m
  cf.f_max = 3.9;
  cf.displacement_at_peak = 2e-3;
  const double L = 30e-3, D = 3.68e-3;
  const FeatureValues y = curve_feature_values(cf, TestKind::kBend, L, D);
  const double I = 3.14159265358979323846 * std::pow(D, 4) / 64.0;
  EXPECT_NEAR(y[0], std::log(2000.0 * L * L * L / (48.0 * I)), 1e-12);
  EXPECT_NEAR(y[1], std::log(8.0 * 3.9 * L / (3.14159265358979323846 * D * D * D)), 1e-12);
  EXPECT_NEAR(y[2], std::log(2e-3), 1e-12);
}

TEST(GapDiagnosis, CovariateLawIsFoundWithItsParameters) {
  const Synthetic s = make_data("covariate:moisture", {0.1, 0.2}, 20, 7);
  const Diagnosis d = diagnose_measured(s.data, s.rows, s.measured, known_surrogate(), quick_options());
  EXPECT_EQ(d.winner, "covariate:moisture") << d.verdict_text;
  EXPECT_EQ(d.verdict, "explained");
  const CandidateResult& c = find(d, "covariate:moisture");
  ASSERT_EQ(c.theta.size(), 2u);
  EXPECT_NEAR(c.theta[0], 0.1, 0.03);
  EXPECT_NEAR(c.theta[1], 0.2, 0.03);
  EXPECT_GT(c.shrink_loo.estimate, 0.6);
  EXPECT_TRUE(c.identifiable);
  // Where across samples: the peak residual trends with moisture, after Holm.
  bool trend = false;
  for (const CovariateTrend& t : d.trends) trend |= t.covariate == "moisture" && t.feature == "peak" && t.test.p_adjusted < 0.05;
  EXPECT_TRUE(trend);
  // The oracle with the true contributions shrinks the gap as far as the fitted effect does.
  const Interval o = oracle_shrink(d, s.truth, known_surrogate(), quick_options());
  EXPECT_NEAR(o.estimate, c.shrink_loo.estimate, 0.1);
}

TEST(GapDiagnosis, WeibullScatterIsFoundAndLocatedInThePostPeak) {
  const Synthetic s = make_data("weibull_scatter", {0.4}, 16, 11);
  const Diagnosis d = diagnose_measured(s.data, s.rows, s.measured, known_surrogate(), quick_options());
  EXPECT_EQ(d.winner, "weibull_scatter") << d.verdict_text;
  EXPECT_NEAR(find(d, "weibull_scatter").theta[0], 0.4, 0.08);
  EXPECT_EQ(d.located_phase, "post-peak");
}

TEST(GapDiagnosis, PureNoiseNamesNothing) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const Synthetic s = make_data("none", {}, 16, seed);
    const Diagnosis d = diagnose_measured(s.data, s.rows, s.measured, known_surrogate(), quick_options());
    EXPECT_EQ(d.winner, "") << "seed " << seed << ": " << d.verdict_text;
    EXPECT_NE(d.verdict, "explained");
  }
}

TEST(GapDiagnosis, TheDecoyIsFlaggedNotNamed) {
  const Synthetic s = make_data("uniform_strength", {0.3}, 16, 5);
  const Diagnosis d = diagnose_measured(s.data, s.rows, s.measured, known_surrogate(), quick_options());
  const CandidateResult& c = find(d, "uniform_strength");
  EXPECT_FALSE(c.identifiable);
  EXPECT_LT(c.identifiable_share, 1e-6);
  EXPECT_FALSE(c.identifiability_note.empty());
  EXPECT_EQ(d.winner, "");
  // The recalibration takes the strength shift up.
  EXPECT_NEAR(d.recalibration[1], 0.3, 0.05);
}

TEST(GapDiagnosis, RateHasNoSignatureWhenEverySampleRanAtOneSpeed) {
  const Synthetic s = make_data("none", {}, 12, 4, /*vary_speed=*/false);
  const Diagnosis d = diagnose_measured(s.data, s.rows, s.measured, known_surrogate(), quick_options());
  const CandidateResult& c = find(d, "rate");
  EXPECT_FALSE(c.identifiable);
  EXPECT_NE(c.identifiability_note.find("no signature"), std::string::npos);
}

TEST(GapDiagnosis, CalibrationSamplesFixTheRecalibration) {
  Synthetic s = make_data("uniform_strength", {0.25}, 16, 9);
  DiagnosisOptions o = quick_options();
  o.calibrate_on = {0, 1, 2, 3, 4, 5};
  const Diagnosis d = diagnose_measured(s.data, s.rows, s.measured, known_surrogate(), o);
  EXPECT_EQ(d.samples, 10);
  EXPECT_NEAR(d.recalibration[1], 0.25, 0.06);
}

TEST(GapBlindTest, Sha256MatchesTheFipsVectors) {
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
}

TEST(GapEffects, EveryCandidateMapsItsParametersOntoKnobs) {
  Dataset d;
  d.numeric_covariates = {"moisture"};
  const std::vector<Effect> c = candidate_effects(d, true);
  EXPECT_EQ(c.size(), 8u);
  SampleContext ctx;
  ctx.z["moisture"] = 1.5;
  ctx.log_speed = std::log(2.0);
  ctx.log_diameter = 0.05;
  const KnobLevels cov = effect_by_id("covariate:moisture").knobs({0.1, 0.2}, ctx);
  EXPECT_DOUBLE_EQ(cov[static_cast<int>(Knob::kStiffness)], 0.15);
  EXPECT_DOUBLE_EQ(cov[static_cast<int>(Knob::kStrength)], 0.30000000000000004);
  EXPECT_DOUBLE_EQ(effect_by_id("rate").knobs({0.1}, ctx)[static_cast<int>(Knob::kStrength)], 0.1 * std::log(2.0));
  EXPECT_DOUBLE_EQ(effect_by_id("geometry").knobs({}, ctx)[static_cast<int>(Knob::kDiameter)], 0.05);
  EXPECT_THROW(effect_by_id("moisture"), std::invalid_argument);
}

}  // namespace
}  // namespace stalklab::gap
