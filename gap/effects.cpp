#include "gap/effects.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace stalklab::gap {
namespace {

// Surrogate levels: two-sided knobs at +-0.2 and +-0.4 (factors 0.67-1.49), one-sided knobs over their range.
const std::array<KnobInfo, kKnobCount> kKnobs{{
    {Knob::kStiffness, "stiffness", "bond k_n, k_t x e^u", {-0.4, -0.2, 0.2, 0.4}, true},
    {Knob::kStrength, "strength", "bond sigma_max, tau_max x e^u", {-0.4, -0.2, 0.2, 0.4}, true},
    {Knob::kDiameter, "diameter", "stalk diameter x e^u", {-0.2, -0.1, 0.1, 0.2}, false},
    {Knob::kRindStiffness, "rind_stiffness", "rind bonds' stiffness factor e^u", {-0.8, -0.4, 0.4, 0.8}, false},
    {Knob::kRindStrength, "rind_strength", "rind bonds' strength factor e^u", {-0.8, -0.4, 0.4, 0.8}, false},
    {Knob::kWeibull, "weibull", "bond-strength Weibull modulus m = 1/u", {0.1, 0.2, 0.35, 0.5}, false},
    {Knob::kTaper, "taper", "relative diameter difference between the ends", {0.1, 0.2, 0.3, 0.4}, false},
    {Knob::kOvality, "ovality", "cross-section ellipse, semi-axes (1 +- e) at kept area", {0.05, 0.1, 0.15, 0.2}, false},
}};

KnobLevels zero() { return KnobLevels{}; }

}  // namespace

const KnobInfo& knob_info(Knob k) { return kKnobs[static_cast<int>(k)]; }
const char* to_string(Knob k) { return knob_info(k).name; }

void apply_knobs(const KnobLevels& u, dem::StalkSpec& s) {
  const auto at = [&](Knob k) { return u[static_cast<int>(k)]; };
  if (double a = at(Knob::kStiffness); a != 0.0) {
    s.bond.normal_stiffness *= std::exp(a);
    s.bond.shear_stiffness *= std::exp(a);
  }
  if (double a = at(Knob::kStrength); a != 0.0) {
    s.bond.tensile_strength *= std::exp(a);
    s.bond.shear_strength *= std::exp(a);
  }
  if (double a = at(Knob::kDiameter); a != 0.0) s.diameter *= std::exp(a);
  if (double a = at(Knob::kRindStiffness); a != 0.0) s.rind_stiffness_factor *= std::exp(a);
  if (double a = at(Knob::kRindStrength); a != 0.0) s.rind_strength_factor *= std::exp(a);
#ifdef STALKLAB_GAP_SHAPE_KNOBS
  if (double a = at(Knob::kWeibull); a != 0.0) {
    if (a < 0.0) throw std::invalid_argument("knob weibull: level " + std::to_string(a) + " must be >= 0 (1 / Weibull modulus)");
    s.strength_weibull_modulus = 1.0 / a;
    s.strength_weibull_seed = s.seed;
  }
  if (double a = at(Knob::kTaper); a != 0.0) s.taper = a;
  if (double a = at(Knob::kOvality); a != 0.0) s.ovality = a;
#else
  if (at(Knob::kWeibull) != 0.0 || at(Knob::kTaper) != 0.0 || at(Knob::kOvality) != 0.0) throw std::invalid_argument("shape knobs not built");
#endif
}

std::vector<SampleContext> sample_contexts(const Dataset& d) {
  const std::size_t n = d.samples.size();
  std::vector<SampleContext> ctx(n);
  if (n == 0) return ctx;
  double log_d = 0.0, log_v = 0.0;
  for (const Sample& s : d.samples) log_d += std::log(s.diameter), log_v += std::log(s.speed);
  log_d /= static_cast<double>(n);
  log_v /= static_cast<double>(n);
  for (std::size_t i = 0; i < n; ++i) {
    ctx[i].log_diameter = std::log(d.samples[i].diameter) - log_d;
    ctx[i].log_speed = std::log(d.samples[i].speed) - log_v;
  }
  for (const std::string& c : d.numeric_covariates) {
    double sum = 0.0, sum2 = 0.0;
    int m = 0;
    for (const Sample& s : d.samples)
      if (auto it = s.numeric.find(c); it != s.numeric.end() && std::isfinite(it->second))
        sum += it->second, sum2 += it->second * it->second, ++m;
    if (m < 2) continue;
    const double mean = sum / m, var = std::max(0.0, sum2 / m - mean * mean);
    const double sd = std::sqrt(var * m / (m - 1));
    if (!(sd > 0.0)) continue;
    for (std::size_t i = 0; i < n; ++i)
      if (auto it = d.samples[i].numeric.find(c); it != d.samples[i].numeric.end() && std::isfinite(it->second))
        ctx[i].z[c] = (it->second - mean) / sd;
  }
  return ctx;
}

Effect effect_by_id(const std::string& id) {
  Effect e;
  e.id = id;
  if (id == "geometry") {
    e.title = "per-sample geometry";
    e.mechanism = "each sample's own diameter instead of the mean stalk's";
    e.knobs = [](const std::vector<double>&, const SampleContext& c) {
      KnobLevels u = zero();
      u[static_cast<int>(Knob::kDiameter)] = c.log_diameter;
      return u;
    };
  } else if (id.rfind("covariate:", 0) == 0) {
    const std::string cov = id.substr(10);
    if (cov.empty()) throw std::invalid_argument("effect 'covariate:': name the covariate column, e.g. covariate:moisture");
    e.title = "bond law linked to " + cov;
    e.mechanism = "bond stiffness x exp(a_k z) and strength x exp(a_s z), z the standardised " + cov;
    e.params = {{"a_k", "per SD of " + cov, -0.5, 0.5, 0.2}, {"a_s", "per SD of " + cov, -0.5, 0.5, 0.2}};
    e.knobs = [cov](const std::vector<double>& th, const SampleContext& c) {
      KnobLevels u = zero();
      const auto it = c.z.find(cov);
      const double z = it == c.z.end() ? 0.0 : it->second;
      u[static_cast<int>(Knob::kStiffness)] = th[0] * z;
      u[static_cast<int>(Knob::kStrength)] = th[1] * z;
      return u;
    };
  } else if (id == "second_population") {
    e.title = "second bond population (rind)";
    e.mechanism = "bonds between rind particles with their own stiffness and strength factors";
    e.params = {{"log_rind_stiffness", "ln factor", -1.0, 1.0, 0.6}, {"log_rind_strength", "ln factor", -1.0, 1.0, 0.6}};
    e.knobs = [](const std::vector<double>& th, const SampleContext&) {
      KnobLevels u = zero();
      u[static_cast<int>(Knob::kRindStiffness)] = th[0];
      u[static_cast<int>(Knob::kRindStrength)] = th[1];
      return u;
    };
  } else if (id == "weibull_scatter") {
    e.title = "bond-strength scatter (Weibull)";
    e.mechanism = "each bond's strengths times a mean-1 Weibull factor of modulus m = 1/u (the scale is the base strength)";
    e.params = {{"inverse_modulus", "1/m", 0.0, 0.6, 0.35}};
    e.knobs = [](const std::vector<double>& th, const SampleContext&) {
      KnobLevels u = zero();
      u[static_cast<int>(Knob::kWeibull)] = th[0];
      return u;
    };
  } else if (id == "rate") {
    e.title = "loading-rate dependence";
    e.mechanism = "bond strengths x (v / v_ref)^n, v the bench speed of each sample";
    e.params = {{"n", "-", -0.3, 0.3, 0.12}};
    e.knobs = [](const std::vector<double>& th, const SampleContext& c) {
      KnobLevels u = zero();
      u[static_cast<int>(Knob::kStrength)] = th[0] * c.log_speed;
      return u;
    };
  } else if (id == "taper") {
    e.title = "taper";
    e.mechanism = "diameter varying linearly along the stalk, D (1 + t (x/L - 1/2))";
    e.params = {{"t", "-", 0.0, 0.45, 0.3}};
    e.knobs = [](const std::vector<double>& th, const SampleContext&) {
      KnobLevels u = zero();
      u[static_cast<int>(Knob::kTaper)] = th[0];
      return u;
    };
  } else if (id == "ovality") {
    e.title = "ovality";
    e.mechanism = "elliptical cross-section at the round one's area, the short axis along the load";
    e.params = {{"e", "-", 0.0, 0.25, 0.15}};
    e.knobs = [](const std::vector<double>& th, const SampleContext&) {
      KnobLevels u = zero();
      u[static_cast<int>(Knob::kOvality)] = th[0];
      return u;
    };
  } else if (id == "uniform_strength") {
    e.title = "uniform strength scale (decoy)";
    e.mechanism = "every sample's bond strengths times one factor: what the base calibration's strength already is";
    e.params = {{"log_scale", "ln factor", -0.5, 0.5, 0.25}};
    e.decoy = true;
    e.knobs = [](const std::vector<double>& th, const SampleContext&) {
      KnobLevels u = zero();
      u[static_cast<int>(Knob::kStrength)] = th[0];
      return u;
    };
  } else {
    throw std::invalid_argument("unknown effect '" + id + "': valid are geometry, covariate:NAME, second_population, "
                                "weibull_scatter, rate, taper, ovality, uniform_strength");
  }
  return e;
}

std::vector<Effect> candidate_effects(const Dataset& d, bool include_decoy) {
  std::vector<Effect> out;
  out.push_back(effect_by_id("geometry"));
  for (const std::string& c : d.numeric_covariates) out.push_back(effect_by_id("covariate:" + c));
  for (const char* id : {"second_population", "weibull_scatter", "rate", "taper", "ovality"}) out.push_back(effect_by_id(id));
  if (include_decoy) out.push_back(effect_by_id("uniform_strength"));
  return out;
}

}  // namespace stalklab::gap
