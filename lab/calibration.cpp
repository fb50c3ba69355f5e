#include "lab/calibration.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include <Eigen/Dense>
#include <boost/math/distributions/students_t.hpp>

#include "lab/bend_test.h"
#include "lab/shear_test.h"

namespace stalklab::lab {

const char* to_string(CalibTest t) {
  switch (t) {
    case CalibTest::kBending: return "bending";
    case CalibTest::kShear: return "shear";
    case CalibTest::kTensile: return "tensile";
    case CalibTest::kPoisson: return "poisson";
  }
  return "?";
}

const char* response_key(CalibTest t) {
  switch (t) {
    case CalibTest::kBending: return "sigma_c_Pa";
    case CalibTest::kShear: return "F_max_N";
    case CalibTest::kTensile: return "E_Pa";
    case CalibTest::kPoisson: return "nu";
  }
  return "?";
}

const char* to_string(BondField f) {
  switch (f) {
    case BondField::kNormalStiffness: return "kn";
    case BondField::kShearStiffness: return "kt";
    case BondField::kRadius: return "R_B";
    case BondField::kTensileStrength: return "sigma_max";
    case BondField::kShearStrength: return "tau_max";
  }
  return "?";
}

const char* unit_of(BondField f) {
  switch (f) {
    case BondField::kNormalStiffness:
    case BondField::kShearStiffness: return "N/m^3";
    case BondField::kRadius: return "m";
    default: return "Pa";
  }
}

double get(const dem::BondParams& b, BondField f) {
  switch (f) {
    case BondField::kNormalStiffness: return b.normal_stiffness;
    case BondField::kShearStiffness: return b.shear_stiffness;
    case BondField::kRadius: return b.radius;
    case BondField::kTensileStrength: return b.tensile_strength;
    case BondField::kShearStrength: return b.shear_strength;
  }
  return 0.0;
}

void set(dem::BondParams& b, BondField f, double v) {
  switch (f) {
    case BondField::kNormalStiffness: b.normal_stiffness = v; break;
    case BondField::kShearStiffness: b.shear_stiffness = v; break;
    case BondField::kRadius: b.radius = v; b.radius_scale = 0.0; break;
    case BondField::kTensileStrength: b.tensile_strength = v; break;
    case BondField::kShearStrength: b.shear_strength = v; break;
  }
}

void mean_sd(const std::vector<double>& v, double& mean, double& sd) {
  mean = sd = 0.0;
  if (v.empty()) return;
  for (double x : v) mean += x;
  mean /= static_cast<double>(v.size());
  if (v.size() < 2) return;
  double ss = 0.0;
  for (double x : v) ss += (x - mean) * (x - mean);
  sd = std::sqrt(ss / static_cast<double>(v.size() - 1));
}

double ci95_half_width(const std::vector<double>& values) {
  if (values.size() < 2) return std::numeric_limits<double>::quiet_NaN();
  double mean, sd;
  mean_sd(values, mean, sd);
  const double n = static_cast<double>(values.size());
  return boost::math::quantile(boost::math::students_t(n - 1.0), 0.975) * sd / std::sqrt(n);
}

double ci95_relative_of(const std::vector<double>& values, double target) { return ci95_half_width(values) / target; }

nlohmann::json bond_to_json(const dem::BondParams& b) {
  return {{"kn_N_per_m3", b.normal_stiffness}, {"kt_N_per_m3", b.shear_stiffness},
          {"sigma_max_Pa", b.tensile_strength}, {"tau_max_Pa", b.shear_strength}, {"R_B_m", b.radius}};
}

namespace {

nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

// Throws CalibrationError listing every failed run of a batch.
void require_all_ok(const std::string& what, const std::vector<RunRequest>& req, const std::vector<RunResponse>& res) {
  if (res.size() != req.size()) {
    throw CalibrationError(what + ": the executor returned " + std::to_string(res.size()) + " responses for " +
                           std::to_string(req.size()) + " runs");
  }
  std::ostringstream os;
  int failed = 0;
  for (std::size_t i = 0; i < res.size(); ++i) {
    if (res[i].ok && std::isfinite(res[i].value)) continue;
    ++failed;
    os << "  run " << i + 1 << " (" << to_string(req[i].test) << ", seed " << req[i].seed << "): "
       << (res[i].error.empty() ? "no finite response" : res[i].error) << "\n";
  }
  if (failed) {
    throw CalibrationError(what + ": " + std::to_string(failed) + " of " + std::to_string(res.size()) +
                           " runs failed; nothing is fitted or searched on the others (run again: finished runs are kept, failed ones retried):\n" +
                           os.str());
  }
}

}  // namespace

DesignStageSpec make_design_stage(std::string name, CalibTest test, std::vector<BondField> fields,
                                  std::vector<Factor> factors, int n_centre, std::uint64_t first_seed,
                                  const dem::BondParams& base, bool torque_feedback, double target) {
  if (fields.size() != factors.size()) throw std::invalid_argument("make_design_stage: one field per factor");
  if (n_centre < 1) throw std::invalid_argument("make_design_stage: n_centre " + std::to_string(n_centre) + " (valid: >= 1)");
  DesignStageSpec s;
  s.name = std::move(name);
  s.test = test;
  s.fields = std::move(fields);
  s.factors = std::move(factors);
  s.base = base;
  s.torque_feedback = torque_feedback;
  s.target = target;
  const int k = static_cast<int>(s.factors.size());
  if (k == 3) {
    s.coded = box_behnken(3, n_centre);
  } else if (k == 2) {
    const Eigen::MatrixXd ff = full_factorial({3, 3});  // holds one centre run
    s.coded = Eigen::MatrixXd::Zero(ff.rows() + n_centre - 1, 2);
    s.coded.topRows(ff.rows()) = ff;
  } else {
    throw std::invalid_argument("make_design_stage: " + std::to_string(k) + " factors (valid: 2 or 3)");
  }
  for (int i = 0; i < s.coded.rows(); ++i) s.seeds.push_back(first_seed + static_cast<std::uint64_t>(i));
  return s;
}

DesignStageResult run_design_stage(const DesignStageSpec& spec, const Executor& run) {
  const int k = static_cast<int>(spec.factors.size());
  if (static_cast<int>(spec.fields.size()) != k || spec.coded.cols() != k ||
      static_cast<std::size_t>(spec.coded.rows()) != spec.seeds.size()) {
    throw std::invalid_argument("design stage '" + spec.name + "': factors, fields, design columns and seeds disagree");
  }
  DesignStageResult r;
  r.spec = spec;
  r.natural = to_natural(spec.factors, spec.coded);
  std::vector<RunRequest> req;
  for (int i = 0; i < spec.coded.rows(); ++i) {
    RunRequest q;
    q.test = spec.test;
    q.bond = spec.base;
    for (int j = 0; j < k; ++j) set(q.bond, spec.fields[j], r.natural(i, j));
    q.seed = spec.seeds[static_cast<std::size_t>(i)];
    q.torque_feedback = spec.torque_feedback;
    req.push_back(q);
  }
  r.responses = run(req);
  require_all_ok("design stage '" + spec.name + "'", req, r.responses);

  Eigen::VectorXd y(spec.coded.rows());
  for (int i = 0; i < y.size(); ++i) y[i] = r.responses[static_cast<std::size_t>(i)].value;
  std::vector<std::string> names;
  for (const Factor& f : spec.factors) names.push_back(f.name);
  FitOptions fo;
  fo.response_name = response_key(spec.test);
  r.surface = fit_response_surface(spec.coded, y, names, spec.model, fo);
  r.optimum = minimize_relative_error(r.surface, spec.target);
  r.bond = spec.base;
  for (int j = 0; j < k; ++j) {
    r.optimum_natural.push_back(spec.factors[j].to_natural(r.optimum.x[static_cast<std::size_t>(j)]));
    set(r.bond, spec.fields[j], r.optimum_natural.back());
  }
  std::vector<double> centre;
  for (int i = 0; i < spec.coded.rows(); ++i)
    if (spec.coded.row(i).cwiseAbs().maxCoeff() == 0.0) centre.push_back(y[i]);
  double m = 0.0;
  mean_sd(centre, m, r.seed_sd);
  const Eigen::VectorXd g = r.surface.gradient(Eigen::Map<const Eigen::VectorXd>(r.optimum.x.data(), k));
  for (int j = 0; j < k; ++j) {
    const Factor& f = spec.factors[j];
    const double u = r.optimum.x[static_cast<std::size_t>(j)];
    const double dnat = u < 0.0 ? f.centre - f.low : f.high - f.centre;  // d natural / d coded (piecewise)
    const double sd = std::abs(g[j]) > 0.0 ? r.seed_sd / std::abs(g[j]) * dnat : std::numeric_limits<double>::infinity();
    r.spread.push_back({f.name, r.optimum_natural[static_cast<std::size_t>(j)], sd});
  }
  return r;
}

nlohmann::json DesignStageResult::to_json() const {
  nlohmann::json runs = nlohmann::json::array();
  for (int i = 0; i < natural.rows(); ++i) {
    nlohmann::json row;
    for (int j = 0; j < natural.cols(); ++j) {
      row[spec.factors[j].name + "_coded"] = spec.coded(i, j);
      row[spec.factors[j].name] = natural(i, j);
    }
    row["seed"] = spec.seeds[static_cast<std::size_t>(i)];
    row[surface.response_name] = responses[static_cast<std::size_t>(i)].value;
    runs.push_back(row);
  }
  nlohmann::json spreads = nlohmann::json::array();
  for (const ParameterSpread& p : spread) spreads.push_back({{"factor", p.name}, {"value", p.value}, {"sd", number_or_null(p.sd)}});
  nlohmann::json opt = {{"coded", optimum.x}, {"natural", optimum_natural}, {"predicted", optimum.value},
                        {"relative_error", optimum.relative_error}, {"target_met", optimum.target_met},
                        {"set_valued", optimum.set_valued}, {"note", optimum.note}};
  return {{"stage", spec.name},     {"test", to_string(spec.test)},       {"target", spec.target},
          {"runs", runs},           {"surface", nlohmann::json(surface.to_json())}, {"optimum", opt},
          {"seed_sd", seed_sd},     {"parameter_sd_from_seed_scatter", spreads}, {"bond", bond_to_json(bond)}};
}

DirectStageResult run_direct_stage(const DirectStageSpec& spec, const Executor& run) {
  const std::size_t nv = spec.variables.size(), nt = spec.targets.size();
  if (nv == 0 || nt == 0 || spec.seeds.empty()) throw std::invalid_argument("direct stage: needs variables, targets and seeds");
  DirectStageResult r;
  r.spec = spec;
  std::vector<double> lo, hi, x0(nv, 0.0);
  for (const DirectVariable& v : spec.variables) {
    if (!(v.lower > 0.0 && v.lower < 1.0 && v.upper > 1.0)) {
      throw std::invalid_argument("direct stage: variable '" + v.name + "' bounds must satisfy 0 < lower < 1 < upper");
    }
    lo.push_back(std::log(v.lower));
    hi.push_back(std::log(v.upper));
  }
  auto bond_at = [&](const std::vector<double>& u) {
    dem::BondParams b = spec.start;
    for (std::size_t i = 0; i < nv; ++i)
      for (BondField f : spec.variables[i].fields) set(b, f, get(spec.start, f) * std::exp(u[i]));
    return b;
  };
  auto objective = [&](const std::vector<double>& u) {
    const dem::BondParams b = bond_at(u);
    std::vector<RunRequest> req;
    for (const DirectTarget& t : spec.targets)
      for (std::uint64_t s : spec.seeds) req.push_back({t.test, b, s, spec.torque_feedback});
    const std::vector<RunResponse> res = run(req);
    require_all_ok("direct stage, evaluation " + std::to_string(r.history.size() + 1), req, res);
    DirectEvaluation e;
    for (double v : u) e.multipliers.push_back(std::exp(v));
    for (std::size_t t = 0; t < nt; ++t) {
      std::vector<double> v;
      for (std::size_t s = 0; s < spec.seeds.size(); ++s) v.push_back(res[t * spec.seeds.size() + s].value);
      double m = 0.0, sd = 0.0;
      mean_sd(v, m, sd);
      e.means.push_back(m);
      e.sds.push_back(sd);
      const double rel = m / spec.targets[t].target - 1.0;
      e.objective += rel * rel;
    }
    r.history.push_back(e);
    return e.objective;
  };
  double stop = std::numeric_limits<double>::infinity();
  for (const DirectTarget& t : spec.targets) stop = std::min(stop, 0.25 * t.tolerance * t.tolerance);
  MinimizeOptions mo;
  mo.max_evaluations = spec.max_evaluations;
  mo.stop_value = stop;
  mo.initial_step = spec.initial_step;
  mo.x_tolerance = 1e-3;
  const MinimizeResult m = minimize_bounded(objective, lo, hi, x0, mo);
  r.status = m.status;
  for (std::size_t i = 0; i < r.history.size(); ++i)
    if (r.history[i].objective < r.history[r.best].objective) r.best = i;
  std::vector<double> ubest;
  for (double mult : r.history[r.best].multipliers) ubest.push_back(std::log(mult));
  r.bond = bond_at(ubest);

  // Local Jacobian of the relative responses in log multipliers, from a least-squares plane through the
  // evaluations; the seed scatter of the means then maps to the variables: cov(u) = (J^T W J)^-1.
  const int n = static_cast<int>(r.history.size());
  for (std::size_t i = 0; i < nv; ++i) r.spread.push_back({spec.variables[i].name, r.history[r.best].multipliers[i],
                                                           std::numeric_limits<double>::quiet_NaN()});
  if (n >= static_cast<int>(nv) + 2) {
    Eigen::MatrixXd X(n, static_cast<int>(nv) + 1);
    Eigen::MatrixXd Y(n, static_cast<int>(nt));
    for (int e = 0; e < n; ++e) {
      X(e, 0) = 1.0;
      for (std::size_t i = 0; i < nv; ++i) X(e, static_cast<int>(i) + 1) = std::log(r.history[e].multipliers[i]);
      for (std::size_t t = 0; t < nt; ++t) Y(e, static_cast<int>(t)) = r.history[e].means[t] / spec.targets[t].target;
    }
    const Eigen::MatrixXd B = X.colPivHouseholderQr().solve(Y);  // (nv+1) x nt
    const Eigen::MatrixXd J = B.bottomRows(static_cast<int>(nv)).transpose();  // nt x nv
    Eigen::VectorXd w(static_cast<int>(nt));
    for (std::size_t t = 0; t < nt; ++t) {
      const double se = r.history[r.best].sds[t] / spec.targets[t].target / std::sqrt(double(spec.seeds.size()));
      w[static_cast<int>(t)] = se > 0.0 ? 1.0 / (se * se) : 0.0;
    }
    const Eigen::MatrixXd F = J.transpose() * w.asDiagonal() * J;
    Eigen::FullPivLU<Eigen::MatrixXd> lu(F);
    if (lu.isInvertible()) {
      const Eigen::MatrixXd cov = lu.inverse();
      for (std::size_t i = 0; i < nv; ++i)
        r.spread[i].sd = r.spread[i].value * std::sqrt(std::max(0.0, cov(static_cast<int>(i), static_cast<int>(i))));
    }
  }
  return r;
}

nlohmann::json DirectStageResult::to_json() const {
  nlohmann::json hist = nlohmann::json::array();
  for (const DirectEvaluation& e : history)
    hist.push_back({{"multipliers", e.multipliers}, {"means", e.means}, {"sds", e.sds}, {"objective", e.objective}});
  nlohmann::json vars = nlohmann::json::array();
  for (std::size_t i = 0; i < spec.variables.size(); ++i) {
    nlohmann::json f = nlohmann::json::array();
    for (BondField b : spec.variables[i].fields) f.push_back(to_string(b));
    vars.push_back({{"name", spec.variables[i].name}, {"fields", f}, {"lower", spec.variables[i].lower},
                    {"upper", spec.variables[i].upper}, {"multiplier", spread[i].value},
                    {"multiplier_sd_from_seed_scatter", number_or_null(spread[i].sd)}});
  }
  nlohmann::json targets = nlohmann::json::array();
  for (const DirectTarget& t : spec.targets)
    targets.push_back({{"test", to_string(t.test)}, {"target", t.target}, {"tolerance", t.tolerance}});
  return {{"stage", "direct"}, {"start", bond_to_json(spec.start)}, {"variables", vars}, {"targets", targets},
          {"seeds", spec.seeds}, {"evaluations", hist}, {"best", best}, {"status", status},
          {"bond", bond_to_json(bond)}};
}

void ScaleStageSpec::validate() const {
  auto bad = [&](const std::string& field, const std::string& valid) {
    throw std::invalid_argument("scale stage '" + name + "': " + field + " (valid: " + valid + ")");
  };
  if (fine_radius > 0.0) {
    if (!fields.empty()) bad("bond fields and a fine radius", "one knob: bond fields, or fine_radius > 0 alone");
    if (test != CalibTest::kShear) bad(std::string("fine radius for the ") + to_string(test) + " test",
                                       "the shear test (the zone is where the blade cuts)");
    if (!std::isfinite(fine_radius)) bad("fine radius " + std::to_string(fine_radius), "a finite radius > 0 m");
  } else if (fields.empty()) {
    bad("no bond field to scale", "one or more of kn, kt, R_B, sigma_max, tau_max, or fine_radius > 0");
  }
  if (seeds.empty()) bad("no packing seed", ">= 1 seed");
  if (!(target > 0.0) || !std::isfinite(target)) bad("target " + std::to_string(target), "a positive number");
  if (!(tolerance > 0.0 && tolerance < 1.0)) bad("tolerance " + std::to_string(tolerance), "in (0, 1)");
  if (exponent == 0.0 || !std::isfinite(exponent)) bad("exponent " + std::to_string(exponent), "a non-zero number");
  if (max_evaluations < 1) bad("max_evaluations " + std::to_string(max_evaluations), ">= 1");
  if (!(lower > 0.0 && lower <= 1.0 && upper >= 1.0 && std::isfinite(upper)))
    bad("multiplier bounds [" + std::to_string(lower) + ", " + std::to_string(upper) + "]", "0 < lower <= 1 <= upper");
}

ScaleStageResult run_scale_stage(const ScaleStageSpec& spec, const Executor& run) {
  spec.validate();
  ScaleStageResult r;
  r.spec = spec;
  r.exponent = std::numeric_limits<double>::quiet_NaN();
  auto bond_at = [&](double m) {
    dem::BondParams b = spec.start;
    for (BondField f : spec.fields) set(b, f, get(spec.start, f) * m);
    return b;
  };
  auto evaluate = [&](double m) {
    std::vector<RunRequest> req;
    for (std::uint64_t s : spec.seeds) req.push_back({spec.test, bond_at(m), s, spec.torque_feedback, spec.fine_radius * m});
    ScaleEvaluation e;
    e.multiplier = m;
    e.responses = run(req);
    require_all_ok(spec.name + " stage, evaluation " + std::to_string(r.history.size() + 1), req, e.responses);
    std::vector<double> v;
    for (const RunResponse& x : e.responses) v.push_back(x.value);
    mean_sd(v, e.mean, e.sd);
    if (!(e.mean > 0.0))
      throw CalibrationError(spec.name + " stage: the mean " + to_string(spec.test) + " response at multiplier " +
                             std::to_string(m) + " is " + std::to_string(e.mean) +
                             " (a power-law search needs a positive response)");
    e.relative_error = e.mean / spec.target - 1.0;
    r.history.push_back(e);
  };
  const double aim = 0.5 * spec.tolerance;
  double p = spec.exponent;
  double m = 1.0;
  evaluate(m);
  while (std::abs(r.history.back().relative_error) > aim &&
         static_cast<int>(r.history.size()) < spec.max_evaluations) {
    const std::size_t n = r.history.size();
    if (n >= 2) {
      const ScaleEvaluation& a = r.history[n - 2];
      const ScaleEvaluation& b = r.history[n - 1];
      const double slope = std::log(b.mean / a.mean) / std::log(b.multiplier / a.multiplier);
      if (std::isfinite(slope)) r.exponent = slope;
      if (std::isfinite(slope) && slope * spec.exponent > 0.0) {
        const double m0 = std::abs(spec.exponent);
        p = std::copysign(std::clamp(std::abs(slope), 0.2 * m0, 5.0 * m0), spec.exponent);
      }
    }
    const double next = std::clamp(r.history.back().multiplier * std::pow(spec.target / r.history.back().mean, 1.0 / p),
                                   spec.lower, spec.upper);
    if (next == r.history.back().multiplier) break;  // at a bound and still pushed past it
    evaluate(next);
  }
  for (std::size_t i = 1; i < r.history.size(); ++i)
    if (std::abs(r.history[i].relative_error) < std::abs(r.history[r.best].relative_error)) r.best = i;
  r.bond = bond_at(r.history[r.best].multiplier);
  r.fine_radius = spec.fine_radius * r.history[r.best].multiplier;
  r.converged = std::abs(r.history[r.best].relative_error) <= aim;
  return r;
}

nlohmann::json ScaleStageResult::to_json() const {
  nlohmann::json hist = nlohmann::json::array();
  for (const ScaleEvaluation& e : history) {
    nlohmann::json values = nlohmann::json::array();
    for (const RunResponse& x : e.responses) values.push_back(x.value);
    hist.push_back({{"multiplier", e.multiplier}, {"values", values}, {"mean", e.mean}, {"sd", e.sd},
                    {"relative_error", e.relative_error}});
  }
  nlohmann::json f = nlohmann::json::array();
  for (BondField b : spec.fields) f.push_back(to_string(b));
  if (spec.fine_radius > 0.0) f.push_back("fine_radius");
  nlohmann::json j = {{"stage", spec.name}, {"test", to_string(spec.test)}, {"fields", f},
                      {"start", bond_to_json(spec.start)}, {"target", spec.target}, {"tolerance", spec.tolerance},
                      {"seeds", spec.seeds}, {"bounds", {spec.lower, spec.upper}}, {"evaluations", hist},
                      {"best", best},
                      {"multiplier", history.empty() ? nlohmann::json(nullptr) : nlohmann::json(history[best].multiplier)},
                      {"exponent_measured", number_or_null(exponent)}, {"converged", converged},
                      {"bond", bond_to_json(bond)}};
  if (spec.fine_radius > 0.0) {
    j["fine_radius_start_m"] = spec.fine_radius;
    j["fine_radius_m"] = fine_radius;
  }
  return j;
}

std::vector<RunRequest> verification_requests(CalibTest test, const dem::BondParams& bond, bool torque_feedback,
                                              const std::vector<std::uint64_t>& seeds, double fine_radius) {
  std::vector<RunRequest> req;
  for (std::uint64_t s : seeds) req.push_back({test, bond, s, torque_feedback, fine_radius});
  return req;
}

VerificationResult verify(CalibTest test, const dem::BondParams& bond, bool torque_feedback,
                          const std::vector<std::uint64_t>& seeds, double target, double tolerance,
                          const Executor& run, double fine_radius) {
  const std::vector<RunRequest> req = verification_requests(test, bond, torque_feedback, seeds, fine_radius);
  return verification_of(req, run(req), target, tolerance);
}

VerificationResult verification_of(const std::vector<RunRequest>& req, const std::vector<RunResponse>& res,
                                   double target, double tolerance) {
  if (req.empty() || res.size() != req.size())
    throw CalibrationError("verification: " + std::to_string(res.size()) + " responses for " +
                           std::to_string(req.size()) + " runs");
  const CalibTest test = req.front().test;
  VerificationResult v;
  v.test = test;
  v.target = target;
  v.tolerance = tolerance;
  for (const RunRequest& q : req) v.seeds.push_back(q.seed);
  require_all_ok(std::string("verification (") + to_string(test) + ")", req, res);
  for (const RunResponse& x : res) v.values.push_back(x.value);
  mean_sd(v.values, v.mean, v.sd);
  v.relative_error = v.mean / target - 1.0;
  v.passed = std::abs(v.relative_error) <= tolerance;
  v.ci95_relative = ci95_relative_of(v.values, target);
  if (v.values.size() >= 2 && v.sd > 0.0 && tolerance > 0.0) {
    const double k = kNormal975 * v.sd / (tolerance * target);
    v.packings_for_tolerance = static_cast<int>(std::ceil(k * k));
  }
  return v;
}

nlohmann::json VerificationResult::to_json() const {
  return {{"test", to_string(test)}, {"target", target}, {"tolerance", tolerance}, {"seeds", seeds},
          {"values", values}, {"mean", mean}, {"sd", sd}, {"relative_error", relative_error}, {"passed", passed},
          {"ci95_relative", number_or_null(ci95_relative)}, {"packings_for_tolerance", packings_for_tolerance}};
}

StrengthScalingBound strength_scaling_bound(double bending_mean, double bending_target, double bending_tolerance,
                                            double shear_mean, double shear_target, double shear_tolerance) {
  const auto positive = [](double v, const char* what) {
    if (!(v > 0.0) || !std::isfinite(v))
      throw std::invalid_argument(std::string("strength_scaling_bound: ") + what + " = " + std::to_string(v) +
                                  " (valid: a positive finite number)");
  };
  const auto fraction = [](double v, const char* what) {
    if (!(v >= 0.0 && v < 1.0))
      throw std::invalid_argument(std::string("strength_scaling_bound: ") + what + " = " + std::to_string(v) +
                                  " (valid: 0 <= tolerance < 1)");
  };
  positive(bending_mean, "bending mean");
  positive(bending_target, "bending target");
  positive(shear_mean, "shear mean");
  positive(shear_target, "shear target");
  fraction(bending_tolerance, "bending tolerance");
  fraction(shear_tolerance, "shear tolerance");
  const double a = bending_mean / bending_target, b = shear_mean / shear_target;
  StrengthScalingBound r;
  r.ratio = bending_mean / shear_mean;
  r.target_ratio = bending_target / shear_target;
  r.best_scale = 2.0 / (a + b);
  r.best_error = std::abs(a - b) / (a + b);
  r.ratio_low = r.target_ratio * (1.0 - bending_tolerance) / (1.0 + shear_tolerance);
  r.ratio_high = r.target_ratio * (1.0 + bending_tolerance) / (1.0 - shear_tolerance);
  r.scale_low = std::max((1.0 - bending_tolerance) / a, (1.0 - shear_tolerance) / b);
  r.scale_high = std::min((1.0 + bending_tolerance) / a, (1.0 + shear_tolerance) / b);
  r.reachable = r.scale_low <= r.scale_high;
  return r;
}

std::optional<StrengthScalingBound> paper_strength_scaling_bound(double bending_mean, double shear_mean) {
  if (!(bending_mean > 0.0 && shear_mean > 0.0)) return std::nullopt;
  return strength_scaling_bound(bending_mean, kPaperBendingStrength, kBendingTolerance, shear_mean, kPaperShearForce,
                                kShearTolerance);
}

nlohmann::json StrengthScalingBound::to_json() const {
  nlohmann::json j = {{"ratio_Pa_per_N", ratio},       {"target_ratio_Pa_per_N", target_ratio},
                      {"best_scale", best_scale},     {"best_relative_error", best_error},
                      {"ratio_low_Pa_per_N", ratio_low}, {"ratio_high_Pa_per_N", ratio_high},
                      {"reachable", reachable}};
  if (reachable) j["scales"] = {scale_low, scale_high};
  return j;
}

}  // namespace stalklab::lab
