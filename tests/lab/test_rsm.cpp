// Response surfaces, ANOVA, target search and the `rsm` command, checked against the paper's Tables 4-5 and
// 7-9 (shared/reference/data) and against synthetic data with known coefficients.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "lab/design_table.h"
#include "tests/lab/reference_tables.h"
#include "lab/doe.h"
#include "lab/optimize.h"
#include "lab/rsm.h"
#include "lab/rsm_cli.h"

namespace stalklab::lab {
namespace {

Eigen::MatrixXd columns(const DesignTable& t, const std::vector<std::string>& names) {
  Eigen::MatrixXd m(static_cast<Eigen::Index>(t.num_rows()), static_cast<Eigen::Index>(names.size()));
  for (std::size_t c = 0; c < names.size(); ++c)
    for (std::size_t r = 0; r < t.num_rows(); ++r)
      m(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = t.column(names[c])[r];
  return m;
}

Eigen::VectorXd column(const DesignTable& t, const std::string& name) { return columns(t, {name}).col(0); }

// `value` shows as `printed` when rounded to `decimals` decimal places (half a unit of the last digit, plus
// slack for ties that binary arithmetic puts just on the other side).
void expect_rounds_to(double value, double printed, int decimals, const std::string& what) {
  const double half_unit = 0.5 * std::pow(10.0, -decimals);
  EXPECT_LE(std::fabs(value - printed), half_unit * (1.0 + 1e-9) + 1e-12)
      << what << ": computed " << value << ", paper prints " << printed << " (" << decimals << " decimals)";
}

// Same for a number printed with `digits` significant digits (e.g. 6.562e-11 has 4).
void expect_rounds_to_sig(double value, double printed, int digits, const std::string& what) {
  const double exponent = std::floor(std::log10(std::fabs(printed)));
  expect_rounds_to(value, printed, static_cast<int>(digits - 1 - exponent), what);
}

const std::vector<std::string> kBendingFactors{"kn", "kt", "Rj"};

ResponseSurface fit_bending(const DesignTable& t) {
  FitOptions o;
  o.response_name = "sigma_c";
  return fit_response_surface(columns(t, {"kn_code", "kt_code", "Rj_code"}), column(t, "sigma_c_MPa"), kBendingFactors,
                              ModelKind::kQuadratic, o);
}

double standard_normal(std::mt19937_64& engine) {  // Box-Muller on the project's portable uniform
  const double u1 = 1.0 - uniform_unit(engine);   // (0, 1]
  const double u2 = uniform_unit(engine);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

// ---------------------------------------------------------------------------------------------------------
// Paper Table 4 -> eq. (printed in the text) and Table 5.

TEST(RsmPaper, BendingQuadraticReproducesPrintedEquation) {
  const DesignTable table = reference_table("bending_bbd_results_edem.csv");
  ASSERT_EQ(table.num_rows(), 17u);
  const ResponseSurface s = fit_bending(table);
  // sigma_c = 5.96 + 4.51 kn + 2.03 kt + 1.39 Rj + 2.13 kn kt + 1.25 kn Rj + 0.52 kt Rj
  //           - 0.4943 kn^2 - 1.38 kt^2 - 0.0543 Rj^2
  const std::vector<std::tuple<std::string, double, int>> printed{
      {"1", 5.96, 2},       {"kn", 4.51, 2},      {"kt", 2.03, 2},      {"Rj", 1.39, 2},
      {"kn*kt", 2.13, 2},   {"kn*Rj", 1.25, 2},   {"kt*Rj", 0.52, 2},   {"kn^2", -0.4943, 4},
      {"kt^2", -1.38, 2},   {"Rj^2", -0.0543, 4}};
  ASSERT_EQ(s.coefficients.size(), printed.size());
  for (const auto& [term, value, decimals] : printed) expect_rounds_to(s.coefficient(term).estimate, value, decimals, term);
  EXPECT_EQ(s.n, 17);
  EXPECT_EQ(s.dof_residual, 7);
}

TEST(RsmPaper, BendingAnovaReproducesTable5) {
  const DesignTable table = reference_table("bending_bbd_results_edem.csv");
  const ResponseSurface s = fit_bending(table);
  struct Printed {
    std::string source;
    double ss;
    int ss_decimals;
    int dof;
    double f;
    int f_decimals;
    double p;  // < 0: printed as '<0.0001'
  };
  const std::vector<Printed> rows{
      {"Model", 246.00, 2, 9, 50.07, 2, -1},    {"kn", 162.63, 2, 1, 297.91, 2, -1},
      {"kt", 32.89, 2, 1, 60.24, 2, 0.0001},    {"Rj", 15.54, 2, 1, 28.47, 2, 0.0011},
      {"kn*kt", 18.15, 2, 1, 33.24, 2, 0.0007}, {"kn*Rj", 6.28, 2, 1, 11.49, 2, 0.0116},
      {"kt*Rj", 1.08, 2, 1, 1.98, 2, 0.2021},   {"kn^2", 1.03, 2, 1, 1.88, 2, 0.2122},
      {"kt^2", 7.98, 2, 1, 14.62, 2, 0.0065},   {"Rj^2", 0.0124, 4, 1, 0.0227, 4, 0.8845}};
  for (const auto& r : rows) {
    const AnovaRow& a = s.anova_row(r.source);
    expect_rounds_to(a.sum_sq, r.ss, r.ss_decimals, r.source + " SS");
    EXPECT_EQ(a.dof, r.dof) << r.source;
    expect_rounds_to(a.f, r.f, r.f_decimals, r.source + " F");
    if (r.p < 0) {
      EXPECT_LT(a.p, 0.0001) << r.source;
    } else {
      expect_rounds_to(a.p, r.p, 4, r.source + " p");
    }
  }
  // F of a one-dof term is the square of its coefficient's t.
  for (const auto& c : s.coefficients)
    if (c.term != "1") {
      EXPECT_NEAR(s.anova_row(c.term).f, c.t * c.t, 1e-9 * c.t * c.t) << c.term;
    }

  const AnovaRow& residual = s.anova_row("Residual");
  expect_rounds_to(residual.sum_sq, 3.82, 2, "Residual SS");
  EXPECT_EQ(residual.dof, 7);
  expect_rounds_to(residual.mean_sq, 0.5459, 4, "Residual MS");
  const AnovaRow& pure = s.anova_row("Pure error");
  expect_rounds_to(pure.sum_sq, 0.0029, 4, "Pure error SS");
  EXPECT_EQ(pure.dof, 4);
  expect_rounds_to(pure.mean_sq, 0.0007, 4, "Pure error MS");

  // Lack of fit. The paper prints SS 3.82, DOF 3, 'F' 1.27 and p '<0.0001', and its text says p > 0.05.
  // These cannot all hold: 1.27 is the lack-of-fit MEAN SQUARE (3.8185 / 3 = 1.273), not F. The F test of
  // lack of fit against pure error is 1.2728 / 0.00073 = 1744 on (3, 4) dof, p ~ 1e-6 < 0.0001, so the
  // table's p is right and the text's 'p > 0.05, not significant' is wrong: the five centre runs (5.91-5.98)
  // are so tightly replicated that the quadratic's misfit is highly significant. We assert the consistent set.
  const AnovaRow& lof = s.anova_row("Lack of fit");
  expect_rounds_to(lof.sum_sq, 3.82, 2, "Lack of fit SS");
  EXPECT_EQ(lof.dof, 3);
  expect_rounds_to(lof.mean_sq, 1.27, 2, "Lack of fit MS (printed in the paper's F column)");
  EXPECT_NEAR(lof.f, 1743.6, 0.5);
  EXPECT_LT(lof.p, 0.0001);

  // Cor total: the paper prints 249.86, but its own Model + Residual is 246.00 + 3.82 = 249.82 and the
  // Table 4 responses give 249.8254 (-> 249.83). The printed 249.86 is off by 0.03; we assert the data's value.
  const AnovaRow& total = s.anova_row("Cor total");
  EXPECT_NEAR(total.sum_sq, 249.8254, 1e-4);
  EXPECT_EQ(total.dof, 16);
  EXPECT_GT(std::fabs(total.sum_sq - 249.86), 0.03);
  EXPECT_NEAR(s.anova_row("Model").sum_sq + residual.sum_sq, total.sum_sq, 1e-9);
  EXPECT_NEAR(lof.sum_sq + pure.sum_sq, residual.sum_sq, 1e-12);

  EXPECT_NEAR(s.r2, 246.004005 / 249.8254, 1e-6);
  EXPECT_NEAR(s.r2_adj, 1.0 - (3.821395 / 7) / (249.8254 / 16), 1e-6);
  EXPECT_GT(s.r2_pred, 0.0);
  EXPECT_LT(s.r2_pred, s.r2_adj);
}

TEST(RsmPaper, BendingCalibratedPointGives678) {
  const DesignTable table = reference_table("bending_bbd_results_edem.csv");
  const ResponseSurface s = fit_bending(table);
  const Eigen::Vector3d paper_point(0.598, -0.059, -0.700);
  // The paper's 6.78 MPa at its calibrated point comes from the printed (rounded) equation: 6.7791.
  const auto [a, b, c] = std::tuple{paper_point(0), paper_point(1), paper_point(2)};
  const double printed = 5.96 + 4.51 * a + 2.03 * b + 1.39 * c + 2.13 * a * b + 1.25 * a * c + 0.52 * b * c -
                         0.4943 * a * a - 1.38 * b * b - 0.0543 * c * c;
  expect_rounds_to(printed, 6.78, 2, "printed equation at the paper's calibrated point");
  EXPECT_NEAR(printed, 6.7791, 1e-4);
  // The unrounded least-squares surface gives 6.7709 (-> 6.77) there: the rounding of the printed
  // coefficients (mostly 5.96 for 5.956) moves the prediction by +0.008 MPa.
  EXPECT_NEAR(s.predict(paper_point), 6.7709, 1e-4);
}

// ---------------------------------------------------------------------------------------------------------
// Paper Tables 7-9 (shear, natural SI units).

struct ShearForm {
  std::string name;
  std::vector<std::string> terms;
};
const std::vector<std::string> kShearFactors{"sigma_max_Pa", "tau_max_Pa"};
ShearForm shear_form(const std::string& name, std::vector<std::string> t) { return {name, std::move(t)}; }

TEST(RsmPaper, ShearRegressionFormsReproduceTable8) {
  const DesignTable table = reference_table("shear_results_edem.csv");
  const Eigen::MatrixXd x = columns(table, kShearFactors);
  const Eigen::VectorXd y = column(table, "Fc_N");
  const std::string s = "sigma_max_Pa", t = "tau_max_Pa";
  struct Row {
    ShearForm form;
    double r2;
    int r2_decimals;
    double sse;
    int sse_sig;
    double r2_adj;
    int adj_decimals;
  };
  const std::vector<Row> rows{
      {shear_form("linear", {"1", s, t}), 0.9173, 4, 7.484, 4, 0.8898, 4},
      {shear_form("a+bx+cy+dxy+ex^2", {"1", s, t, s + "*" + t, s + "^2"}), 0.919, 3, 7.333, 4, 0.838, 3},
      {shear_form("a+bx+cy+dxy+ey^2", {"1", s, t, s + "*" + t, t + "^2"}), 0.9994, 4, 0.05749, 4, 0.9987, 4},
      {shear_form("quadratic", {"1", s, t, s + "*" + t, s + "^2", t + "^2"}), 0.9994, 4, 0.05003, 4, 0.9985, 4}};
  for (const auto& r : rows) {
    const ResponseSurface fit = fit_response_surface(x, y, kShearFactors, parse_terms(r.form.terms, kShearFactors));
    expect_rounds_to(fit.r2, r.r2, r.r2_decimals, r.form.name + " R^2");
    expect_rounds_to_sig(fit.sse, r.sse, r.sse_sig, r.form.name + " SSE");
    expect_rounds_to(fit.r2_adj, r.r2_adj, r.adj_decimals, r.form.name + " adjusted R^2");
  }

  // The interaction row a + bx + cy + dxy. The paper prints R^2 = -3.393e17, SSE = 3.072e19 (3.072e17 in the
  // text), adjusted R^2 = -5.428e17. A least-squares fit with an intercept has 0 <= R^2 <= 1 (it can always
  // do at least as well as the mean, SSE <= SST = 90.56), so those numbers are not a least-squares solution:
  // they are consistent with each other (1 - 3.072e19 / 90.56 = -3.39e17) but come from a solver that broke
  // down. In natural units the columns are 1, ~1e9 and ~1e18 in size: the raw model matrix has a condition
  // number ~3e19, beyond 1/eps = 4.5e15 of double precision, so a solver that does not scale the columns
  // (normal equations, unpivoted elimination) returns garbage. With unit-norm columns (our fit) it is ~35.
  const std::vector<std::string> interaction{"1", s, t, s + "*" + t};
  const std::vector<Term> terms = parse_terms(interaction, kShearFactors);
  const Eigen::MatrixXd raw = model_matrix(x, terms);
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(raw);
  const double raw_condition = svd.singularValues()(0) / svd.singularValues()(svd.singularValues().size() - 1);
  EXPECT_GT(raw_condition, 1e18) << "raw natural-unit interaction matrix";
  const ResponseSurface fit = fit_response_surface(x, y, kShearFactors, terms);
  EXPECT_LT(fit.condition_number, 100.0);
  EXPECT_GE(fit.r2, 0.0);
  EXPECT_LE(fit.r2, 1.0);
  EXPECT_NEAR(fit.r2, 0.918937, 1e-5);     // sane: the interaction adds almost nothing to the linear 0.9173
  EXPECT_NEAR(fit.sse, 7.340710, 1e-5);
  EXPECT_NEAR(fit.r2_adj, 0.870299, 1e-5);
  // The same model in rescaled units (GPa) must give the same fit: R^2 does not depend on the units.
  const ResponseSurface gpa = fit_response_surface(x / 1e9, y, kShearFactors, terms);
  EXPECT_NEAR(gpa.r2, fit.r2, 1e-12);
  EXPECT_NEAR(gpa.coefficient(s + "*" + t).estimate * 1e-18, fit.coefficient(s + "*" + t).estimate,
              1e-9 * std::fabs(fit.coefficient(s + "*" + t).estimate));
}

TEST(RsmPaper, ShearQuadraticReproducesPrintedCoefficients) {
  const DesignTable table = reference_table("shear_results_edem.csv");
  const ResponseSurface fit = fit_response_surface(columns(table, kShearFactors), column(table, "Fc_N"), kShearFactors,
                                                   ModelKind::kQuadratic);
  // Fc = 2.241 + 6.562e-11 s + 3.642e-9 t + 3.178e-20 s t - 1.617e-20 s^2 - 3.824e-19 t^2 (natural SI units):
  // reproducible to every printed digit once the columns are scaled (the raw condition number is ~1e20).
  expect_rounds_to_sig(fit.coefficient("1").estimate, 2.241, 4, "intercept");
  expect_rounds_to_sig(fit.coefficient("sigma_max_Pa").estimate, 6.562e-11, 4, "s");
  expect_rounds_to_sig(fit.coefficient("tau_max_Pa").estimate, 3.642e-9, 4, "t");
  expect_rounds_to_sig(fit.coefficient("sigma_max_Pa*tau_max_Pa").estimate, 3.178e-20, 4, "s t");
  expect_rounds_to_sig(fit.coefficient("sigma_max_Pa^2").estimate, -1.617e-20, 4, "s^2");
  expect_rounds_to_sig(fit.coefficient("tau_max_Pa^2").estimate, -3.824e-19, 4, "t^2");
  // At the calibrated point (sigma_max 5.937e8 Pa, tau_max 2.354e9 Pa) the paper quotes 8.772 N.
  expect_rounds_to(fit.predict(Eigen::Vector2d(5.937e8, 2.354e9)), 8.772, 3, "shear force at the calibrated point");
  // No replicated runs in the 3x3 design: no lack-of-fit rows, and the fit says why.
  EXPECT_THROW(fit.anova_row("Lack of fit"), RsmError);
  ASSERT_FALSE(fit.notes.empty());
  EXPECT_NE(fit.notes.front().find("no replicated"), std::string::npos);
}

TEST(RsmPaper, ShearMainEffectsAnovaReproducesTable9) {
  // Table 9 treats sigma_max and tau_max as 3-level categorical factors (2 dof each). On a 3x3 grid that is
  // the model 1 + A + A^2 + B + B^2 in coded levels (piecewise coding of Table 6, where 0 is not the midpoint);
  // in a balanced grid A and A^2 are orthogonal, so each factor's SS is SS(A) + SS(A^2). The paper's
  // 'Pure error' (0.19378, 4 dof) is really the residual (the A x B interaction): the design has no replicates.
  const DesignTable table = reference_table("shear_results_edem.csv");
  const DesignTable levels = reference_table("shear_levels.csv");
  const std::vector<Factor> factors = factors_from_levels_table(levels);
  ASSERT_EQ(factors.size(), 2u);
  const Eigen::MatrixXd coded = to_coded(factors, columns(table, kShearFactors));
  const std::vector<std::string> names{"S", "T"};
  const ResponseSurface fit =
      fit_response_surface(coded, column(table, "Fc_N"), names, parse_terms({"1", "S", "S^2", "T", "T^2"}, names));
  const double ss_sigma = fit.anova_row("S").sum_sq + fit.anova_row("S^2").sum_sq;
  const double ss_tau = fit.anova_row("T").sum_sq + fit.anova_row("T^2").sum_sq;
  const AnovaRow& residual = fit.anova_row("Residual");
  expect_rounds_to(fit.anova_row("Model").sum_sq, 90.3616, 4, "Model SS");
  // Printed 0.1301; the data give 0.130156 (-> 0.1302): the paper truncated here instead of rounding.
  EXPECT_NEAR(ss_sigma, 0.1301, 1e-4);
  EXPECT_NEAR(ss_sigma, 0.130156, 1e-6);
  expect_rounds_to(ss_tau, 90.2315, 4, "tau_max SS");
  expect_rounds_to(residual.sum_sq, 0.19378, 5, "'Pure error' (residual) SS");
  EXPECT_EQ(residual.dof, 4);
  expect_rounds_to(fit.anova_row("Cor total").sum_sq, 90.5554, 4, "Cor total SS");
  expect_rounds_to(fit.anova_row("Model").f, 466.3158, 4, "Model F");
  const double f_sigma = (ss_sigma / 2) / residual.mean_sq;
  const double f_tau = (ss_tau / 2) / residual.mean_sq;
  expect_rounds_to(f_sigma, 1.3433, 4, "sigma_max F");
  // Printed 931.2888; the data give 931.2883 (a 5e-7 relative difference, presumably rounded intermediates).
  EXPECT_NEAR(f_tau, 931.2888, 1e-3);
  // P(F(2, 4) > f) = (1 + f / 2)^-2 in closed form. The exact F 1.343349 gives p = 0.357846 (-> 0.3578); the
  // printed 0.3579 is what the rounded F 1.3433 gives (0.357856): the paper rounded F before computing p.
  EXPECT_NEAR(std::pow(1.0 + f_sigma / 2.0, -2.0), 0.357846, 1e-6);
  expect_rounds_to(std::pow(1.0 + 1.3433 / 2.0, -2.0), 0.3579, 4, "p of the printed F");
  EXPECT_NEAR(std::pow(1.0 + f_sigma / 2.0, -2.0), 0.3579, 1e-4);
}

// ---------------------------------------------------------------------------------------------------------
// Synthetic data with known coefficients.

struct Synthetic {
  Eigen::MatrixXd x;
  Eigen::VectorXd y;
};
const std::vector<std::string> kAbc{"A", "B", "C"};
// Quadratic in the order of model_terms(kQuadratic, 3): 1, A, B, C, AB, AC, BC, A^2, B^2, C^2.
const Eigen::VectorXd& true_beta() {
  static const Eigen::VectorXd b = (Eigen::VectorXd(10) << 3.0, 1.5, -2.0, 0.7, 0.9, -0.4, 0.25, -1.1, 0.6, 0.3).finished();
  return b;
}
constexpr double kNoiseSd = 0.2;

Synthetic synthetic_data(std::uint64_t seed) {
  const Eigen::MatrixXd base = full_factorial({3, 3, 3});
  Synthetic d{Eigen::MatrixXd(2 * base.rows(), 3), Eigen::VectorXd(2 * base.rows())};
  d.x << base, base;  // two replicates: gives pure error
  const Eigen::MatrixXd xm = model_matrix(d.x, model_terms(ModelKind::kQuadratic, 3));
  std::mt19937_64 engine(seed);
  d.y = xm * true_beta();
  for (Eigen::Index i = 0; i < d.y.size(); ++i) d.y(i) += kNoiseSd * standard_normal(engine);
  return d;
}

TEST(RsmSynthetic, NoisyQuadraticCoefficientsInsideTheirIntervals) {
  const Synthetic d = synthetic_data(20240611);
  const ResponseSurface s = fit_response_surface(d.x, d.y, kAbc, ModelKind::kQuadratic);
  ASSERT_EQ(s.coefficients.size(), 10u);
  for (std::size_t j = 0; j < 10; ++j) {
    const Coefficient& c = s.coefficients[j];
    const double truth = true_beta()(static_cast<Eigen::Index>(j));
    EXPECT_LE(c.ci_low, truth) << c.term;
    EXPECT_GE(c.ci_high, truth) << c.term;
    EXPECT_LT(c.ci_high - c.ci_low, 0.5) << c.term << ": interval too wide to be a real check";
  }
  EXPECT_NEAR(s.rmse, kNoiseSd, 0.07);
  // The model is right, so lack of fit should not be significant.
  EXPECT_GT(s.anova_row("Lack of fit").p, 0.01);
  EXPECT_EQ(s.anova_row("Pure error").dof, 27);
  EXPECT_EQ(s.anova_row("Lack of fit").dof, 17);
}

TEST(RsmSynthetic, IntervalsHaveTheirNominalCoverage) {
  // Over many noise draws each 95 % interval must contain the truth about 95 % of the time: this checks the
  // standard errors and the t quantile, not just one lucky seed. 400 draws: SD of the rate is 0.011.
  constexpr int kDraws = 400;
  std::vector<int> hits(10, 0);
  for (int draw = 0; draw < kDraws; ++draw) {
    const Synthetic d = synthetic_data(1000 + static_cast<std::uint64_t>(draw));
    const ResponseSurface s = fit_response_surface(d.x, d.y, kAbc, ModelKind::kQuadratic);
    for (std::size_t j = 0; j < 10; ++j) {
      const double truth = true_beta()(static_cast<Eigen::Index>(j));
      hits[j] += (s.coefficients[j].ci_low <= truth && truth <= s.coefficients[j].ci_high) ? 1 : 0;
    }
  }
  for (std::size_t j = 0; j < 10; ++j) {
    const double rate = static_cast<double>(hits[j]) / kDraws;
    EXPECT_NEAR(rate, 0.95, 0.045) << "coefficient " << j;
  }
}

TEST(RsmSynthetic, PartialSumsOfSquaresAreDropOneDifferences) {
  const Synthetic d = synthetic_data(7);
  const std::vector<Term> full = model_terms(ModelKind::kQuadratic, 3);
  const ResponseSurface s = fit_response_surface(d.x, d.y, kAbc, full);
  for (std::size_t j = 1; j < full.size(); ++j) {
    std::vector<Term> reduced = full;
    reduced.erase(reduced.begin() + static_cast<std::ptrdiff_t>(j));
    const ResponseSurface r = fit_response_surface(d.x, d.y, kAbc, reduced);
    const std::string name = full[j].name(kAbc);
    EXPECT_NEAR(s.anova_row(name).sum_sq, r.sse - s.sse, 1e-9 * s.sst) << name;
  }
}

TEST(RsmSynthetic, PressEqualsLeaveOneOutRefits) {
  const Synthetic d = synthetic_data(11);
  const ResponseSurface s = fit_response_surface(d.x, d.y, kAbc, ModelKind::kQuadratic);
  double press = 0.0;
  const Eigen::Index n = d.x.rows();
  for (Eigen::Index i = 0; i < n; ++i) {
    Eigen::MatrixXd xi(n - 1, 3);
    Eigen::VectorXd yi(n - 1);
    for (Eigen::Index r = 0, k = 0; r < n; ++r)
      if (r != i) {
        xi.row(k) = d.x.row(r);
        yi(k++) = d.y(r);
      }
    const ResponseSurface loo = fit_response_surface(xi, yi, kAbc, ModelKind::kQuadratic);
    press += std::pow(d.y(i) - loo.predict(Eigen::VectorXd(d.x.row(i).transpose())), 2);
  }
  EXPECT_NEAR(s.press, press, 1e-9 * press);
  EXPECT_NEAR(s.r2_pred, 1.0 - press / s.sst, 1e-12);
  EXPECT_NEAR(s.leverage.sum(), 10.0, 1e-9);  // trace of the hat matrix = number of terms
}

TEST(RsmSynthetic, RankDeficiencyIsReportedWithTheAliasedTerms) {
  // A two-level factorial cannot separate A^2 from the intercept (A^2 = 1 on every run).
  const Eigen::MatrixXd x = full_factorial({2, 2, 2});
  const Eigen::VectorXd y = Eigen::VectorXd::LinSpaced(8, 1.0, 8.0);
  try {
    fit_response_surface(x, y, kAbc, ModelKind::kQuadratic);
    FAIL() << "expected RankDeficientError";
  } catch (const RankDeficientError& e) {
    EXPECT_EQ(e.rank(), 7);
    EXPECT_EQ(e.aliased_terms().size(), 3u);
    const std::string msg = e.what();
    EXPECT_NE(msg.find("rank deficient"), std::string::npos) << msg;
    EXPECT_NE(msg.find("^2"), std::string::npos) << msg;
    EXPECT_NE(msg.find("fewer runs than terms"), std::string::npos) << msg;
  }
  // The interaction model fits it exactly (8 runs, 7 terms) without complaint.
  EXPECT_NO_THROW(fit_response_surface(x, y, kAbc, ModelKind::kInteraction));
}

TEST(RsmSynthetic, TermNamesAndParsing) {
  const std::vector<std::string> names{"kn", "kt"};
  const std::vector<Term> q = model_terms(ModelKind::kQuadratic, 2);
  std::vector<std::string> got;
  for (const auto& t : q) got.push_back(t.name(names));
  EXPECT_EQ(got, (std::vector<std::string>{"1", "kn", "kt", "kn*kt", "kn^2", "kt^2"}));
  EXPECT_EQ(parse_term("kn*kn", names), parse_term("kn^2", names));
  EXPECT_EQ(parse_term(" kt * kn ", names).name(names), "kn*kt");
  try {
    parse_term("kn*Rj", names);
    FAIL();
  } catch (const RsmError& e) {
    EXPECT_NE(std::string(e.what()).find("valid factors: kn, kt"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_terms({"1", "kn", "kn^1"}, names), RsmError);  // duplicate term
  EXPECT_THROW(parse_model_kind("cubic"), RsmError);
  const Eigen::MatrixXd x = full_factorial({3, 3});
  EXPECT_THROW(fit_response_surface(x, Eigen::VectorXd::Ones(9), names, parse_terms({"kn", "kt"}, names)), RsmError)
      << "a model without intercept must be refused";
}

TEST(RsmSynthetic, JsonHasTheDocumentedShape) {
  const Synthetic d = synthetic_data(3);
  const ResponseSurface s = fit_response_surface(d.x, d.y, kAbc, ModelKind::kQuadratic);
  const nlohmann::ordered_json j = s.to_json();
  for (const char* key : {"model", "coefficients", "anova", "r2", "r2_adj", "r2_pred", "sse", "n"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["model"], "quadratic");
  EXPECT_EQ(j["n"], 54);
  for (const char* term : {"1", "A", "B", "C", "A*B", "A*C", "B*C", "A^2", "B^2", "C^2"})
    EXPECT_TRUE(j["coefficients"].contains(term)) << term;
  EXPECT_NEAR(j["coefficients"]["A*B"]["estimate"].get<double>(), s.coefficient("A*B").estimate, 0.0);
  EXPECT_EQ(j["anova"].back()["source"], "Cor total");
  EXPECT_TRUE(j["anova"].back()["F"].is_null());
  const nlohmann::json sorted = j;  // converts to the ordinary (sorted) json type
  EXPECT_EQ(sorted["sse"].get<double>(), s.sse);
  std::ostringstream text;
  print_response_surface(text, s);
  EXPECT_NE(text.str().find("Lack of fit"), std::string::npos);
  EXPECT_NE(text.str().find("A^2"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------------------
// Optimisation.

TEST(Optimize, BoundedMinimiserFindsKnownOptimumInNaturalUnits) {
  // Minimum at kn = 3e11 N/m^3, Rj = 2e-4 m: the ranges differ by 15 orders of magnitude.
  const Objective f = [](const std::vector<double>& x) {
    const double a = (x[0] - 3e11) / 1e11, b = (x[1] - 2e-4) / 1e-5;
    return a * a + 2.0 * b * b + 0.5 * a * b + 1.0;
  };
  MinimizeOptions o;
  o.max_evaluations = 400;
  const MinimizeResult r = minimize_bounded(f, {5e9, 1.55e-4}, {9e11, 2.15e-4}, {4.5e11, 1.85e-4}, o);
  EXPECT_NEAR(r.x[0], 3e11, 3e11 * 1e-5);
  EXPECT_NEAR(r.x[1], 2e-4, 2e-4 * 1e-5);
  EXPECT_NEAR(r.f, 1.0, 1e-9);
  EXPECT_LE(r.evaluations, 400);
  EXPECT_EQ(static_cast<int>(r.history.size()), r.evaluations);
}

TEST(Optimize, BoundedMinimiserRespectsBoundsAndBudget) {
  int calls = 0;
  const Objective f = [&calls](const std::vector<double>& x) {
    ++calls;
    return (x[0] - 2.0) * (x[0] - 2.0) + (x[1] + 3.0) * (x[1] + 3.0);
  };
  const MinimizeResult r = minimize_bounded(f, {-1, -1}, {1, 1}, {0, 0});
  EXPECT_NEAR(r.x[0], 1.0, 1e-6);  // the constrained optimum is the corner (1, -1)
  EXPECT_NEAR(r.x[1], -1.0, 1e-6);
  calls = 0;
  MinimizeOptions tiny;
  tiny.max_evaluations = 7;
  tiny.x_tolerance = 1e-14;
  const MinimizeResult b = minimize_bounded(f, {-1, -1}, {1, 1}, {0, 0}, tiny);
  EXPECT_EQ(calls, 7);
  EXPECT_EQ(b.evaluations, 7);
  EXPECT_TRUE(b.budget_exhausted);
  EXPECT_THROW(minimize_bounded(f, {-1, -1}, {1, 1}, {2, 0}), std::invalid_argument);  // x0 outside
}

TEST(Optimize, DirectFindsTheGlobalMinimumDeterministically) {
  // A local minimum near x = -0.31 (f ~ -0.64) and the global one near x = 0.94 (f ~ -1.5).
  const Objective f = [](const std::vector<double>& x) { return std::sin(5.0 * x[0]) * (1.0 + x[0]) + 0.5 * x[0] * x[0]; };
  MinimizeOptions o;
  o.algorithm = DerivativeFreeAlgorithm::kDirectL;
  o.max_evaluations = 300;
  const MinimizeResult a = minimize_bounded(f, {-1}, {1}, {0}, o);
  const MinimizeResult b = minimize_bounded(f, {-1}, {1}, {0}, o);
  double best = 1e300, best_x = 0.0;
  for (int i = 0; i <= 200000; ++i) {  // brute force reference
    const double x = -1.0 + 2.0 * i / 200000.0;
    if (f({x}) < best) best = f({x}), best_x = x;
  }
  EXPECT_NEAR(a.x[0], best_x, 1e-3);
  EXPECT_NEAR(a.f, best, 1e-6);
  EXPECT_EQ(a.x, b.x);
}

TEST(Optimize, ObjectiveErrorsPropagate) {
  struct SimulatorFailed : std::runtime_error {
    SimulatorFailed() : std::runtime_error("simulator failed") {}
  };
  EXPECT_THROW(minimize_bounded([](const std::vector<double>&) -> double { throw SimulatorFailed(); }, {0}, {1}, {0.5}),
               SimulatorFailed);
  try {
    minimize_bounded([](const std::vector<double>&) { return std::nan(""); }, {0, 0}, {1, 1}, {0.5, 0.5});
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("at x = (0.5, 0.5)"), std::string::npos) << e.what();
  }
}

ResponseSurface exact_surface(const std::vector<std::string>& names, const std::vector<std::string>& terms,
                              const std::function<double(const Eigen::VectorXd&)>& f) {
  const Eigen::MatrixXd x = full_factorial(std::vector<int>(names.size(), 3));
  Eigen::VectorXd y(x.rows());
  for (Eigen::Index i = 0; i < x.rows(); ++i) y(i) = f(x.row(i).transpose());
  return fit_response_surface(x, y, names, parse_terms(terms, names));
}

TEST(Optimize, TargetOnAContourReturnsThePointNearestTheCentre) {
  const ResponseSurface s = exact_surface({"x", "y"}, {"1", "x", "y"}, [](const Eigen::VectorXd& v) { return v(0) + v(1); });
  const TargetSearchResult r = minimize_relative_error(s, 1.0);
  EXPECT_TRUE(r.target_met);
  EXPECT_TRUE(r.set_valued) << r.note;
  EXPECT_NEAR(r.x[0], 0.5, 1e-6);  // nearest point of the line x + y = 1 to the origin
  EXPECT_NEAR(r.x[1], 0.5, 1e-6);
  EXPECT_NEAR(r.distance_to_centre, std::sqrt(0.5), 1e-6);
  EXPECT_LT(r.relative_error, 1e-9);
  // Out of range: f <= 2 on the box, the best is the corner (1, 1) with error 0.6.
  const TargetSearchResult far = minimize_relative_error(s, 5.0);
  EXPECT_FALSE(far.target_met);
  EXPECT_FALSE(far.set_valued);
  EXPECT_NEAR(far.x[0], 1.0, 1e-6);
  EXPECT_NEAR(far.x[1], 1.0, 1e-6);
  EXPECT_NEAR(far.relative_error, 0.6, 1e-6);
  EXPECT_NE(far.note.find("outside"), std::string::npos);
}

TEST(Optimize, OneFactorTargetIsAnIsolatedPoint) {
  const ResponseSurface s = exact_surface({"x"}, {"1", "x"}, [](const Eigen::VectorXd& v) { return 1.0 + v(0); });
  const TargetSearchResult r = minimize_relative_error(s, 1.5);
  EXPECT_TRUE(r.target_met);
  EXPECT_FALSE(r.set_valued);
  EXPECT_NEAR(r.x[0], 0.5, 1e-7);
}

TEST(Optimize, BendingSurfaceMeetsTheMeasured675MPa) {
  const DesignTable table = reference_table("bending_bbd_results_edem.csv");
  const ResponseSurface s = fit_bending(table);
  const TargetSearchResult r = minimize_relative_error(s, 6.75);  // mean sigma_c of Table 1
  EXPECT_TRUE(r.target_met) << r.note;
  EXPECT_TRUE(r.set_valued) << r.note;
  EXPECT_LT(r.relative_error, 1e-9);
  EXPECT_NEAR(r.value, 6.75, 1e-8);
  for (double xi : r.x) {
    EXPECT_GE(xi, -1.0);
    EXPECT_LE(xi, 1.0);
  }
  // Nearest point of the contour to the centre: the offset from the centre is parallel to the gradient.
  const Eigen::Vector3d x(r.x[0], r.x[1], r.x[2]);
  const Eigen::Vector3d g = s.gradient(x);
  EXPECT_NEAR(x.normalized().dot(g.normalized()), 1.0, 1e-6);
  // It is much nearer the centre than the paper's calibrated point, which is also (almost) on the contour.
  const Eigen::Vector3d paper(0.598, -0.059, -0.700);
  EXPECT_LT(r.distance_to_centre, paper.norm());
  // The paper's point is 0.3 % off the target on the fitted surface (6.771 vs 6.75; 0.43 % with the
  // printed equation's 6.779): near the contour but not on it.
  EXPECT_NEAR(relative_error(s.predict(paper), 6.75), 0.0031, 2e-4);
}

// ---------------------------------------------------------------------------------------------------------
// The `rsm` command.

class RsmCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("stalklab_rsm_cli_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    const auto path = dir_ / name;
    std::ofstream(path) << text;
    return path.string();
  }
  // 3^2 grid of y = 2 + A - B + 0.5 A B + 0.25 A^2 with comment lines and blank lines in between.
  std::string grid_csv() {
    std::string text = "# synthetic grid\n\nA,B,y\n";
    for (int a = -1; a <= 1; ++a)
      for (int b = -1; b <= 1; ++b) {
        text += "# run " + std::to_string(a) + " " + std::to_string(b) + "\n";
        text += std::to_string(a) + "," + std::to_string(b) + "," +
                std::to_string(2.0 + a - b + 0.5 * a * b + 0.25 * a * a + 0.01 * ((a + 2 * b) % 3)) + "\n";
      }
    return write("grid.csv", text);
  }
  std::filesystem::path dir_;
};

TEST_F(RsmCli, JsonOutputHasAllKeys) {
  RsmCliOptions o{grid_csv(), "y", {"A", "B"}, "quadratic", true};
  std::ostringstream out, err;
  ASSERT_EQ(run_rsm(o, out, err), kRsmExitOk) << err.str();
  const nlohmann::json j = nlohmann::json::parse(out.str());
  for (const char* key : {"model", "coefficients", "anova", "r2", "r2_adj", "r2_pred", "sse", "n"})
    EXPECT_TRUE(j.contains(key)) << key;
  for (const char* term : {"1", "A", "B", "A*B", "A^2", "B^2"}) EXPECT_TRUE(j["coefficients"].contains(term)) << term;
  EXPECT_EQ(j["n"], 9);  // the comment lines were skipped, not read as runs
  EXPECT_EQ(j["model"], "quadratic");
  EXPECT_NEAR(j["coefficients"]["A*B"]["estimate"].get<double>(), 0.5, 0.02);
}

TEST_F(RsmCli, TextOutputOnThePaperTable) {
  const DesignTable table = reference_table("bending_bbd_results_edem.csv");
  RsmCliOptions o{reference_table_path("bending_bbd_results_edem.csv").string(), "sigma_c_MPa",
                  {"kn_code", "kt_code", "Rj_code"}, "quadratic", false};
  std::ostringstream out, err;
  ASSERT_EQ(run_rsm(o, out, err), kRsmExitOk) << err.str();
  for (const char* want : {"kn_code*kt_code", "Lack of fit", "Pure error", "Cor total", "R^2"})
    EXPECT_NE(out.str().find(want), std::string::npos) << want << "\n" << out.str();
}

TEST_F(RsmCli, UnknownColumnNamesItAndListsValidOnes) {
  const std::string file = grid_csv();
  std::ostringstream out, err;
  RsmCliOptions bad_factor{file, "y", {"A", "Q"}, "linear", false};
  EXPECT_EQ(run_rsm(bad_factor, out, err), kRsmExitBadInput);
  EXPECT_NE(err.str().find("'Q'"), std::string::npos) << err.str();
  EXPECT_NE(err.str().find("valid columns: A, B, y"), std::string::npos) << err.str();
  EXPECT_NE(err.str().find(file), std::string::npos) << err.str();
  EXPECT_TRUE(out.str().empty());

  std::ostringstream err2;
  RsmCliOptions bad_response{file, "sigma", {"A", "B"}, "linear", false};
  EXPECT_EQ(run_rsm(bad_response, out, err2), kRsmExitBadInput);
  EXPECT_NE(err2.str().find("--response"), std::string::npos) << err2.str();
  EXPECT_NE(err2.str().find("'sigma'"), std::string::npos) << err2.str();

  std::ostringstream err3;
  RsmCliOptions bad_model{file, "y", {"A", "B"}, "cubic", false};
  EXPECT_EQ(run_rsm(bad_model, out, err3), kRsmExitBadInput);
  EXPECT_NE(err3.str().find("valid: linear, interaction, quadratic"), std::string::npos) << err3.str();
}

TEST_F(RsmCli, BadFilesAreReportedWithTheirLine) {
  std::ostringstream out, err;
  const std::string cell = write("cell.csv", "# c\nA,B,y\n1,2,3\n1,x,3\n");
  EXPECT_EQ(run_rsm({cell, "y", {"A", "B"}, "linear", false}, out, err), kRsmExitBadInput);
  EXPECT_NE(err.str().find(cell + ":4:"), std::string::npos) << err.str();
  EXPECT_NE(err.str().find("column 'B'"), std::string::npos) << err.str();

  std::ostringstream err2;
  EXPECT_EQ(run_rsm({(dir_ / "missing.csv").string(), "y", {"A"}, "linear", false}, out, err2), kRsmExitBadInput);
  EXPECT_NE(err2.str().find("missing.csv"), std::string::npos) << err2.str();

  // Too few distinct settings for the model: the rank deficiency is a bad-input message, not garbage output.
  std::ostringstream err3;
  const std::string few = write("few.csv", "A,B,y\n-1,-1,1\n1,-1,2\n-1,1,3\n1,1,4\n");
  EXPECT_EQ(run_rsm({few, "y", {"A", "B"}, "quadratic", false}, out, err3), kRsmExitBadInput);
  EXPECT_NE(err3.str().find("rank deficient"), std::string::npos) << err3.str();
}

}  // namespace
}  // namespace stalklab::lab
