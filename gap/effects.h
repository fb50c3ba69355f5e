// Candidate unmodelled effects of the gap diagnosis, as changes of the engine's model.
//
// Every effect acts through a few engine knobs (Knob): dimensionless levels u that change a run's stalk, u = 0
// being the base model. The diagnosis fits one surrogate per knob from engine runs (gap/surrogate.h) and an effect
// maps its 0-2 parameters and a sample's context (its diameter, bench speed, covariates) to knob levels, so the
// effect's signature on every sample comes from the surrogates without a run per sample. Two knobs are the base
// calibration's own (bond stiffness and bond strength): a candidate whose signature those can absorb is flagged
// non-identifiable.
#pragma once

#include <array>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "dem/stalk_builder.h"
#include "gap/dataset.h"

namespace stalklab::gap {

enum class Knob {
  kStiffness,      // k_n, k_t times e^u (every bond population)
  kStrength,       // sigma_max, tau_max times e^u
  kDiameter,       // stalk diameter times e^u
  kRindStiffness,  // rind bonds: stiffness factor e^u (second bond population)
  kRindStrength,   // rind bonds: strength factor e^u
  kWeibull,        // bond-strength scatter: Weibull modulus 1/u (u = 0: none)
  kTaper,          // taper t = u
  kOvality,        // ovality e = u
};
inline constexpr int kKnobCount = 8;
using KnobLevels = std::array<double, kKnobCount>;

struct KnobInfo {
  Knob knob;
  const char* name;
  const char* meaning;
  std::array<double, 4> levels;  // the surrogate's run levels (u = 0 is the base)
  bool base_parameter;           // the base calibration fits this knob
};
const KnobInfo& knob_info(Knob k);
const char* to_string(Knob k);

// Applies the levels to a run's stalk. Throws std::invalid_argument when a level is outside what the engine takes.
void apply_knobs(const KnobLevels& u, dem::StalkSpec& stalk);

// What an effect sees of a sample.
struct SampleContext {
  double log_diameter = 0.0;          // log(D_i / D_ref); 0 when the manifest gives no diameter
  double log_speed = 0.0;             // log(v_i / v_ref)
  std::map<std::string, double> z;    // numeric covariates, standardised over the dataset (missing: absent)
};
// The contexts of a dataset's samples (references: the mean diameter, the geometric mean speed; covariates
// standardised to mean 0, SD 1 over the samples that have them).
std::vector<SampleContext> sample_contexts(const Dataset& d);

struct EffectParam {
  std::string name;
  std::string unit;
  double lo = 0.0, hi = 0.0;          // bounds of the fit
  double reference = 0.0;             // a typical non-neutral value (identifiability check, blind-test scale)
};

struct Effect {
  std::string id;                     // "geometry", "covariate:moisture", "second_population", ...
  std::string title;                  // words for the report
  std::string mechanism;              // what it changes in the engine
  std::vector<EffectParam> params;
  bool decoy = false;                 // collinear with a base parameter by construction (blind test's decoy)
  // Knob levels of a sample for parameters theta (base knobs 0).
  std::function<KnobLevels(const std::vector<double>& theta, const SampleContext&)> knobs;
};

// The candidates for a dataset: per-sample geometry (when diameters vary), a covariate-linked bond law per numeric
// covariate, a second (rind) bond population, Weibull bond-strength scatter, rate-scaled strength (bench speed),
// taper, ovality; and, with `include_decoy`, a uniform strength scale that the base calibration absorbs.
std::vector<Effect> candidate_effects(const Dataset& d, bool include_decoy);
// One effect by id (as above; "covariate:NAME" for any NAME). Throws std::invalid_argument listing the ids.
Effect effect_by_id(const std::string& id);

}  // namespace stalklab::gap
