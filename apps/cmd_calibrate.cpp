// `stalklab calibrate bending|shear|all|elasticity|targets` and `stalklab validate`: the calibration workflow of
// lab/calibration_workflow.h with every simulation a separate `stalklab bend`, `shear` or `tensile` process (one thread
// each, -j at a time); this file prints its progress and writes its report, tables, plots and files.
// Each run lives in OUT/runs/<test>_<key>/ (key = hash of its arguments) with its summary.json, curve and log,
// so an interrupted calibration started again reuses every finished run.
#include "apps/calibrate.h"

#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>

#include "apps/output.h"
#include "apps/process_pool.h"
#include "dem/constants.h"
#include "lab/bend_test.h"
#include "lab/calibration_workflow.h"
#include "lab/shear_test.h"
#include "common/units.h"

namespace stalklab::app {
namespace fs = std::filesystem;

namespace {

std::string num(double v) { return format_number(v); }

using lab::CalibTest;

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string design_csv(const lab::DesignStageResult& r) {
  std::ostringstream os;
  os << "run";
  for (const auto& f : r.spec.factors) os << ',' << f.name << "_coded";
  for (int j = 0; j < static_cast<int>(r.spec.factors.size()); ++j)
    os << ',' << r.spec.factors[j].name << '_' << lab::unit_of(r.spec.fields[j]);
  os << ",seed," << r.surface.response_name << ",fitted,residual\n";
  for (int i = 0; i < r.natural.rows(); ++i) {
    os << i + 1;
    for (int j = 0; j < r.natural.cols(); ++j) os << ',' << r.spec.coded(i, j);
    for (int j = 0; j < r.natural.cols(); ++j) os << ',' << num(r.natural(i, j));
    os << ',' << r.spec.seeds[i] << ',' << num(r.responses[i].value) << ',' << num(r.surface.fitted[i]) << ','
       << num(r.surface.residuals[i]) << "\n";
  }
  return os.str();
}

std::string anova_markdown(const lab::ResponseSurface& s) {
  std::ostringstream os;
  char b[256];
  os << "| term | estimate (coded) | std. error | p |\n|---|---|---|---|\n";
  for (const auto& c : s.coefficients) {
    std::snprintf(b, sizeof b, "| %s | %.5g | %.3g | %.3g |\n", c.term.c_str(), c.estimate, c.std_error, c.p);
    os << b;
  }
  os << "\n| source | sum of squares | DOF | mean square | F | p |\n|---|---|---|---|---|---|\n";
  for (const auto& a : s.anova) {
    std::snprintf(b, sizeof b, "| %s | %.4g | %d | %.4g | %.4g | %.4g |\n", a.source.c_str(), a.sum_sq, a.dof, a.mean_sq,
                  a.f, a.p);
    os << b;
  }
  std::snprintf(b, sizeof b, "\nR^2 %.4f, adjusted R^2 %.4f, predicted R^2 %.4f, RMSE %.4g\n", s.r2, s.r2_adj,
                s.r2_pred, s.rmse);
  os << b;
  for (const auto& n : s.notes) os << "\nNote: " << n << "\n";
  return os.str();
}

// Predicted vs observed, and a map of the surface over its first two factors (coded; the others at the optimum).
void plot_stage(const fs::path& dir, const lab::DesignStageResult& r, std::vector<std::string>& notes) {
  const std::string name = r.spec.name;
  std::string why;
  std::ostringstream pts;
  for (int i = 0; i < r.natural.rows(); ++i) pts << r.surface.fitted[i] << ' ' << r.responses[i].value << "\n";
  const double scale = r.spec.test == CalibTest::kShear ? 1.0 : 1e-6;
  const char* unit = r.spec.test == CalibTest::kBending ? "sigma_c [MPa]" : r.spec.test == CalibTest::kShear ? "F_max [N]" : "E [MPa]";
  std::ostringstream g;
  g << "set title '" << name << " design: observed vs fitted (quadratic surface)'\nset xlabel 'fitted " << unit
    << "'\nset ylabel 'observed " << unit << "'\nset key top left\nset grid\n$d << EOD\n" << pts.str()
    << "EOD\nplot $d using ($1*" << scale << "):($2*" << scale << ") with points pt 7 ps 1.3 title 'runs', "
    << "x with lines dt 2 title 'y = x', " << r.spec.target * scale << " with lines lw 2 title 'target'\n";
  const fs::path png1 = dir / (name + "_observed_vs_fitted.png");
  if (!run_gnuplot(g.str(), png1, why)) notes.push_back(png1.string() + ": " + why);

  const int k = r.surface.num_factors();
  std::ostringstream grid;
  Eigen::VectorXd x = Eigen::Map<const Eigen::VectorXd>(r.optimum.x.data(), k);
  for (int a = 0; a <= 40; ++a) {
    for (int c = 0; c <= 40; ++c) {
      x[0] = -1.0 + a / 20.0;
      x[1] = -1.0 + c / 20.0;
      grid << r.spec.factors[0].to_natural(x[0]) << ' ' << r.spec.factors[1].to_natural(x[1]) << ' '
           << r.surface.predict(x) * scale << "\n";
    }
    grid << "\n";
  }
  std::ostringstream h;
  h << "set title '" << name << ": fitted " << unit << (k > 2 ? " (other factors at the optimum)" : "")
    << "; white: target'\nset xlabel '" << r.spec.factors[0].name << " [" << lab::unit_of(r.spec.fields[0])
    << "]'\nset ylabel '" << r.spec.factors[1].name << " [" << lab::unit_of(r.spec.fields[1])
    << "]'\nset view map\nset pm3d map\nset contour base\nset cntrparam levels discrete " << r.spec.target * scale
    << "\nunset surface\nset table $cont\n$g << EOD\n" << grid.str() << "EOD\nsplot $g using 1:2:3\nunset table\n"
    << "set surface\nunset contour\nplot $g using 1:2:3 with image notitle, $cont using 1:2 with lines lw 3 lc "
       "rgb 'white' title 'target', '-' using 1:2 with points pt 7 ps 2 lc rgb 'red' title 'chosen'\n"
    << r.optimum_natural[0] << ' ' << r.optimum_natural[1] << "\ne\n";
  const fs::path png2 = dir / (name + "_surface.png");
  if (!run_gnuplot(h.str(), png2, why)) notes.push_back(png2.string() + ": " + why);
}

std::string bond_line(const dem::BondParams& b) {
  char buf[256];
  std::snprintf(buf, sizeof buf, "k_n %.4g N/m^3, k_t %.4g N/m^3, R_B %.4g mm, sigma_max %.4g Pa, tau_max %.4g Pa",
                b.normal_stiffness, b.shear_stiffness, b.radius * 1e3, b.tensile_strength, b.shear_strength);
  return buf;
}

// Response scale and unit of a test in the progress and the report: sigma_c and E in MPa, F_max in N.
struct ResponseUnit {
  double scale;
  const char* unit;
};
ResponseUnit response_unit(CalibTest t) {
  if (t == CalibTest::kPoisson) return {1.0, "(-)"};
  return t == CalibTest::kShear ? ResponseUnit{1.0, "N"} : ResponseUnit{1e-6, "MPa"};
}

const char* stage_title(const lab::DesignStageSpec& spec) {
  return spec.test == CalibTest::kBending ? "Bending: Box–Behnken design over (k_n, k_t, R_B)"
                                          : "Shear: 3x3 design over (sigma_max, tau_max)";
}

int centre_runs(const lab::DesignStageSpec& spec) {
  return static_cast<int>((spec.coded.rowwise().squaredNorm().array() == 0.0).count());
}

std::string strength_scaling_text(const lab::StrengthScalingBound& sb, const lab::VerificationResult& vb,
                                  const lab::VerificationResult& vs) {
  char b[900];
  std::snprintf(b, sizeof b,
                "bending / shear of the means: %.4g MPa/N (the targets: %.4g MPa/N). Scaling sigma_max and "
                "tau_max together moves both tests alike, so at best (x%.3f) it leaves %+.1f %% / %+.1f %%; "
                "both tolerances are in reach only for a ratio in [%.4g, %.4g] MPa/N: %s",
                sb.ratio * 1e-6, sb.target_ratio * 1e-6, sb.best_scale, 100 * (sb.best_scale * vb.mean / vb.target - 1),
                100 * (sb.best_scale * vs.mean / vs.target - 1), sb.ratio_low * 1e-6, sb.ratio_high * 1e-6,
                sb.reachable ? "in reach" : "out of reach by the strengths alone (the ratio itself has to move; "
                                            "see docs/calibration/bond_ratio_study.md)");
  return b;
}

std::string fields_text(const lab::ScaleStageSpec& spec) {
  if (spec.fine_radius > 0.0) return "the fine zone's particle radius, from " + num(spec.fine_radius * 1e3) + " mm";
  std::string t;
  for (lab::BondField f : spec.fields) t += (t.empty() ? "" : ", ") + std::string(lab::to_string(f));
  return t;
}

// A scale stage's result in one line: its bond set, and the zone's radius when it scaled that.
std::string scale_result_line(const lab::ScaleStageResult& r) {
  if (r.spec.fine_radius > 0.0) return "fine zone radius " + num(r.fine_radius * 1e3) + " mm";
  return bond_line(r.bond);
}

// The mean Poisson's ratio of a scale evaluation's tensile runs (their summaries' `nu`); none for other runs.
std::optional<double> poisson_of(const lab::ScaleEvaluation& e) {
  std::vector<double> nu;
  for (const lab::RunResponse& x : e.responses)
    if (x.summary.contains("nu") && x.summary["nu"].is_number()) nu.push_back(x.summary["nu"].get<double>());
  if (nu.empty()) return std::nullopt;
  double m, sd;
  lab::mean_sd(nu, m, sd);
  return m;
}

// What a scale evaluation's runs say beside the response, for the progress line.
std::string extra_of(const lab::ScaleEvaluation& e) {
  const std::optional<double> nu = poisson_of(e);
  if (!nu) return "";
  char b[64];
  std::snprintf(b, sizeof b, "; Poisson's ratio %.3f", *nu);
  return b;
}

// The progress of one setting on stdout as its stages start and finish; each design stage's table and plots are
// written as soon as the stage is done, so that a later stage's failure keeps them.
class SettingProgress final : public lab::CalibrationObserver {
 public:
  SettingProgress(std::string tag, fs::path dir) : tag_(std::move(tag)), dir_(std::move(dir)) {}
  const std::vector<std::string>& plot_notes() const { return plot_notes_; }

  void scale_started(const lab::ScaleStageSpec& spec) override {
    const ResponseUnit u = response_unit(spec.test);
    std::printf("\n[%s] %s stage: %s by one multiplier of (%s), %d packings per evaluation, at most %d "
                "evaluations, target %.4g %s within %.1f %% (the stage aims at half of it)\n", tag_.c_str(),
                spec.name.c_str(), lab::to_string(spec.test), fields_text(spec).c_str(),
                static_cast<int>(spec.seeds.size()), spec.max_evaluations, spec.target * u.scale, u.unit,
                100 * spec.tolerance);
    std::fflush(stdout);
  }
  void scale_finished(const lab::ScaleStageResult& r) override {
    const ResponseUnit u = response_unit(r.spec.test);
    for (std::size_t i = 0; i < r.history.size(); ++i) {
      const lab::ScaleEvaluation& e = r.history[i];
      std::printf("  evaluation %zu: x%.4f -> %.4g %s (SD %.3g), %+.2f %%%s\n", i + 1, e.multiplier, e.mean * u.scale,
                  u.unit, e.sd * u.scale, 100 * e.relative_error, extra_of(e).c_str());
    }
    std::printf("[%s] %s stage %s: %s\n", tag_.c_str(), r.spec.name.c_str(),
                r.converged ? "converged" : "NOT converged (the best evaluation is kept)", scale_result_line(r).c_str());
  }
  void design_started(const lab::DesignStageSpec& spec) override {
    const ResponseUnit u = response_unit(spec.test);
    std::printf("\n[%s] %s: %d runs (%d centre runs, every run its own packing), target %.4g %s\n", tag_.c_str(),
                stage_title(spec), static_cast<int>(spec.coded.rows()), centre_runs(spec), spec.target * u.scale,
                u.unit);
    std::fflush(stdout);
  }
  void design_finished(const lab::DesignStageResult& r) override {
    const ResponseUnit u = response_unit(r.spec.test);
    lab::print_response_surface(std::cout, r.surface);
    write_file_atomic(dir_ / (r.spec.name + "_design.csv"), design_csv(r));
    plot_stage(dir_, r, plot_notes_);
    std::printf("[%s] %s optimum (coded %s): %s, predicted %.4g %s; %s\n", tag_.c_str(), r.spec.name.c_str(),
                nlohmann::json(r.optimum.x).dump().c_str(), bond_line(r.bond).c_str(), r.optimum.value * u.scale,
                u.unit, r.optimum.note.c_str());
  }
  void direct_started(const lab::DirectStageSpec& d) override {
    std::printf("\n[%s] direct search on the simulator (NLopt BOBYQA, both targets, %d packings per evaluation, at "
                "most %d evaluations)\n", tag_.c_str(), static_cast<int>(d.seeds.size()), d.max_evaluations);
    std::fflush(stdout);
  }
  void direct_finished(const lab::DirectStageResult& r) override {
    for (std::size_t i = 0; i < r.history.size(); ++i) {
      const auto& e = r.history[i];
      std::string mult_text;
      for (std::size_t k = 0; k < e.multipliers.size(); ++k) {
        char m[48];
        std::snprintf(m, sizeof m, "%sx%.4f", k ? " " : "", e.multipliers[k]);
        mult_text += m;
      }
      std::printf("  evaluation %zu: multipliers %s -> sigma_c %.4g MPa, F_max %.4g N (objective %.3g)\n", i + 1,
                  mult_text.c_str(), e.means[0] * 1e-6, e.means[1], e.objective);
    }
  }
  void verification_started(CalibTest t, const std::vector<std::uint64_t>& seeds) override {
    std::printf("\n[%s] verification, %s, %d packings\n", tag_.c_str(), lab::to_string(t),
                static_cast<int>(seeds.size()));
    std::fflush(stdout);
  }
  void verification_finished(const lab::VerificationResult& v) override {
    const ResponseUnit u = response_unit(v.test);
    std::printf("[%s] %s: mean %.4g %s (SD %.3g over %d packings; 95 %% CI of the mean +-%.1f %%), target %.4g %s: "
                "error %+.2f %% (tolerance %.0f %%) %s; a +-%.0f %% CI at this scatter needs %d packings\n",
                tag_.c_str(), lab::to_string(v.test), v.mean * u.scale, u.unit, v.sd * u.scale,
                static_cast<int>(v.seeds.size()), 100 * v.ci95_relative, v.target * u.scale, u.unit,
                100 * v.relative_error, 100 * v.tolerance, v.passed ? "PASSED" : "FAILED", 100 * v.tolerance,
                v.packings_for_tolerance);
  }
  void strength_bound_found(const lab::StrengthScalingBound& sb, const lab::VerificationResult& vb,
                            const lab::VerificationResult& vs) override {
    std::printf("[%s] %s\n", tag_.c_str(), strength_scaling_text(sb, vb, vs).c_str());
  }
  void rate_check_started(std::uint64_t seed) override {
    std::printf("\n[%s] rate check: seed %llu at half the loading speed\n", tag_.c_str(),
                static_cast<unsigned long long>(seed));
  }
  void rate_check_finished(const std::vector<lab::RateCheck>& checks) override {
    for (const lab::RateCheck& c : checks) {
      if (!c.ok) continue;
      std::printf("[%s] %s: %+.2f %% at half speed\n", tag_.c_str(), lab::to_string(c.test), 100 * c.relative_change);
      if (c.linear_zero_speed) {
        const double zero = *c.linear_zero_speed;
        std::printf("[%s] bending, linear in the speed: %.4g MPa at zero speed (%+.2f %% from seed %llu at full "
                    "speed)\n", tag_.c_str(), zero * 1e-6, 100 * (zero / c.full_speed - 1.0),
                    static_cast<unsigned long long>(lab::kRateCheckSeed));
      }
    }
  }

 private:
  std::string tag_;
  fs::path dir_;
  std::vector<std::string> plot_notes_;
};

void design_markdown(std::ostream& md, const lab::DesignStageResult& r, const std::string& tag) {
  const ResponseUnit u = response_unit(r.spec.test);
  std::string held = "Stiffness from the stage before.";
  if (r.spec.test == CalibTest::kBending) {
    char b[160];
    std::snprintf(b, sizeof b, "Strengths held at sigma_max %.4g Pa, tau_max %.4g Pa.", r.spec.base.tensile_strength,
                  r.spec.base.shear_strength);
    held = b;
  }
  md << "### " << stage_title(r.spec) << "\n\n" << r.spec.coded.rows() << " runs, " << centre_runs(r.spec)
     << " of them at the centre, every run its own packing seed (" << r.spec.name << "_design.csv). " << held
     << "\n\nFitted (coded units): `" << r.surface.equation(4) << "`\n\n" << anova_markdown(r.surface)
     << "\nSeed scatter at the centre (SD): " << r.seed_sd * u.scale << " " << u.unit << ".\n\nOptimum (coded "
     << nlohmann::json(r.optimum.x).dump() << "): " << bond_line(r.bond) << "; predicted "
     << r.optimum.value * u.scale << " " << u.unit << ". " << r.optimum.note
     << "\n\nUncertainty the seed scatter implies (each factor alone):";
  for (const auto& p : r.spread) md << " " << p.name << " " << p.value << " +- " << p.sd << ";";
  md << "\n\n![](" << tag << "/" << r.spec.name << "_observed_vs_fitted.png) ![](" << tag << "/" << r.spec.name
     << "_surface.png)\n\n";
}

void scale_markdown(std::ostream& md, const lab::ScaleStageResult& r) {
  const ResponseUnit u = response_unit(r.spec.test);
  md << "### "
     << (r.spec.test == CalibTest::kTensile ? "Elasticity"
         : r.spec.test == CalibTest::kPoisson ? "Poisson's ratio"
         : r.spec.fine_radius > 0.0 ? "Fine zone" : "Strength level") << ": ("
     << fields_text(r.spec) << ") by one multiplier to the " << lab::to_string(r.spec.test) << " target\n\n"
     << "Target " << r.spec.target * u.scale << " " << u.unit << " within " << 100 * r.spec.tolerance
     << " % (the stage aims at half of it); every evaluation on the same " << r.spec.seeds.size()
     << " packings (seeds " << r.spec.seeds.front() << ".." << r.spec.seeds.back()
     << "); a power-law search (response ~ multiplier^p, p = " << format_number(r.spec.exponent)
     << " at first, then the secant slope).\n\n"
     << "| evaluation | multiplier | mean [" << u.unit << "] | SD | error |" << (r.spec.test == CalibTest::kTensile ? " Poisson's ratio |" : "")
     << "\n|---|---|---|---|---|" << (r.spec.test == CalibTest::kTensile ? "---|" : "") << "\n";
  for (std::size_t i = 0; i < r.history.size(); ++i) {
    const lab::ScaleEvaluation& e = r.history[i];
    char b[240];
    std::snprintf(b, sizeof b, "| %zu%s | %.4f | %.4g | %.3g | %+.2f %% |", i + 1, i == r.best ? " (best)" : "",
                  e.multiplier, e.mean * u.scale, e.sd * u.scale, 100 * e.relative_error);
    md << b;
    if (r.spec.test == CalibTest::kTensile) {
      const std::optional<double> nu = poisson_of(e);
      char c[32] = "";
      if (nu) std::snprintf(c, sizeof c, "%.3f", *nu);
      md << " " << c << " |";
    }
    md << "\n";
  }
  md << "\n" << (r.converged ? "Converged" : "**Not converged** (the best evaluation is kept)") << ": "
     << scale_result_line(r) << ".";
  if (std::isfinite(r.exponent)) md << " Measured exponent p = " << format_number(r.exponent) << ".";
  md << "\n\n";
}

void direct_markdown(std::ostream& md, const lab::DirectStageResult& r, bool after_designs) {
  const lab::DirectStageSpec& d = r.spec;
  md << "### Direct search on the simulator, both targets at once\n\nNLopt BOBYQA over log multipliers of the "
        "stiffness pair (k_n, k_t), the strength pair (sigma_max, tau_max) and k_t alone, from "
     << (after_designs ? "the surfaces' answer" : "the starting stalk file (--direct-only: no surface stages)")
     << ", multipliers in [" << d.variables.front().lower << ", " << d.variables.front().upper
     << "]; each evaluation averages " << d.seeds.size() << " packings; status " << r.status << ".\n\n| evaluation |";
  for (const auto& v : d.variables) md << " " << v.name << " x |";
  md << " sigma_c [MPa] | F_max [N] | objective |\n|---|";
  for (std::size_t k = 0; k < d.variables.size(); ++k) md << "---|";
  md << "---|---|---|\n";
  for (std::size_t i = 0; i < r.history.size(); ++i) {
    const auto& e = r.history[i];
    std::string mult_md;
    for (double m : e.multipliers) {
      char c[48];
      std::snprintf(c, sizeof c, " %.4f |", m);
      mult_md += c;
    }
    char b[200];
    std::snprintf(b, sizeof b, "| %zu%s |%s %.4g +- %.2g | %.4g +- %.2g | %.3g |\n", i + 1,
                  i == r.best ? " (best)" : "", mult_md.c_str(), e.means[0] * 1e-6, e.sds[0] * 1e-6, e.means[1],
                  e.sds[1], e.objective);
    md << b;
  }
  md << "\nResult: " << bond_line(r.bond) << ". Multiplier uncertainty from the seed scatter of the means:";
  for (const auto& p : r.spread) {
    md << " " << p.name << " " << p.value << " +- ";
    if (std::isfinite(p.sd)) md << p.sd << ";";
    else md << "unknown (the scatter needs --direct-seeds >= 2);";
  }
  md << "\n\n";
}

void verification_markdown(std::ostream& md, const lab::SettingCalibration& s, const lab::CalibrationPlan& plan) {
  const std::vector<std::uint64_t> seeds = plan.verification_seeds();
  md << "### Verification\n\nThe simulator at the result, packing seeds " << seeds.front() << ".." << seeds.back()
     << (plan.elasticity ? " (the tensile test: " + std::to_string(seeds.front()) + ".." +
                               std::to_string(plan.tensile_verification_seeds().back()) + ")"
                         : std::string())
     << " (not used above): " << bond_line(s.bond) << "\n\n| test | mean | SD | 95 % CI of the mean | target | error | "
     << "tolerance | passed | packings for a CI within the tolerance |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const std::optional<lab::VerificationResult>* vp :
       {&s.tensile_verification, &s.poisson_verification, &s.bending_verification, &s.shear_verification}) {
    if (!*vp) continue;
    const lab::VerificationResult& v = **vp;
    const ResponseUnit u = response_unit(v.test);
    char b[320];
    std::snprintf(b, sizeof b, "| %s | %.4g %s | %.3g | +-%.1f %% | %.4g | %+.2f %% | %.0f %% | %s | %d |\n",
                  lab::to_string(v.test), v.mean * u.scale, u.unit, v.sd * u.scale, 100 * v.ci95_relative,
                  v.target * u.scale, 100 * v.relative_error, 100 * v.tolerance, v.passed ? "yes" : "**no**",
                  v.packings_for_tolerance);
    md << b;
  }
  if (s.strength_bound)
    md << "\nStrength scaling: " << strength_scaling_text(*s.strength_bound, *s.bending_verification,
                                                           *s.shear_verification) << ".\n";
}

void rate_check_markdown(std::ostream& md, const std::vector<lab::RateCheck>& checks) {
  md << "\nLoading-rate check (seed " << lab::kRateCheckSeed << ", half the loading speed):";
  for (const lab::RateCheck& c : checks) {
    if (!c.ok) {
      md << " " << lab::to_string(c.test) << ": failed (" << c.error << ");";
      continue;
    }
    char b[200];
    std::snprintf(b, sizeof b, " %s %+.2f %%;", lab::to_string(c.test), 100 * c.relative_change);
    md << b;
    if (c.linear_zero_speed) {
      const double zero = *c.linear_zero_speed;
      std::snprintf(b, sizeof b, " bending's linear zero-speed limit %.4g MPa (%+.2f %%);", zero * 1e-6,
                    100 * (zero / c.full_speed - 1.0));
      md << b;
    }
  }
  md << "\n";
}

// The report's section of one setting.
std::string setting_markdown(const lab::SettingCalibration& s, const lab::CalibrationPlan& plan,
                             const RunProtocolSettings& ps, const dem::StalkSpec& stalk,
                             const std::string& tag, const std::vector<std::string>& plot_notes) {
  std::ostringstream md;
  md << "## Bond torque feedback " << (s.torque_feedback ? "on" : "off") << "\n\nStart: " << bond_line(s.start)
     << "\n\n";
  for (const std::optional<lab::ScaleStageResult>* st :
       {&s.poisson_stage, &s.elasticity_stage, &s.strength_stage, &s.zone_stage})
    if (*st) scale_markdown(md, **st);
  if (s.zone_stage) {
    const bool own = stalk.has_fine_zone();  // the start stalk's zone keeps its width, grading and scaling
    const dem::StalkSpec z = calibration_zone_stalk(stalk, ps, s.fine_radius);
    md << "The shear runs build the zone (width " << format_number(z.fine_width * 1e3) << " mm, graded over "
       << format_number(z.fine_transition * 1e3) << " mm on each side, mass scaling "
       << format_number(z.fine_mass_scaling) << (own ? ", the start stalk's" : "") << "); "
       << (own && !stalk.fine_zone_cutting_only
               ? "the start stalk's zone serves every protocol, so the bending and tensile runs build it too.\n\n"
               : "bending and tensile runs stay on the coarse body, since neither the bending strength nor the "
                 "modulus depends on the particle size (docs/calibration/bond_ratio_study.md).\n\n");
  }
  else if (plan.sequential && plan.shear)
    md << "### Shear\n\nVerified, not fitted (no zone stage: --zone-radius-mm 0): the parameter the blade force "
          "calibrates is the fine zone's particle radius, which this plan keeps as the stalk file gives it.\n\n";
  for (const std::optional<lab::DesignStageResult>* d : {&s.bending_design, &s.shear_design})
    if (*d) design_markdown(md, **d, tag);
  if (plan.verify_only) {
    md << "### Designs and direct search\n\nSkipped (--verify-only): the verification below is of the starting "
          "stalk file's bond set as it is.\n\n";
  } else if (plan.bending && plan.shear && plan.max_evaluations == 0) {
    md << "### Direct search\n\nSkipped (--max-evaluations 0): the verification below is of the response surfaces' "
          "answer.\n\n";
  }
  if (s.direct) direct_markdown(md, *s.direct, plan.designs());
  verification_markdown(md, s, plan);
  if (plan.check_rate) rate_check_markdown(md, s.rate_checks);
  for (const std::string& n : plot_notes) md << "\nPlot not drawn: " << n << "\n";
  return md.str();
}

// The workflow's plan from the command's options.
lab::CalibrationPlan plan_of(const CalibrateOptions& opt) {
  const bool sequential = opt.what == "targets", elasticity = sequential || opt.what == "elasticity";
  return {.bending = opt.what != "shear" && opt.what != "elasticity",
          .shear = opt.what != "bending" && opt.what != "elasticity", .elasticity = elasticity,
          .poisson = elasticity && opt.fit_poisson,
          .sequential = sequential, .direct_only = opt.direct_only,
          .verify_only = opt.verify_only,
          .bending_levels = opt.levels_bending.empty() ? lab::builtin_bending_levels()
                                                       : lab::levels_from_file(opt.levels_bending),
          .shear_levels = opt.levels_shear.empty() ? lab::builtin_shear_levels()
                                                   : lab::levels_from_file(opt.levels_shear),
          .bending_centre = opt.bending_centre, .shear_centre = opt.shear_centre, .direct_seeds = opt.direct_seeds,
          .max_evaluations = opt.max_evaluations, .elasticity_seeds = opt.elasticity_seeds,
          .strength_seeds = opt.strength_seeds, .scale_evaluations = opt.scale_evaluations,
          .verify_seeds = opt.verify_seeds, .check_rate = opt.check_rate,
          .bending_zero_speed = opt.protocol.bending_zero_speed};
}

// The zone stage's start radius [m] for the start stalk (0: no zone stage): --zone-radius-mm, else the stalk's own
// zone, else kDefaultZoneRadiusMm; only the sequential plan (targets) with shear has the stage.
double zone_radius_of(const CalibrateOptions& opt, const dem::StalkSpec& stalk) {
  if (opt.what != "targets") return 0.0;
  if (opt.zone_radius_mm >= 0.0) return opt.zone_radius_mm * 1e-3;
  return stalk.has_fine_zone() ? stalk.fine_radius : kDefaultZoneRadiusMm * 1e-3;
}

struct SettingReport {
  lab::SettingCalibration result;
  std::string markdown;
};

// One torque-feedback setting: the workflow with process runs in OUT/runs, its progress, files and report section.
SettingReport calibrate_and_report(const CalibrateOptions& opt, bool feedback, const lab::StalkParameters& start,
                                   const fs::path& out, const RunProtocolSettings& ps,
                                   const std::shared_ptr<RunExecutor>& engine) {
  const std::string tag = feedback ? "feedback_on" : "feedback_off";
  const fs::path dir = out / tag;
  ensure_directory(dir);
  const dem::StalkSpec stalk = start.for_feedback(feedback);
  const lab::Executor run = make_process_executor(out / "runs", stalk, ps, engine);
  RunProtocolSettings half = ps;
  half.probe_speed *= 0.5;
  half.blade_speed *= 0.5;
  half.tensile_speed *= 0.5;
  const lab::Executor slow = make_process_executor(out / "runs", stalk, half, engine);
  lab::CalibrationPlan plan = plan_of(opt);
  plan.zone_radius = zone_radius_of(opt, stalk);
  plan.zone_radius_limit = stalk.particle_radius;
  SettingProgress progress(tag, dir);
  SettingReport r;
  r.result = lab::calibrate_setting(plan, stalk.bond, feedback, run, slow, &progress);
  r.markdown = setting_markdown(r.result, plan, ps, stalk, tag, progress.plot_notes());
  return r;
}

}  // namespace

int run_calibrate_command(const CalibrateOptions& opt) {
  if (opt.what != "bending" && opt.what != "shear" && opt.what != "all" && opt.what != "elasticity" &&
      opt.what != "targets")
    throw std::invalid_argument("calibrate: '" + opt.what + "' (valid: bending, shear, all, elasticity, targets)");
  if (opt.fit_poisson && opt.what != "elasticity" && opt.what != "targets")
    throw std::invalid_argument("calibrate " + opt.what + " --fit-poisson: Poisson's ratio is fitted by the elasticity "
                                "stage ('elasticity' or 'targets')");
  if (opt.direct_only && (opt.what == "elasticity" || opt.what == "targets"))
    throw std::invalid_argument("calibrate " + opt.what + " --direct-only: the " + opt.what + " plan runs no direct "
                                "search (it would move the stiffness the tensile modulus fixes)");
  if (opt.direct_only && (opt.what != "all" || opt.max_evaluations == 0))
    throw std::invalid_argument("calibrate --direct-only: the direct search needs both tests ('all') and "
                                "--max-evaluations > 0 (got '" + opt.what + "', " +
                                std::to_string(opt.max_evaluations) + ")");
  if (opt.zone_radius_mm >= 0.0 && opt.what != "targets")
    throw std::invalid_argument("calibrate " + opt.what + " --zone-radius-mm: the zone stage belongs to 'targets' "
                                "(the other plans verify the shear force on the stalk file's own zone)");
  if (opt.verify_only && opt.direct_only)
    throw std::invalid_argument("calibrate: --verify-only and --direct-only exclude each other (--verify-only runs no "
                                "search; --direct-only runs one)");
  const double t0 = now_s();
  const fs::path out = opt.out;
  ensure_directory(out);
  lab::StalkParameters start =
      opt.stalk_file.empty() ? lab::default_stalk_parameters() : lab::load_stalk_toml(opt.stalk_file);
  // Packing scatter is part of the method (centre repeats, verification over seeds): a lattice has none.
  const bool was_fcc = start.spec.packing == dem::Packing::kFcc;
  if (was_fcc) start.spec.packing = dem::Packing::kRandomDense;
  // The runs' other stalk fields come from a copy of the starting parameters, so that writing the new default
  // file at the end does not change what finished runs meant.
  RunProtocolSettings ps = opt.protocol;
  if (ps.stalk_file.empty() && !opt.stalk_file.empty() && !was_fcc) ps.stalk_file = opt.stalk_file;  // as validate
  if (ps.stalk_file.empty()) {
    ps.stalk_file = (out / "start_stalk.toml").string();
    write_file_atomic(ps.stalk_file, to_stalk_toml(start, "the stalk parameters the calibration started from (" +
                                                              start.source + ")"));
  }
  if (was_fcc) std::printf("calibrate: the starting stalk is an FCC lattice, which has no packing scatter; calibrating on "
                           "random packings (the written file says packing = \"random\")\n");
  const std::shared_ptr<RunExecutor> engine = make_run_executor(opt.run, out / "slurm", "stalklab-calibrate");
  std::printf("calibrate %s: starting from %s; runs in %s (%s, one thread each; finished runs are reused)\n",
              opt.what.c_str(), start.source.c_str(), (out / "runs").string().c_str(), engine->describe().c_str());
  nlohmann::json all;
  all["what"] = opt.what;
  all["start"] = start.source;
  all["probe_speed_m_per_s"] = ps.probe_speed;
  all["bending_zero_speed"] = ps.bending_zero_speed;
  all["blade_speed_m_per_s"] = ps.blade_speed;
  all["tensile_speed_m_per_s"] = ps.tensile_speed;
  std::ostringstream md;
  md << "# StalkLab calibration (" << opt.what << ")\n\nTargets: "
     << (plan_of(opt).elasticity ? "Young's modulus 325 MPa within 5 % (the paper's tensile tests; tensile at " +
                                       format_number(ps.tensile_speed) + " m/s), " : std::string())
     << "bending strength 6.75 MPa within 2 %, maximum shear "
        "force 8.62 N within 3 % (paper Table 1 and its shear tests). Bending at "
     << ps.probe_speed << " m/s"
     << (ps.bending_zero_speed ? " and half of it, each bending response the linear zero-speed limit of the two" : "")
     << ", shear at " << ps.blade_speed << " m/s. Start: " << start.source << ".\n\n";
  lab::StalkParameters result = start;
  result.provenance.erase("shear_packing_sd_relative");  // only this calibration's own verification may set it
  double shear_sd_relative = 0.0;  // of the feedback-on setting's shear verification
  bool passed = true;
  std::string verification_text;
  for (bool fb : opt.feedback) {
    SettingReport r;
    try {
      r = calibrate_and_report(opt, fb, start, out, ps, engine);
    } catch (const DryRunStop&) {
      std::printf("\ncalibrate --dry-run: the runs above are the next batch to run (the stages before it are "
                  "finished); the stages after it depend on its results, so nothing more is shown and nothing ran\n");
      return 0;
    }
    all[fb ? "feedback_on" : "feedback_off"] = r.result.to_json();
    for (const auto* vp : {&r.result.tensile_verification, &r.result.poisson_verification,
                           &r.result.bending_verification, &r.result.shear_verification}) {
      if (!*vp) continue;
      const lab::VerificationResult& v = **vp;
      char b[200];
      std::snprintf(b, sizeof b, "%sfeedback %s %s %+.1f %% (SD %.1f %% over %zu packings)",
                    verification_text.empty() ? "" : "; ", fb ? "on" : "off", lab::to_string(v.test),
                    100 * v.relative_error, 100 * v.sd / v.target, v.values.size());
      verification_text += b;
    }
    md << r.markdown << "\n";
    passed = passed && r.result.passed;
    if (fb) {
      result.spec.bond = r.result.bond;
      if (r.result.zone_stage) {  // the calibrated cutting zone (the shear runs' zone, at the fitted radius)
        const bool own = start.spec.has_fine_zone();
        const dem::StalkSpec z = calibration_zone_stalk(start.spec, ps, r.result.fine_radius);
        result.spec.fine_radius = z.fine_radius;
        result.spec.fine_width = z.fine_width;
        result.spec.fine_transition = z.fine_transition;
        result.spec.fine_centre = z.fine_centre;
        result.spec.fine_mass_scaling = z.fine_mass_scaling;
        // A cutting zone, unless the start stalk's own zone served every protocol (its bending runs built it).
        result.spec.fine_zone_cutting_only = !own || start.spec.fine_zone_cutting_only;
      }
      if (const auto& v = r.result.shear_verification; v && v->values.size() >= 2 && v->mean > 0.0)
        shear_sd_relative = v->sd / v->mean;
    } else {
      result.bond_feedback_off = r.result.bond;
    }
  }
  const double wall = now_s() - t0;
  all["wall_s"] = wall;
  all["passed"] = passed;
  md << "Total wall time of this invocation: " << format_duration(wall)
     << " (finished runs reused from earlier invocations are not counted).\n";
  const fs::path target_file = opt.write_file.empty() ? lab::default_stalk_file() : fs::path(opt.write_file);
  // `calibrate elasticity` verifies the modulus alone: it writes only a file named with --write, and says so in it.
  const bool partial = opt.what == "elasticity";
  if ((passed || opt.write_unverified) && opt.write && (!partial || !opt.write_file.empty())) {
    result.source = target_file.string();
    result.provenance = {{"method", "stalklab calibrate " + opt.what},
                         {"report", (out / "report.md").string()},
                         {"verified", !passed ? "no" : partial ? "elasticity only" : "yes"},
                         {"verification", verification_text},
                         {"version", STALKLAB_VERSION}};
    // The blade force's packing scatter (SD / mean over the verification packings): the interval of a
    // single-packing compare (apps/compare.h).
    if (shear_sd_relative > 0.0) result.provenance["shear_packing_sd_relative"] = format_number(shear_sd_relative);
    write_file_atomic(target_file, to_stalk_toml(result, "StalkLab stalk parameters, written by `stalklab calibrate " +
                                                             opt.what + "` (see its report).\nThe default stalk of every "
                                                             "protocol uses this file."));
    md << "\nWrote the " << (passed ? "verified" : "UNVERIFIED (--write-unverified)") << " parameters to "
       << target_file.string() << ".\n";
    all["written"] = target_file.string();
  } else {
    md << "\n"
       << (!passed ? "Verification failed: the parameter file was not changed."
           : partial && opt.write ? "Not written: `calibrate elasticity` verifies the modulus alone, so it writes a "
                                    "parameter file only when --write FILE names one."
                                  : "Not written (--no-write).")
       << "\n";
  }
  write_file_atomic(out / "calibration.json", all.dump(1) + "\n");
  write_file_atomic(out / "report.md", md.str());
  std::printf("\ncalibration %s in %s; wrote %s and %s%s\n", passed ? "verified" : "NOT verified",
              format_duration(wall).c_str(), (out / "report.md").string().c_str(),
              (out / "calibration.json").string().c_str(),
              all.contains("written") ? (", and the parameters to " + target_file.string()).c_str() : "");
  return passed ? 0 : 3;
}

int run_validate_command(const ValidateOptions& opt) {
  const fs::path out = opt.out;
  ensure_directory(out);
  const lab::StalkParameters p = opt.stalk_file.empty() ? lab::default_stalk_parameters() : lab::load_stalk_toml(opt.stalk_file);
  const dem::StalkSpec stalk = p.for_feedback(opt.torque_feedback);
  RunProtocolSettings ps = opt.protocol;
  if (ps.stalk_file.empty() && !opt.stalk_file.empty()) ps.stalk_file = opt.stalk_file;
  if (!opt.json_only) {
    std::printf("validate: %s (bending, shear and tensile), bond torque feedback %s, %d packings, runs in %s\n", p.source.c_str(),
                opt.torque_feedback ? "on" : "off", opt.seeds, (out / "runs").string().c_str());
    std::fflush(stdout);
  }
  const lab::Executor run = make_process_executor(out / "runs", stalk, ps,
                                                  make_run_executor(opt.run, out / "slurm", "stalklab-validate"));
  std::vector<lab::RunRequest> req;
  for (CalibTest t : {CalibTest::kBending, CalibTest::kShear, CalibTest::kTensile})
    for (int s = 1; s <= opt.seeds; ++s) req.push_back({t, stalk.bond, static_cast<std::uint64_t>(s), opt.torque_feedback});
  const std::vector<lab::RunResponse> res = run(req);
  std::vector<double> bend, shear, modulus, poisson;
  std::string errors;
  for (std::size_t i = 0; i < req.size(); ++i) {
    if (!res[i].ok) {
      errors += "  " + std::string(lab::to_string(req[i].test)) + " seed " + std::to_string(req[i].seed) + ": " +
                res[i].error + "\n";
      continue;
    }
    (req[i].test == CalibTest::kBending ? bend : req[i].test == CalibTest::kShear ? shear : modulus).push_back(res[i].value);
    if (req[i].test == CalibTest::kTensile) poisson.push_back(res[i].summary.value("nu", std::nan("")));
  }
  if (!errors.empty()) throw std::runtime_error("validate: runs failed:\n" + errors);
  double bm, bs, sm, ss, em, es, nm, ns;
  lab::mean_sd(bend, bm, bs);
  lab::mean_sd(shear, sm, ss);
  lab::mean_sd(modulus, em, es);
  lab::mean_sd(poisson, nm, ns);
  // one packing has no scatter to report: null, not a zero that reads as "no scatter"
  auto sd_or_null = [&](double sd) { return opt.seeds > 1 ? nlohmann::json(sd) : nlohmann::json(nullptr); };
  nlohmann::ordered_json j;
  j["sigma_c_Pa"] = bm;
  j["sigma_c_sd_Pa"] = sd_or_null(bs);
  j["F_shear_max_N"] = sm;
  j["F_shear_max_sd_N"] = sd_or_null(ss);
  j["E_Pa"] = em;
  j["E_sd_Pa"] = sd_or_null(es);
  j["nu"] = nm;
  j["nu_sd"] = sd_or_null(ns);
  j["sigma_c_target_Pa"] = lab::kPaperBendingStrength;
  j["F_shear_max_target_N"] = lab::kPaperShearForce;
  j["sigma_c_relative_error"] = bm / lab::kPaperBendingStrength - 1.0;
  j["F_shear_max_relative_error"] = sm / lab::kPaperShearForce - 1.0;
  j["E_target_Pa"] = lab::kPaperYoungsModulus;
  j["E_relative_error"] = em / lab::kPaperYoungsModulus - 1.0;
  j["nu_measured"] = lab::kPaperPoissonRatio;  // reported beside the model's, not a target
  const lab::ValidationVerdict verdict = lab::validation_verdict(bend, shear, modulus);
  j["verified"] = verdict.verified;
  j["verification"] = verdict.to_json();
  // What a common strength factor could reach from here (null when a mean is not positive, e.g. no blade force).
  const std::optional<lab::StrengthScalingBound> bound = lab::paper_strength_scaling_bound(bm, sm);
  j["strength_scaling_bound"] = bound ? nlohmann::json(bound->to_json()) : nlohmann::json(nullptr);
  j["sigma_c_values_Pa"] = bend;
  j["F_shear_max_values_N"] = shear;
  j["E_values_Pa"] = modulus;
  j["nu_values"] = poisson;
  j["seeds"] = opt.seeds;
  j["bond_torque_feedback"] = opt.torque_feedback;
  j["stalk_parameters"] = p.source;
  j["calibration_verified"] = p.provenance.count("verified") ? nlohmann::json(p.provenance.at("verified") == "yes")
                                                             : nlohmann::json(nullptr);
  j["probe_speed_m_per_s"] = ps.probe_speed;
  j["bending_zero_speed"] = ps.bending_zero_speed;  // sigma_c: the linear limit of probe_speed and half of it
  j["blade_speed_m_per_s"] = ps.blade_speed;
  j["version"] = STALKLAB_VERSION;
  const std::string text = j.dump(1);
  write_file_atomic(out / "validate.json", text + "\n");
  std::printf("%s\n", text.c_str());
  if (!opt.json_only) std::printf("wrote %s\n", (out / "validate.json").string().c_str());
  return 0;
}

}  // namespace stalklab::app
