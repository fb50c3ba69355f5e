// The gap diagnosis: where the model departs from a dataset's measurements (along the curve and across samples),
// which candidate unmodelled effect causes it, and how far the gap shrinks once that effect is added.
//
// Data flow (docs/gap.md):
//   manifest + curves --(gap/dataset.h)--> samples --(gap/features.h)--> measured features y_if per sample i, feature f
//   base model + knob levels --(gap/simulator.h, engine runs)--> simulated features --> Surrogate: base values,
//       the packing scatter, and per knob a quadratic response g_kf(u)
//   residuals r_if = y_if - base_f, fitted as r_if ~ sum_k g_kf(u_k(delta, theta, context_i)) with the base knobs
//       (bond stiffness, strength: delta, the recalibration) and each effect's parameters theta; profile likelihood
//       per feature; evidence = log-likelihood gain - (k/2) ln n (BIC, Schwarz 1978; Kass & Raftery 1995);
//       identifiability = the part of the effect's signature that the base knobs cannot absorb;
//       shrink = 1 - held-out squared gap after / before (leave-one-out and leave-one-group-out), bootstrap CI.
// Features (per test; log of positive quantities, so a residual is a relative gap):
//   bend:  elastic  ln E (beam modulus of the elastic slope)   peak  ln sigma_c        pre-peak  ln d_peak
//          post-peak ln W_post (energy over 1 mm past the peak)  post-peak  secondary-peak ratio
//   shear: elastic ln k   peak ln F_max   pre-peak ln d_peak   post-peak ln W_post   post-peak secondary ratio
//   scalar samples: the peak feature only. The toe (its length) is reported, not fitted: a bench artefact.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "gap/dataset.h"
#include "gap/effects.h"
#include "gap/features.h"
#include "gap/simulator.h"
#include "gap/stats.h"

namespace stalklab::gap {

inline constexpr int kFeatureCount = 5;
struct FeatureInfo {
  const char* name;
  Phase phase;
  bool logarithmic;   // residual = ln(measured / simulated); else measured - simulated
  const char* unit;
};
const FeatureInfo& feature_info(int f);
inline constexpr double kPostPeakWindow = 1e-3;  // [m] of travel past the peak for W_post

using FeatureValues = std::array<double, kFeatureCount>;  // NaN: not available
// The feature values of one curve (log where FeatureInfo::logarithmic), with the toe length [m].
FeatureValues curve_feature_values(const CurveFeatures& cf, TestKind test, double span, double diameter);
// Of a sample: from its curve, else its scalar result (the peak feature only).
struct MeasuredSample {
  FeatureValues y{};
  double toe = std::numeric_limits<double>::quiet_NaN();  // [m]
  std::optional<CurveFeatures> features;
};
MeasuredSample measure(const Sample& s, const FeatureOptions& opt = {});

// The surrogate of one test kind: the base model's features (mean over packings), their packing scatter, and
// the response of each knob at its levels, as differences from the base on the same packings (common random
// numbers take the packing scatter out of the responses).
struct Surrogate {
  TestKind test = TestKind::kBend;
  FeatureValues base{};                // mean over packings
  FeatureValues packing_sd{};          // SD over the base packings
  int packings = 0;                    // of the knob runs
  int base_packings = 0;               // of the base runs (the packing scatter)
  // Per knob, per feature: g(u) = b1 u + b2 u^2 (fitted to the levels' mean differences).
  std::array<std::array<std::array<double, 2>, kFeatureCount>, kKnobCount> response{};
  std::array<std::array<std::array<double, 4>, kFeatureCount>, kKnobCount> level_mean{};  // the data fitted
  std::array<std::array<std::array<double, 4>, kFeatureCount>, kKnobCount> level_se{};    // their standard errors
  // Whether a knob's response to a feature is resolved: the Wald test of (b1, b2) = 0 against the levels' standard
  // errors rejects at 1 % (chi^2, 2 degrees of freedom: 9.21). An unresolved response is set to zero, so that packing
  // noise in the differences is never read as a signature.
  std::array<std::array<bool, kFeatureCount>, kKnobCount> resolved{};
  std::vector<Curve> base_curves;      // one per packing, for the report
  int engine_runs = 0;
  double engine_wall_s = 0.0;          // summed over the runs
  double particle_steps = 0.0;
  // Predicted feature change at knob levels u (sum over knobs of their responses).
  FeatureValues delta(const KnobLevels& u) const;
  nlohmann::json to_json() const;
};

struct SurrogatePlan {
  int packings = 4;                    // packing seeds 1..packings (the model's seeds) of the knob runs
  int base_packings = 0;               // of the base runs (0: twice packings): the packing scatter
  std::uint64_t first_seed = 1;
  std::vector<Knob> knobs;             // empty: all
  double diameter = 0.0;               // [m] mean sample diameter (0: the protocol stalk's)
  double span = 0.0;                   // [m] (0: the protocol's)
  double length = 0.0;                 // [m] stalk length (0: the protocol stalk's; at least span + 4 mm)
};
// Builds the surrogate through `runner` (cached runs reused). `progress` gets one line per run.
Surrogate build_surrogate(SimRunner& runner, TestKind test, const SurrogatePlan& plan,
                          const std::function<void(const std::string&)>& progress = {});

struct DiagnosisOptions {
  int bootstrap = 2000;
  int permutations = 2000;
  std::uint64_t seed = 12345;
  double evidence_threshold = 3.0;      // log Bayes factor (BIC/2): "strong" (Kass & Raftery 1995)
  double identifiability_threshold = 0.3;  // share of the signature the base knobs cannot absorb
  double significance = 0.05;
  bool include_decoy = false;
  std::vector<std::string> effects;     // empty: every candidate
  std::vector<int> calibrate_on;        // samples for the base recalibration only (empty: none held apart)
  // How far the base model's own calibration is trusted: a Gaussian prior of this SD on the recalibration's knob
  // levels (ln stiffness, ln strength) when they are refitted with the samples. Infinity: the model is
  // recalibrated freely to these samples (a model calibrated elsewhere, or not at all); 0.05 for a model calibrated
  // to the population the samples come from (the blind test).
  double calibration_sd = std::numeric_limits<double>::infinity();
  std::string group_column;             // leave-one-group-out over this group covariate (empty: the first one)
  FeatureOptions features;
};

struct PhaseGap {
  std::string feature, phase;
  int n = 0;
  Interval mean;                        // of the residual against the base model as given
  Interval mean_recalibrated;           // after the base recalibration (delta)
  double excess = 0.0;                  // mean (r / s)^2 - 1, s the noise SD (packing + measurement)
  double share = 0.0;                   // of the summed positive excess
  double p_value = 1.0;                 // F test of the squared residuals against the noise
};

struct CovariateTrend {
  std::string covariate, feature;
  PermutationTest test;
};

struct CandidateResult {
  std::string effect, title;
  bool decoy = false;
  bool identifiable = false;
  double identifiable_share = 0.0;      // part of the signature outside the base knobs' span
  std::string identifiability_note;
  std::vector<std::pair<std::string, double>> params;
  std::vector<double> theta;
  double log_likelihood_gain = 0.0;
  double evidence = 0.0;                // gain - (k/2) ln n
  // The same against a base recalibrated freely (no prior on its levels): what the candidate adds beyond any
  // recalibration. Equal to evidence when the recalibration is already free.
  double evidence_beyond_recalibration = 0.0;
  Interval shrink_loo;                  // 1 - held-out gap after / before
  std::optional<Interval> shrink_logo;  // leave one group out
  bool named = false;
};

struct Diagnosis {
  TestKind test = TestKind::kBend;
  int samples = 0;
  std::vector<std::string> sample_ids;
  std::vector<FeatureValues> residual;  // per sample, against the base model as given
  std::vector<PhaseGap> where;          // per feature
  std::string located_phase;            // the phase with the largest excess ("" when within noise)
  std::vector<CovariateTrend> trends;   // every covariate x feature tried, Holm-adjusted together
  std::vector<CandidateResult> ranking; // by evidence, identifiable first
  std::optional<CandidateResult> best_pair;
  std::string winner;                   // effect id, "" when none is named
  Interval gap_before{}, gap_after{};  // held-out mean squared standardised gap per sample: base only / with the winner
  std::string verdict;                  // "within-noise" | "explained" | "unexplained"
  std::string verdict_text;
  FeatureValues noise_sd{};             // per feature: packing scatter and measurement noise together
  std::vector<SampleContext> contexts;  // of the diagnosed samples
  std::array<double, 2> recalibration{};  // base knob levels fitted to all samples: ln stiffness, ln strength
  std::vector<std::string> notes;       // metadata filled, features missing, resolution used
  nlohmann::json to_json() const;
};

// Diagnoses the samples of one test kind against a surrogate.
Diagnosis diagnose(const Dataset& data, const std::vector<int>& samples, const Surrogate& surrogate,
                   const DiagnosisOptions& opt = {});
// The same from features already measured (measured[k] of data.samples[samples[k]]).
Diagnosis diagnose_measured(const Dataset& data, const std::vector<int>& samples,
                            const std::vector<MeasuredSample>& measured, const Surrogate& surrogate,
                            const DiagnosisOptions& opt = {});

// Gap of fixed predictions: the held-out shrink when each sample's effect contribution d_i is known (the blind
// test's oracle): 1 - sum |r_i - delta - d_i|^2 / sum |r_i - delta0|^2 with the base recalibration refitted.
Interval oracle_shrink(const Diagnosis& d, const std::vector<FeatureValues>& known_contribution,
                       const Surrogate& surrogate, const DiagnosisOptions& opt = {});

}  // namespace stalklab::gap
