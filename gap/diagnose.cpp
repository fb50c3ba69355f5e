#include "gap/diagnose.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <set>
#include <sstream>

#include <Eigen/Dense>
#include <boost/math/distributions/fisher_f.hpp>

#include "common/units.h"
#include "lab/bend_test.h"
#include "lab/optimize.h"

namespace stalklab::gap {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const std::array<FeatureInfo, kFeatureCount> kFeatures{{
    {"elastic_stiffness", Phase::kElastic, true, "bend: beam modulus E [Pa]; shear: slope [N/m]"},
    {"peak", Phase::kPeak, true, "bend: sigma_c [Pa]; shear: F_max [N]"},
    {"displacement_at_peak", Phase::kPrePeak, true, "m"},
    {"post_peak_energy", Phase::kPostPeak, true, "J over 1 mm past the peak"},
    {"secondary_peak_ratio", Phase::kPostPeak, false, "secondary peak / F_max"},
}};

bool finite(double v) { return std::isfinite(v); }

FeatureValues nan_values() {
  FeatureValues v;
  v.fill(kNaN);
  return v;
}

// Energy under the corrected curve from the peak index over `window` of travel (trapezoids; the last piece cut
// at the window's end). NaN when the curve ends before 80 % of the window.
double post_peak_energy(const CurveFeatures& cf, double window) {
  const auto& x = cf.displacement;
  const auto& f = cf.force;
  const std::size_t p = cf.segments.peak_index;
  if (p >= x.size()) return kNaN;
  const double end = x[p] + window;
  double w = 0.0;
  for (std::size_t i = p + 1; i < x.size(); ++i) {
    if (x[i - 1] >= end) break;
    const double x1 = std::min(x[i], end);
    const double f1 = x[i] > end ? f[i - 1] + (f[i] - f[i - 1]) * (end - x[i - 1]) / (x[i] - x[i - 1]) : f[i];
    w += 0.5 * (f[i - 1] + f1) * (x1 - x[i - 1]);
  }
  if (x.back() < x[p] + 0.8 * window) return kNaN;
  return w;
}

// u -> g(u) of a knob: the quadratic through the origin inside the levels' range, continued linearly beyond.
double knob_response(const std::array<double, 2>& b, const std::array<double, 4>& levels, double u) {
  double lo = 0.0, hi = 0.0;
  for (double l : levels) lo = std::min(lo, l), hi = std::max(hi, l);
  const auto g = [&](double v) { return b[0] * v + b[1] * v * v; };
  const auto dg = [&](double v) { return b[0] + 2.0 * b[1] * v; };
  if (u > hi) return g(hi) + dg(hi) * (u - hi);
  if (u < lo) return g(lo) + dg(lo) * (u - lo);
  return g(u);
}

}  // namespace

const FeatureInfo& feature_info(int f) { return kFeatures.at(f); }

FeatureValues curve_feature_values(const CurveFeatures& cf, TestKind test, double span, double diameter) {
  FeatureValues y = nan_values();
  const double k = test == TestKind::kBend ? beam_modulus(cf.stiffness, span, diameter) : cf.stiffness;
  if (k > 0.0 && finite(k)) y[0] = std::log(k);
  const double peak = test == TestKind::kBend ? lab::bending_strength(cf.f_max, span, diameter) : cf.f_max;
  if (peak > 0.0) y[1] = std::log(peak);
  if (cf.displacement_at_peak > 0.0) y[2] = std::log(cf.displacement_at_peak);
  if (const double w = post_peak_energy(cf, kPostPeakWindow); w > 0.0) y[3] = std::log(w);
  if (cf.f_max > 0.0) y[4] = cf.secondary_peak / cf.f_max;
  return y;
}

MeasuredSample measure(const Sample& s, const FeatureOptions& opt) {
  MeasuredSample m;
  m.y = nan_values();
  if (s.curve) {
    m.features = extract_features(*s.curve, opt);
    m.y = curve_feature_values(*m.features, s.test, s.span, s.diameter);
    m.toe = m.features->toe_shift;
    // A scalar result given beside the curve is the bench's own figure: it sets the peak.
    if (s.test == TestKind::kBend && s.sigma_c) m.y[1] = std::log(*s.sigma_c);
    else if (s.f_max) m.y[1] = std::log(s.test == TestKind::kBend ? lab::bending_strength(*s.f_max, s.span, s.diameter) : *s.f_max);
    return m;
  }
  if (s.test == TestKind::kBend) {
    if (s.sigma_c) m.y[1] = std::log(*s.sigma_c);
    else if (s.f_max) m.y[1] = std::log(lab::bending_strength(*s.f_max, s.span, s.diameter));
  } else if (s.f_max) {
    m.y[1] = std::log(*s.f_max);
  }
  return m;
}

FeatureValues Surrogate::delta(const KnobLevels& u) const {
  FeatureValues d{};
  for (int k = 0; k < kKnobCount; ++k) {
    if (u[k] == 0.0) continue;
    const auto& levels = knob_info(static_cast<Knob>(k)).levels;
    for (int f = 0; f < kFeatureCount; ++f) d[f] += knob_response(response[k][f], levels, u[k]);
  }
  return d;
}

nlohmann::json Surrogate::to_json() const {
  nlohmann::json j;
  j["test"] = to_string(test);
  j["packings"] = packings;
  j["base_packings"] = base_packings;
  j["engine_runs"] = engine_runs;
  j["engine_wall_s"] = engine_wall_s;
  j["particle_steps"] = particle_steps;
  for (int f = 0; f < kFeatureCount; ++f) {
    j["base"][kFeatures[f].name] = finite(base[f]) ? nlohmann::json(base[f]) : nlohmann::json();
    j["packing_sd"][kFeatures[f].name] = finite(packing_sd[f]) ? nlohmann::json(packing_sd[f]) : nlohmann::json();
  }
  for (int k = 0; k < kKnobCount; ++k) {
    const KnobInfo& ki = knob_info(static_cast<Knob>(k));
    nlohmann::json kj;
    kj["levels"] = ki.levels;
    kj["meaning"] = ki.meaning;
    for (int f = 0; f < kFeatureCount; ++f) {
      kj["b1"][kFeatures[f].name] = response[k][f][0];
      kj["b2"][kFeatures[f].name] = response[k][f][1];
      kj["resolved"][kFeatures[f].name] = static_cast<bool>(resolved[k][f]);
      nlohmann::json means = nlohmann::json::array();
      for (double v : level_mean[k][f]) means.push_back(finite(v) ? nlohmann::json(v) : nlohmann::json());
      kj["level_mean"][kFeatures[f].name] = means;
    }
    j["knobs"][ki.name] = kj;
  }
  return j;
}

Surrogate build_surrogate(SimRunner& runner, TestKind test, const SurrogatePlan& plan,
                          const std::function<void(const std::string&)>& progress) {
  Surrogate sg;
  sg.test = test;
  const SimProtocol& proto = runner.protocol();
  dem::StalkSpec base = test == TestKind::kBend ? proto.bend.stalk : proto.shear.stalk;
  if (plan.diameter > 0.0) base.diameter = plan.diameter;
  const double span = plan.span > 0.0 ? plan.span : proto.bend.rig.span;
  if (plan.length > 0.0) base.length = plan.length;
  if (test == TestKind::kBend) base.length = std::max(base.length, span + 4e-3);
  std::vector<Knob> knobs = plan.knobs;
  if (knobs.empty())
    for (int k = 0; k < kKnobCount; ++k) knobs.push_back(static_cast<Knob>(k));
  // Requests: per packing, the base and every knob level; further base runs for the packing scatter.
  struct Slot {
    int packing, knob, level;  // knob -1: base
  };
  const int base_packings = std::max(plan.packings, plan.base_packings > 0 ? plan.base_packings : 2 * plan.packings);
  std::vector<SimRequest> req;
  std::vector<Slot> slots;
  for (int p = 0; p < base_packings; ++p) {
    const std::uint64_t seed = plan.first_seed + static_cast<std::uint64_t>(p);
    SimRequest r;
    r.test = test;
    r.stalk = base;
    r.stalk.seed = seed;
    r.span = span;
    r.label = "base, packing " + std::to_string(seed);
    req.push_back(r);
    slots.push_back({p, -1, 0});
    if (p >= plan.packings) continue;
    for (Knob k : knobs) {
      const KnobInfo& ki = knob_info(k);
      for (int l = 0; l < 4; ++l) {
        SimRequest q = r;
        KnobLevels u{};
        u[static_cast<int>(k)] = ki.levels[l];
        apply_knobs(u, q.stalk);
        std::ostringstream label;
        label << ki.name << " u=" << ki.levels[l] << ", packing " << seed;
        q.label = label.str();
        req.push_back(q);
        slots.push_back({p, static_cast<int>(k), l});
      }
    }
  }
  const std::vector<SimResult> res = runner.run(req, [&](int done, int total, int cached, const SimResult& last, const SimRequest& q) {
    if (!progress) return;
    std::ostringstream os;
    os << "surrogate runs " << done << "/" << total << " (" << cached << " from the cache): " << q.label << ", "
       << (last.ok ? "ok" : last.status) << ", " << std::lround(last.wall_s) << " s";
    progress(os.str());
  });
  // Features of each run.
  std::vector<FeatureValues> y(res.size(), nan_values());
  for (std::size_t i = 0; i < res.size(); ++i) {
    if (!res[i].ok) continue;
    try {
      const CurveFeatures cf = extract_features(res[i].curve);
      y[i] = curve_feature_values(cf, test, span, req[i].stalk.diameter);
    } catch (const DataError&) {
    }
    if (!res[i].cached) ++sg.engine_runs;
    sg.engine_wall_s += res[i].wall_s;
    sg.particle_steps += res[i].particle_steps;
  }
  // Base and packing scatter.
  std::vector<int> base_index(base_packings, -1);
  for (std::size_t i = 0; i < slots.size(); ++i)
    if (slots[i].knob < 0) base_index[slots[i].packing] = static_cast<int>(i);
  for (int f = 0; f < kFeatureCount; ++f) {
    double sum = 0.0, sum2 = 0.0;
    int n = 0;
    for (int p = 0; p < base_packings; ++p)
      if (const double v = y[base_index[p]][f]; finite(v)) sum += v, sum2 += v * v, ++n;
    sg.base[f] = n > 0 ? sum / n : kNaN;
    sg.packing_sd[f] = n > 1 ? std::sqrt(std::max(0.0, (sum2 - sum * sum / n) / (n - 1))) : kNaN;
  }
  for (int p = 0; p < base_packings; ++p)
    if (res[base_index[p]].ok) sg.base_curves.push_back(res[base_index[p]].curve);
  sg.packings = plan.packings;
  sg.base_packings = base_packings;
  // Knob responses: mean paired differences per level, then least squares b1 u + b2 u^2.
  for (int k = 0; k < kKnobCount; ++k)
    for (int f = 0; f < kFeatureCount; ++f) sg.level_mean[k][f].fill(kNaN);
  for (Knob kk : knobs) {
    const int k = static_cast<int>(kk);
    const auto& levels = knob_info(kk).levels;
    for (int f = 0; f < kFeatureCount; ++f) {
      for (int l = 0; l < 4; ++l) {
        double sum = 0.0, sum2 = 0.0;
        int n = 0;
        for (std::size_t i = 0; i < slots.size(); ++i) {
          if (slots[i].knob != k || slots[i].level != l) continue;
          const double a = y[i][f], b = y[base_index[slots[i].packing]][f];
          if (finite(a) && finite(b)) sum += a - b, sum2 += (a - b) * (a - b), ++n;
        }
        sg.level_mean[k][f][l] = n > 0 ? sum / n : kNaN;
        // Standard error of the mean paired difference; with one packing, the base packing scatter times sqrt(2).
        const double var = n > 1 ? std::max(0.0, (sum2 - sum * sum / n) / (n - 1)) : 2.0 * sg.packing_sd[f] * sg.packing_sd[f];
        sg.level_se[k][f][l] = n > 0 ? std::sqrt(var / n) : kNaN;
      }
      // Weighted least squares of b1 u + b2 u^2 (weights 1 / se^2, floored at 1e-4 of the feature), and its Wald test.
      Eigen::Matrix2d A = Eigen::Matrix2d::Zero();
      Eigen::Vector2d t = Eigen::Vector2d::Zero();
      int m = 0;
      for (int l = 0; l < 4; ++l) {
        const double dl = sg.level_mean[k][f][l], u = levels[l], se = sg.level_se[k][f][l];
        if (!finite(dl) || !finite(se)) continue;
        const double w = 1.0 / std::max(se * se, 1e-8);
        const Eigen::Vector2d x(u, u * u);
        A += w * x * x.transpose();
        t += w * x * dl;
        ++m;
      }
      sg.response[k][f] = {0.0, 0.0};
      sg.resolved[k][f] = false;
      if (m >= 2 && std::abs(A.determinant()) > 1e-300) {
        const Eigen::Vector2d b = A.ldlt().solve(t);
        const double wald = b.dot(A * b);  // b' Cov^-1 b, Cov = A^-1
        if (wald > 9.21) {
          sg.response[k][f] = {b[0], b[1]};
          sg.resolved[k][f] = true;
        }
      }
    }
  }
  return sg;
}

// ---------------------------------------------------------------------------------------------------------------
// The residual model.
namespace {

struct Problem {
  const Surrogate* sg = nullptr;
  std::vector<FeatureValues> r;         // residuals of the fitted samples
  std::vector<SampleContext> ctx;
  FeatureValues floor{};                // per feature: SD floor of the profile likelihood
  std::array<double, 2> fixed_delta{};  // used when !fit_delta
  bool fit_delta = true;
  double delta_sd = std::numeric_limits<double>::infinity();  // prior SD of delta (DiagnosisOptions::calibration_sd)
};

// Predictions for a sample: base knobs delta plus the effects' knob levels.
FeatureValues predict(const Surrogate& sg, const std::vector<const Effect*>& effects,
                      const std::vector<std::vector<double>>& theta, const std::array<double, 2>& delta,
                      const SampleContext& c) {
  KnobLevels u{};
  for (std::size_t e = 0; e < effects.size(); ++e) {
    const KnobLevels ue = effects[e]->knobs(theta[e], c);
    for (int k = 0; k < kKnobCount; ++k) u[k] += ue[k];
  }
  u[static_cast<int>(Knob::kStiffness)] += delta[0];
  u[static_cast<int>(Knob::kStrength)] += delta[1];
  return sg.delta(u);
}

// Profile log-likelihood (Gaussian per feature, SD profiled out): -sum_f n_f/2 ln(RSS_f / n_f + floor_f^2).
double log_likelihood(const Problem& p, const std::vector<const Effect*>& effects,
                      const std::vector<std::vector<double>>& theta, const std::array<double, 2>& delta,
                      const std::vector<int>& rows) {
  FeatureValues rss{};
  std::array<int, kFeatureCount> n{};
  for (int i : rows) {
    const FeatureValues pr = predict(*p.sg, effects, theta, delta, p.ctx[i]);
    for (int f = 0; f < kFeatureCount; ++f) {
      const double r = p.r[i][f];
      if (!finite(r) || !finite(pr[f])) continue;
      rss[f] += (r - pr[f]) * (r - pr[f]);
      ++n[f];
    }
  }
  double ll = 0.0;
  for (int f = 0; f < kFeatureCount; ++f)
    if (n[f] > 0) ll -= 0.5 * n[f] * std::log(rss[f] / n[f] + p.floor[f] * p.floor[f]);
  if (p.fit_delta && std::isfinite(p.delta_sd))
    ll -= 0.5 * (delta[0] * delta[0] + delta[1] * delta[1]) / (p.delta_sd * p.delta_sd);
  return ll;
}

struct Fit {
  std::array<double, 2> delta{};
  std::vector<std::vector<double>> theta;
  double ll = 0.0;
  int observations = 0;
};

Fit fit(const Problem& p, const std::vector<const Effect*>& effects, const std::vector<int>& rows) {
  std::vector<double> lo, hi;
  if (p.fit_delta) lo.insert(lo.end(), {-1.5, -1.5}), hi.insert(hi.end(), {1.5, 1.5});
  for (const Effect* e : effects)
    for (const EffectParam& q : e->params) lo.push_back(q.lo), hi.push_back(q.hi);
  const auto unpack = [&](const std::vector<double>& x, std::array<double, 2>& delta,
                          std::vector<std::vector<double>>& theta) {
    std::size_t j = 0;
    delta = p.fixed_delta;
    if (p.fit_delta) delta = {x[0], x[1]}, j = 2;
    theta.assign(effects.size(), {});
    for (std::size_t e = 0; e < effects.size(); ++e)
      for (std::size_t q = 0; q < effects[e]->params.size(); ++q) theta[e].push_back(x[j++]);
  };
  Fit best;
  best.ll = -std::numeric_limits<double>::infinity();
  if (lo.empty()) {
    best.delta = p.fixed_delta;
    best.theta.assign(effects.size(), {});
    best.ll = log_likelihood(p, effects, best.theta, best.delta, rows);
  } else {
    const auto objective = [&](const std::vector<double>& x) {
      std::array<double, 2> d;
      std::vector<std::vector<double>> th;
      unpack(x, d, th);
      const double ll = log_likelihood(p, effects, th, d, rows);
      return finite(ll) ? -ll : 1e300;
    };
    // Starts: the neutral point (0 clamped into the bounds), and each effect parameter at its reference value
    // and its negative (where the bounds allow).
    std::vector<std::vector<double>> starts;
    std::vector<double> x0(lo.size());
    for (std::size_t i = 0; i < lo.size(); ++i) x0[i] = std::clamp(0.0, lo[i], hi[i]);
    starts.push_back(x0);
    std::size_t j = p.fit_delta ? 2 : 0;
    for (const Effect* e : effects)
      for (const EffectParam& q : e->params) {
        for (double s : {1.0, -1.0}) {
          std::vector<double> x = x0;
          x[j] = std::clamp(s * q.reference, lo[j], hi[j]);
          if (x != x0) starts.push_back(x);
        }
        ++j;
      }
    lab::MinimizeOptions mo;
    mo.max_evaluations = 600;
    mo.x_tolerance = 1e-7;
    mo.record_history = false;
    for (const auto& s : starts) {
      // Starts on a bound are nudged inside (BOBYQA needs x0 strictly within the box).
      std::vector<double> xs = s;
      for (std::size_t i = 0; i < xs.size(); ++i) xs[i] = std::clamp(xs[i], lo[i] + 1e-9 * (hi[i] - lo[i]), hi[i] - 1e-9 * (hi[i] - lo[i]));
      const lab::MinimizeResult m = lab::minimize_bounded(objective, lo, hi, xs, mo);
      if (-m.f > best.ll) {
        best.ll = -m.f;
        unpack(m.x, best.delta, best.theta);
      }
    }
  }
  for (int i : rows)
    for (int f = 0; f < kFeatureCount; ++f)
      if (finite(p.r[i][f])) ++best.observations;
  return best;
}

// Squared standardised gap of one sample against a prediction.
double sample_gap(const FeatureValues& r, const FeatureValues& pred, const FeatureValues& s) {
  double g = 0.0;
  for (int f = 0; f < kFeatureCount; ++f)
    if (finite(r[f]) && finite(pred[f]) && s[f] > 0.0) g += (r[f] - pred[f]) * (r[f] - pred[f]) / (s[f] * s[f]);
  return g;
}

Interval ratio_interval(const std::vector<double>& after, const std::vector<double>& before, const DiagnosisOptions& opt) {
  const std::size_t n = after.size();
  const auto stat = [&](const std::vector<std::size_t>& idx) {
    double a = 0.0, b = 0.0;
    for (std::size_t i : idx) a += after[i], b += before[i];
    return b > 0.0 ? 1.0 - a / b : 0.0;
  };
  return bootstrap(n, stat, opt.bootstrap, opt.seed + 17);
}

// Held-out gaps: for each fold (a list of rows held out), fit the base knobs and `effects` on the rest and take
// the squared standardised gap of each held-out sample (no effects: the base recalibration alone).
std::vector<double> held_out_gaps(const Problem& p, const std::vector<const Effect*>& effects,
                                  const std::vector<std::vector<int>>& folds, const std::vector<int>& rows,
                                  const FeatureValues& s) {
  std::vector<double> gaps;
  for (const auto& fold : folds) {
    std::vector<int> train;
    for (int i : rows)
      if (std::find(fold.begin(), fold.end(), i) == fold.end()) train.push_back(i);
    const Fit f = fit(p, effects, train);
    for (int i : fold) gaps.push_back(sample_gap(p.r[i], predict(*p.sg, effects, f.theta, f.delta, p.ctx[i]), s));
  }
  return gaps;
}

}  // namespace

Diagnosis diagnose(const Dataset& data, const std::vector<int>& samples, const Surrogate& sg, const DiagnosisOptions& opt) {
  std::vector<int> kept;
  std::vector<MeasuredSample> measured;
  for (int i : samples) {
    const Sample& s = data.samples.at(i);
    if (s.test != sg.test) continue;
    kept.push_back(i);
    measured.push_back(measure(s, opt.features));
  }
  return diagnose_measured(data, kept, measured, sg, opt);
}

Diagnosis diagnose_measured(const Dataset& data, const std::vector<int>& samples_in,
                            const std::vector<MeasuredSample>& measured_in, const Surrogate& sg,
                            const DiagnosisOptions& opt) {
  Diagnosis d;
  d.test = sg.test;
  // Measured features and residuals against the base model as given.
  Dataset sub;
  sub.manifest = data.manifest;
  sub.numeric_covariates = data.numeric_covariates;
  sub.group_covariates = data.group_covariates;
  std::vector<MeasuredSample> measured;
  std::vector<int> calib;  // indices into sub of the calibration samples
  for (std::size_t k = 0; k < samples_in.size(); ++k) {
    const int i = samples_in[k];
    const Sample& s = data.samples.at(i);
    if (s.test != sg.test) continue;
    MeasuredSample m = measured_in.at(k);
    if (std::find(opt.calibrate_on.begin(), opt.calibrate_on.end(), i) != opt.calibrate_on.end())
      calib.push_back(static_cast<int>(sub.samples.size()));
    sub.samples.push_back(s);
    measured.push_back(std::move(m));
  }
  for (const Sample& s : sub.samples)
    for (const std::string& k : s.filled) d.notes.push_back("sample " + s.id + ": " + k + " not given, the protocol default used");
  const std::vector<SampleContext> ctx_all = sample_contexts(sub);
  std::vector<int> rows;  // the diagnosed samples (not the calibration ones)
  for (int i = 0; i < static_cast<int>(sub.samples.size()); ++i)
    if (std::find(calib.begin(), calib.end(), i) == calib.end()) rows.push_back(i);
  d.samples = static_cast<int>(rows.size());
  Problem p;
  p.sg = &sg;
  p.ctx = ctx_all;
  p.delta_sd = opt.calibration_sd;
  for (const MeasuredSample& m : measured) {
    FeatureValues r;
    for (int f = 0; f < kFeatureCount; ++f) r[f] = m.y[f] - sg.base[f];
    p.r.push_back(r);
  }
  // Noise per feature: packing scatter of the model and, for the slope, the fit's own error.
  for (int f = 0; f < kFeatureCount; ++f) {
    double meas = 0.0;
    int n = 0;
    if (f == 0)
      for (const MeasuredSample& m : measured)
        if (m.features && m.features->stiffness > 0.0) {
          const double rel = m.features->stiffness_se / m.features->stiffness;
          meas += rel * rel, ++n;
        }
    const double ps = finite(sg.packing_sd[f]) ? sg.packing_sd[f] : 0.0;
    d.noise_sd[f] = std::max(std::sqrt(ps * ps + (n > 0 ? meas / n : 0.0)), kFeatures[f].logarithmic ? 0.005 : 0.005);
    p.floor[f] = 0.1 * d.noise_sd[f];
  }
  for (int i : rows) {
    d.sample_ids.push_back(sub.samples[i].id);
    d.residual.push_back(p.r[i]);
    d.contexts.push_back(ctx_all[i]);
  }
  if (rows.size() < 3) {
    d.verdict = "unexplained";
    d.verdict_text = "fewer than 3 samples of this test: no diagnosis";
    return d;
  }
  // The base recalibration: on the calibration samples when given (then fixed), else refitted with every candidate.
  if (!calib.empty()) {
    const Fit fc = fit(p, {}, calib);
    p.fixed_delta = fc.delta;
    p.fit_delta = false;
  }
  const Fit base_fit = fit(p, {}, rows);
  d.recalibration = base_fit.delta;
  // The same problem with the recalibration free: a candidate is named only if it beats that too, so that a gap a
  // recalibration removes (a calibration off for these samples) is never put down to an unmodelled effect.
  Problem p_free = p;
  p_free.delta_sd = std::numeric_limits<double>::infinity();
  const bool prior_on = p.fit_delta && std::isfinite(p.delta_sd);
  const Fit base_free = prior_on ? fit(p_free, {}, rows) : base_fit;

  // ---- where along the curve ----
  const int K = std::max(2, sg.packings);
  const int F = kFeatureCount;
  double best_excess = 0.0;
  for (int f = 0; f < F; ++f) {
    PhaseGap g;
    g.feature = kFeatures[f].name;
    g.phase = to_string(kFeatures[f].phase);
    std::vector<double> r0, r1;
    double sq = 0.0;
    for (int i : rows) {
      if (!finite(p.r[i][f])) continue;
      r0.push_back(p.r[i][f]);
      r1.push_back(p.r[i][f] - predict(sg, {}, {}, base_fit.delta, p.ctx[i])[f]);
      sq += (p.r[i][f] / d.noise_sd[f]) * (p.r[i][f] / d.noise_sd[f]);
    }
    g.n = static_cast<int>(r0.size());
    if (g.n >= 2) {
      g.mean = bootstrap_mean(r0, opt.bootstrap, opt.seed + 1 + f);
      g.mean_recalibrated = bootstrap_mean(r1, opt.bootstrap, opt.seed + 11 + f);
      const double ms = sq / g.n;
      g.excess = ms - 1.0;
      boost::math::fisher_f_distribution<double> fd(g.n, K - 1);
      g.p_value = 1.0 - boost::math::cdf(fd, std::max(0.0, ms));
    }
    d.where.push_back(g);
  }
  double sum_excess = 0.0;
  for (const PhaseGap& g : d.where) sum_excess += std::max(0.0, g.excess);
  bool phase_significant = false;
  for (PhaseGap& g : d.where) {
    g.share = sum_excess > 0.0 ? std::max(0.0, g.excess) / sum_excess : 0.0;
    phase_significant |= g.p_value < opt.significance / F;
  }

  // ---- where across samples: recalibrated residuals against each covariate ----
  std::vector<PermutationTest> tests;
  std::vector<std::pair<std::string, std::string>> names;
  for (int f = 0; f < F; ++f) {
    std::vector<double> y;
    for (int i : rows) y.push_back(finite(p.r[i][f]) ? p.r[i][f] - predict(sg, {}, {}, base_fit.delta, p.ctx[i])[f] : kNaN);
    int present = 0;
    for (double v : y) present += finite(v) ? 1 : 0;
    if (present < 5) continue;
    std::vector<std::pair<std::string, std::vector<double>>> numeric;
    for (const std::string& c : data.numeric_covariates) {
      std::vector<double> x;
      for (int i : rows) {
        const auto it = sub.samples[i].numeric.find(c);
        x.push_back(it == sub.samples[i].numeric.end() ? kNaN : it->second);
      }
      numeric.emplace_back(c, x);
    }
    {
      std::vector<double> dia, spd;
      bool dia_given = false, spd_given = false;
      for (int i : rows) {
        const Sample& s = sub.samples[i];
        const bool df = std::find(s.filled.begin(), s.filled.end(), "diameter_mm") != s.filled.end();
        const bool sf = std::find(s.filled.begin(), s.filled.end(), "speed_mm_per_s") != s.filled.end();
        dia.push_back(df ? kNaN : s.diameter * 1e3), spd.push_back(sf ? kNaN : s.speed * 1e3);
        dia_given |= !df, spd_given |= !sf;
      }
      if (dia_given) numeric.emplace_back("diameter_mm", dia);
      if (spd_given) numeric.emplace_back("speed_mm_per_s", spd);
    }
    for (auto& [c, x] : numeric) {
      double lo = 1e300, hi = -1e300;
      for (double v : x)
        if (finite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
      if (!(hi > lo)) continue;
      PermutationTest t = permutation_spearman(x, y, opt.permutations, opt.seed + 101 + tests.size());
      t.covariate = c;
      tests.push_back(t);
      names.emplace_back(c, kFeatures[f].name);
    }
    for (const std::string& c : data.group_covariates) {
      std::vector<std::string> gl;
      std::set<std::string> distinct;
      for (int i : rows) {
        const auto it = sub.samples[i].labels.find(c);
        gl.push_back(it == sub.samples[i].labels.end() ? std::string() : it->second);
        if (!gl.back().empty()) distinct.insert(gl.back());
      }
      if (distinct.size() < 2) continue;
      PermutationTest t = permutation_groups(gl, y, opt.permutations, opt.seed + 101 + tests.size());
      t.covariate = c;
      tests.push_back(t);
      names.emplace_back(c, kFeatures[f].name);
    }
  }
  {
    std::vector<double> pv;
    for (const auto& t : tests) pv.push_back(t.p_value);
    const std::vector<double> adj = holm_adjust(pv);
    for (std::size_t t = 0; t < tests.size(); ++t) {
      tests[t].p_adjusted = adj[t];
      d.trends.push_back({names[t].first, names[t].second, tests[t]});
    }
  }

  // ---- which effect ----
  std::vector<Effect> effects;
  if (opt.effects.empty()) {
    effects = candidate_effects(sub, opt.include_decoy);
  } else {
    for (const std::string& id : opt.effects) effects.push_back(effect_by_id(id));
  }
  // Folds: leave one out; leave one group out over the group column.
  std::vector<std::vector<int>> loo, logo;
  for (int i : rows) loo.push_back({i});
  {
    std::string gc = opt.group_column;
    if (gc.empty() && !data.group_covariates.empty()) gc = data.group_covariates.front();
    if (!gc.empty()) {
      std::map<std::string, std::vector<int>> groups;
      for (int i : rows) {
        const auto it = sub.samples[i].labels.find(gc);
        if (it != sub.samples[i].labels.end() && !it->second.empty()) groups[it->second].push_back(i);
      }
      if (groups.size() >= 3)
        for (auto& [g, v] : groups) logo.push_back(v);
    }
  }
  // Base knobs' signatures (columns over samples x features, standardised).
  const auto signature = [&](const std::function<FeatureValues(const SampleContext&)>& pred) {
    Eigen::VectorXd c = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(rows.size()) * F);
    Eigen::Index j = 0;
    for (int i : rows) {
      const FeatureValues v = pred(p.ctx[i]);
      for (int f = 0; f < F; ++f, ++j)
        if (finite(p.r[i][f]) && finite(v[f])) c[j] = v[f] / d.noise_sd[f];
    }
    return c;
  };
  // What the base calibration can absorb: the nearest signature the base knobs alone produce at any levels (a
  // two-parameter family, searched directly: its linear span would overstate it), as a share of the candidate's.
  const auto outside_base = [&](const Eigen::VectorXd& c) {
    const double norm = c.norm();
    if (!(norm > 1e-12)) return 0.0;
    const auto objective = [&](const std::vector<double>& x) {
      const Eigen::VectorXd b = signature([&](const SampleContext& sc) { return predict(sg, {}, {}, {x[0], x[1]}, sc); });
      return (c - b).squaredNorm();
    };
    lab::MinimizeOptions mo;
    mo.max_evaluations = 400;
    mo.record_history = false;
    double best = c.squaredNorm();
    for (const std::vector<double>& x0 : {std::vector<double>{0.0, 0.0}, {0.3, 0.3}, {-0.3, -0.3}, {0.3, -0.3}, {-0.3, 0.3}})
      best = std::min(best, lab::minimize_bounded(objective, {-1.5, -1.5}, {1.5, 1.5}, x0, mo).f);
    return std::sqrt(best) / norm;
  };
  // The base recalibration's held-out gaps: the "before" of every candidate's shrink, computed once.
  const std::vector<double> loo_before = held_out_gaps(p, {}, loo, rows, d.noise_sd);
  const std::vector<double> logo_before = logo.empty() ? std::vector<double>{} : held_out_gaps(p, {}, logo, rows, d.noise_sd);
  const double n_obs = std::max(1, base_fit.observations);
  for (const Effect& e : effects) {
    CandidateResult cr;
    cr.effect = e.id;
    cr.title = e.title;
    cr.decoy = e.decoy;
    const std::vector<const Effect*> one{&e};
    const Fit f1 = fit(p, one, rows);
    cr.theta = f1.theta[0];
    for (std::size_t q = 0; q < e.params.size(); ++q) cr.params.emplace_back(e.params[q].name, cr.theta[q]);
    cr.log_likelihood_gain = f1.ll - base_fit.ll;
    cr.evidence = cr.log_likelihood_gain - 0.5 * static_cast<double>(e.params.size()) * std::log(n_obs);
    cr.evidence_beyond_recalibration =
        prior_on ? fit(p_free, one, rows).ll - base_free.ll - 0.5 * static_cast<double>(e.params.size()) * std::log(n_obs)
                 : cr.evidence;
    // Identifiability: each parameter's secant signature from the neutral point.
    double share = 0.0;
    bool any_signature = false;
    const std::size_t nparam = e.params.size();
    for (std::size_t q = 0; q < std::max<std::size_t>(nparam, 1); ++q) {
      std::vector<double> th(nparam, 0.0);
      double step = 1.0;
      if (nparam > 0) {
        step = std::abs(cr.theta[q]) > 0.1 * e.params[q].reference ? cr.theta[q] : e.params[q].reference;
        th[q] = step;
      }
      const Eigen::VectorXd c = signature([&](const SampleContext& sc) {
        return predict(sg, one, {th}, {0.0, 0.0}, sc);
      });
      if (c.norm() > 1e-9) any_signature = true;
      share = std::max(share, outside_base(c));
    }
    cr.identifiable_share = share;
    cr.identifiable = any_signature && share >= opt.identifiability_threshold;
    if (!any_signature)
      cr.identifiability_note = "no signature in these data (e.g. no spread of the covariate, speed or diameter it acts through)";
    else if (!cr.identifiable)
      cr.identifiability_note = "the base calibration absorbs it: only " + std::to_string(std::lround(100 * share)) +
                                " % of its signature lies outside the bond stiffness and strength knobs";
    cr.shrink_loo = ratio_interval(held_out_gaps(p, one, loo, rows, d.noise_sd), loo_before, opt);
    if (!logo.empty()) cr.shrink_logo = ratio_interval(held_out_gaps(p, one, logo, rows, d.noise_sd), logo_before, opt);
    d.ranking.push_back(cr);
  }
  std::stable_sort(d.ranking.begin(), d.ranking.end(), [](const CandidateResult& a, const CandidateResult& b) {
    if (a.identifiable != b.identifiable) return a.identifiable;
    return a.evidence > b.evidence;
  });
  for (CandidateResult& cr : d.ranking)
    if (cr.identifiable && cr.evidence > opt.evidence_threshold && cr.evidence_beyond_recalibration > 0.0 &&
        cr.shrink_loo.estimate > 0.0) {
      cr.named = true;
      d.winner = cr.effect;
      break;
    }
  // Gap before and after the winner, held out.
  {
    const Effect* w = nullptr;
    for (const Effect& e : effects)
      if (e.id == d.winner) w = &e;
    d.gap_before = bootstrap_mean(loo_before, opt.bootstrap, opt.seed + 31);
    d.gap_after = bootstrap_mean(w ? held_out_gaps(p, {w}, loo, rows, d.noise_sd) : loo_before, opt.bootstrap, opt.seed + 32);
  }
  // The best pair among the three leading identifiable candidates with positive evidence.
  {
    std::vector<const Effect*> lead;
    for (const CandidateResult& cr : d.ranking)
      if (cr.identifiable && cr.evidence > 0.0 && lead.size() < 3)
        for (const Effect& e : effects)
          if (e.id == cr.effect) lead.push_back(&e);
    for (std::size_t a = 0; a < lead.size(); ++a)
      for (std::size_t b = a + 1; b < lead.size(); ++b) {
        const std::vector<const Effect*> two{lead[a], lead[b]};
        const Fit f2 = fit(p, two, rows);
        CandidateResult cr;
        cr.effect = lead[a]->id + "+" + lead[b]->id;
        cr.title = lead[a]->title + " and " + lead[b]->title;
        cr.identifiable = true;
        cr.log_likelihood_gain = f2.ll - base_fit.ll;
        cr.evidence = cr.log_likelihood_gain -
                      0.5 * static_cast<double>(lead[a]->params.size() + lead[b]->params.size()) * std::log(n_obs);
        for (std::size_t e = 0; e < 2; ++e)
          for (std::size_t q = 0; q < two[e]->params.size(); ++q)
            cr.params.emplace_back(two[e]->id + "." + two[e]->params[q].name, f2.theta[e][q]);
        cr.shrink_loo = ratio_interval(held_out_gaps(p, two, loo, rows, d.noise_sd), loo_before, opt);
        if (!d.best_pair || cr.evidence > d.best_pair->evidence) d.best_pair = cr;
      }
  }
  // Verdict. The gap is located (the phase of the largest excess) once anything departs: a phase beyond the noise
  // (F test, Bonferroni over the features), a covariate trend (Holm), or a named effect.
  bool significant = phase_significant;
  for (const CovariateTrend& t : d.trends) significant |= t.test.p_adjusted < opt.significance;
  if (significant || !d.winner.empty())
    for (const PhaseGap& g : d.where)
      if (g.excess > best_excess) best_excess = g.excess, d.located_phase = g.phase;
  std::ostringstream vt;
  if (!d.winner.empty()) {
    const CandidateResult& w = *std::find_if(d.ranking.begin(), d.ranking.end(), [](const CandidateResult& c) { return c.named; });
    d.verdict = "explained";
    vt.precision(2);
    vt << std::fixed << w.title << " explains the gap: evidence " << w.evidence << " (log Bayes factor, BIC), held-out gap "
       << d.gap_before.estimate << " -> " << d.gap_after.estimate << " (shrink " << w.shrink_loo.estimate << ", 95 % CI "
       << w.shrink_loo.lo << " to " << w.shrink_loo.hi << ")";
  } else if (significant) {
    d.verdict = "unexplained";
    vt << "the model departs from the data";
    if (!d.located_phase.empty()) vt << " (mostly in the " << d.located_phase << " phase)";
    vt << ", and no candidate explains it";
  } else {
    d.verdict = "within-noise";
    vt << "the gap is within the noise: no phase departs beyond the packing scatter and measurement noise, no "
          "covariate trend survives the correction for the tests tried";
  }
  d.verdict_text = vt.str();
  return d;
}

Interval oracle_shrink(const Diagnosis& d, const std::vector<FeatureValues>& known, const Surrogate& sg,
                       const DiagnosisOptions& opt) {
  Problem p0, p1;
  p0.sg = p1.sg = &sg;
  p0.delta_sd = p1.delta_sd = opt.calibration_sd;
  p0.ctx = p1.ctx = d.contexts;
  for (std::size_t i = 0; i < d.residual.size(); ++i) {
    p0.r.push_back(d.residual[i]);
    FeatureValues r1;
    for (int f = 0; f < kFeatureCount; ++f) r1[f] = d.residual[i][f] - (finite(known[i][f]) ? known[i][f] : 0.0);
    p1.r.push_back(r1);
  }
  for (int f = 0; f < kFeatureCount; ++f) p0.floor[f] = p1.floor[f] = 0.1 * d.noise_sd[f];
  std::vector<int> rows(d.residual.size());
  std::iota(rows.begin(), rows.end(), 0);
  std::vector<std::vector<int>> loo;
  for (int i : rows) loo.push_back({i});
  const std::vector<double> before = held_out_gaps(p0, {}, loo, rows, d.noise_sd);
  const std::vector<double> after = held_out_gaps(p1, {}, loo, rows, d.noise_sd);
  return ratio_interval(after, before, opt);
}

namespace {
nlohmann::json interval_json(const Interval& i) { return {{"estimate", i.estimate}, {"lo", i.lo}, {"hi", i.hi}, {"level", i.level}}; }
nlohmann::json number_or_null(double v) { return finite(v) ? nlohmann::json(v) : nlohmann::json(); }
nlohmann::json candidate_json(const CandidateResult& c) {
  nlohmann::json j;
  j["effect"] = c.effect;
  j["title"] = c.title;
  j["decoy"] = c.decoy;
  j["identifiable"] = c.identifiable;
  j["identifiable_share"] = c.identifiable_share;
  if (!c.identifiability_note.empty()) j["identifiability_note"] = c.identifiability_note;
  j["params"] = nlohmann::json::object();
  for (const auto& [k, v] : c.params) j["params"][k] = v;
  j["log_likelihood_gain"] = c.log_likelihood_gain;
  j["evidence"] = c.evidence;
  j["evidence_beyond_recalibration"] = c.evidence_beyond_recalibration;
  j["shrink_loo"] = interval_json(c.shrink_loo);
  if (c.shrink_logo) j["shrink_logo"] = interval_json(*c.shrink_logo);
  j["named"] = c.named;
  return j;
}
}  // namespace

nlohmann::json Diagnosis::to_json() const {
  nlohmann::json j;
  j["test"] = to_string(test);
  j["samples"] = samples;
  nlohmann::json where_j;
  where_j["located_phase"] = located_phase;
  for (const PhaseGap& g : where) {
    nlohmann::json p;
    p["feature"] = g.feature;
    p["phase"] = g.phase;
    p["n"] = g.n;
    p["mean_residual"] = interval_json(g.mean);
    p["mean_residual_recalibrated"] = interval_json(g.mean_recalibrated);
    p["excess"] = g.excess;
    p["share"] = g.share;
    p["p_value"] = g.p_value;
    where_j["phases"].push_back(p);
  }
  for (const CovariateTrend& t : trends)
    where_j["covariates"].push_back({{"covariate", t.covariate}, {"feature", t.feature}, {"statistic", t.test.statistic},
                                     {"p_value", t.test.p_value}, {"p_adjusted", t.test.p_adjusted}, {"n", t.test.n}});
  j["where"] = where_j;
  for (const CandidateResult& c : ranking) j["ranking"].push_back(candidate_json(c));
  if (best_pair) j["best_pair"] = candidate_json(*best_pair);
  j["shrink"] = {{"effect", winner}, {"before", interval_json(gap_before)}, {"after", interval_json(gap_after)}};
  for (const CandidateResult& c : ranking)
    if (c.named) j["shrink"]["ci"] = interval_json(c.shrink_loo);
  j["verdict"] = verdict;
  j["verdict_text"] = verdict_text;
  j["recalibration"] = {{"ln_stiffness", recalibration[0]}, {"ln_strength", recalibration[1]}};
  for (int f = 0; f < kFeatureCount; ++f) j["noise_sd"][kFeatures[f].name] = noise_sd[f];
  for (std::size_t i = 0; i < residual.size(); ++i) {
    nlohmann::json r;
    r["sample"] = sample_ids[i];
    for (int f = 0; f < kFeatureCount; ++f) r[kFeatures[f].name] = number_or_null(residual[i][f]);
    j["residuals"].push_back(r);
  }
  j["notes"] = notes;
  return j;
}

}  // namespace stalklab::gap
