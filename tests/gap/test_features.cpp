// Curve features against closed forms: a bilinear curve with a quadratic toe and linear softening (toe shift,
// slope, F_max, peak travel, phases, trapezoid energies), secondary bumps of known prominence, AR(1) noise of
// known variance and correlation, the Euler–Bernoulli modulus, and the degenerate curves that are refused.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "gap/features.h"

namespace stalklab::gap {
namespace {

constexpr double kMm = 1e-3;  // [m]

// The synthetic bending curve, in mm and N: a quadratic toe c x^2 up to toe_end joined with equal slope to the
// elastic line k1 (x - x_i), so x_i = toe_end / 2 (c = k1 / (2 toe_end)); a second line of slope k2 from the
// yield force to the peak; then linear softening to zero.
struct BilinearCurve {
  double toe_end = 0.4;   // [mm]
  double k1 = 20.0;       // [N/mm]
  double f_yield = 42.0;  // [N], above 60 % of F_max: the elastic band lies on the first line
  double k2 = 5.0;        // [N/mm]
  double x_peak = 3.5;    // [mm]
  double k_soft = 30.0;   // [N/mm]

  double c() const { return k1 / (2.0 * toe_end); }
  double intercept() const { return toe_end / 2.0; }
  double x_yield() const { return intercept() + f_yield / k1; }
  double f_max() const { return f_yield + k2 * (x_peak - x_yield()); }
  double x_end() const { return x_peak + f_max() / k_soft; }
  double force(double x) const {
    if (x < toe_end) return c() * x * x;
    if (x < x_yield()) return k1 * (x - intercept());
    if (x < x_peak) return f_yield + k2 * (x - x_yield());
    return std::max(0.0, f_max() - k_soft * (x - x_peak));
  }
  // [N mm] from the corrected zero (x = x_i) to the peak, and from the peak to the end.
  double pre_peak_energy() const {
    const double xi = intercept(), xt = toe_end, xy = x_yield();
    return c() / 3.0 * (xt * xt * xt - xi * xi * xi) + 0.5 * k1 * ((xy - xi) * (xy - xi) - (xt - xi) * (xt - xi)) +
           f_yield * (x_peak - xy) + 0.5 * k2 * (x_peak - xy) * (x_peak - xy);
  }
  double post_peak_energy() const { return 0.5 * f_max() * (x_end() - x_peak); }

  Curve sample(double step_mm) const {
    Curve curve;
    curve.source = "bilinear";
    const int n = static_cast<int>(std::lround(x_end() / step_mm));
    for (int i = 0; i <= n; ++i) {
      const double x = i * step_mm;
      curve.displacement.push_back(x * kMm);
      curve.force.push_back(force(x));
    }
    return curve;
  }
};

std::size_t index_at(const Curve& c, double x_mm) {
  std::size_t i = 0;
  while (i + 1 < c.displacement.size() && c.displacement[i] < x_mm * kMm) ++i;
  return i;
}

TEST(GapFeatures, BilinearCurveWithToeMatchesItsClosedForms) {
  const BilinearCurve shape;
  const Curve curve = shape.sample(0.005);
  const CurveFeatures f = extract_features(curve);

  EXPECT_NEAR(f.toe_shift, shape.intercept() * kMm, 1e-12);  // 0.2 mm
  EXPECT_NEAR(f.stiffness, shape.k1 / kMm, 1e-6);            // 20 N/mm
  EXPECT_LT(f.stiffness_se, 1e-9 * f.stiffness);             // no noise
  EXPECT_NEAR(f.f_max, shape.f_max(), 1e-9);                 // 48 N
  EXPECT_NEAR(f.displacement_at_peak, (shape.x_peak - shape.intercept()) * kMm, 1e-12);  // 3.3 mm
  // Trapezoid rule: exact on the lines; on the toe's parabola its error is exactly h^2/12 (F'(b) - F'(a))
  // (Euler-Maclaurin, F has no third derivative there), over the toe from the corrected zero x_i to toe_end.
  const double h = 0.005;  // [mm]
  const double trapezoid_excess = h * h / 12.0 * 2.0 * shape.c() * (shape.toe_end - shape.intercept());
  EXPECT_NEAR(f.pre_peak_energy, (shape.pre_peak_energy() + trapezoid_excess) * kMm, 1e-12);
  EXPECT_NEAR(f.post_peak_energy, shape.post_peak_energy() * kMm, 1e-12);
  EXPECT_EQ(f.secondary_count, 0);
  EXPECT_EQ(f.secondary_peak, 0.0);
  EXPECT_LT(f.noise_sd, 0.05);  // only the kink at the yield leaves residuals about the local lines

  // Corrected displacements, the force unchanged.
  ASSERT_EQ(f.displacement.size(), curve.displacement.size());
  EXPECT_NEAR(f.displacement.back(), (shape.x_end() - shape.intercept()) * kMm, 1e-12);
  EXPECT_EQ(f.force, curve.force);

  // Phases: the elastic window lies in the band 10-60 % of F_max on the first line, a quarter of its points.
  const Segmentation& s = f.segments;
  const std::size_t band_begin = index_at(curve, shape.intercept() + 0.1 * shape.f_max() / shape.k1);
  const std::size_t band_end = index_at(curve, shape.intercept() + 0.6 * shape.f_max() / shape.k1);
  EXPECT_GE(s.elastic_begin, band_begin);
  EXPECT_LE(s.elastic_end, band_end + 1);
  EXPECT_NEAR(static_cast<double>(s.elastic_end - s.elastic_begin), 0.25 * (band_end - band_begin), 1.5);
  EXPECT_EQ(s.peak_index, index_at(curve, shape.x_peak));
  EXPECT_NEAR(static_cast<double>(s.toe_end), static_cast<double>(index_at(curve, shape.intercept())), 1.0);
  EXPECT_EQ(s.phase_of(index_at(curve, 0.1)), Phase::kToe);
  EXPECT_EQ(s.phase_of(index_at(curve, 0.3)), Phase::kElastic);  // below the window: the rise is elastic
  EXPECT_EQ(s.phase_of(index_at(curve, 1.0)), Phase::kElastic);
  EXPECT_EQ(s.phase_of(index_at(curve, 2.8)), Phase::kPrePeak);
  EXPECT_EQ(s.phase_of(index_at(curve, 3.1)), Phase::kPeak);  // F >= 95 % of F_max from 3.02 to 3.58 mm
  EXPECT_EQ(s.phase_of(index_at(curve, 3.55)), Phase::kPeak);
  EXPECT_EQ(s.phase_of(index_at(curve, 3.7)), Phase::kPostPeak);
  EXPECT_STREQ(to_string(Phase::kPrePeak), "pre-peak");
  EXPECT_STREQ(to_string(Phase::kPostPeak), "post-peak");
}

TEST(GapFeatures, CurveThatStartsLoadedKeepsItsDisplacements) {
  Curve c;
  c.source = "preloaded";
  for (int i = 0; i <= 100; ++i) {
    const double x = 0.01 * i;  // [mm]
    c.displacement.push_back(x * kMm);
    c.force.push_back(x <= 0.8 ? 5.0 + 20.0 * x : 21.0 - 50.0 * (x - 0.8));
  }
  const CurveFeatures f = extract_features(c);
  EXPECT_EQ(f.toe_shift, 0.0);  // the line meets F = 0 at -0.25 mm, before the curve's origin
  EXPECT_EQ(f.segments.toe_end, 0u);
  EXPECT_NEAR(f.stiffness, 20.0 / kMm, 1e-6);
  // Energy up to the peak: the trapezoid (5 + 21) / 2 * 0.8 N mm.
  EXPECT_NEAR(f.pre_peak_energy, 0.5 * (5.0 + 21.0) * 0.8 * kMm, 1e-12);
}

// A peak of 50 N at 2 mm, softening to a 10 N plateau from 3 mm to 6 mm, with Gaussian bumps on the plateau.
Curve plateau_with_bumps(const std::vector<std::pair<double, double>>& bumps /* centre [mm], height [N] */) {
  Curve c;
  c.source = "bumps";
  constexpr double kWidth = 0.08;  // [mm] Gaussian sigma
  for (int i = 0; i <= 1200; ++i) {
    const double x = 0.005 * i;  // [mm]
    double f = x < 2.0 ? 25.0 * x : std::max(10.0, 50.0 - 40.0 * (x - 2.0));
    for (const auto& [centre, height] : bumps) f += height * std::exp(-0.5 * std::pow((x - centre) / kWidth, 2));
    c.displacement.push_back(x * kMm);
    c.force.push_back(f);
  }
  return c;
}

TEST(GapFeatures, SecondaryPeakIsFoundByItsProminence) {
  // An 8 N bump on the plateau: prominence 8 N (the plateau on both sides), above 10 % of F_max = 5 N.
  const CurveFeatures big = extract_features(plateau_with_bumps({{4.5, 8.0}}));
  EXPECT_EQ(big.secondary_count, 1);
  EXPECT_NEAR(big.secondary_peak, 18.0, 1e-9);
  EXPECT_NEAR(big.secondary_prominence, 8.0, 1e-9);
  EXPECT_NEAR(big.secondary_displacement, 4.5 * kMm, 1e-12);  // no toe: nothing shifted
  EXPECT_NEAR(big.f_max, 50.0, 1e-9);

  // A 3 N bump is below the threshold.
  const CurveFeatures small = extract_features(plateau_with_bumps({{4.5, 3.0}}));
  EXPECT_EQ(small.secondary_count, 0);
  EXPECT_EQ(small.secondary_peak, 0.0);
  EXPECT_EQ(small.secondary_prominence, 0.0);

  // Both at once: only the big one counts. With a 6 N second bump, both count and the higher one is reported;
  // the lower one's prominence is measured from the plateau between them, not from the big bump.
  const CurveFeatures mixed = extract_features(plateau_with_bumps({{4.5, 8.0}, {5.3, 3.0}}));
  EXPECT_EQ(mixed.secondary_count, 1);
  const CurveFeatures two = extract_features(plateau_with_bumps({{4.5, 6.0}, {5.3, 8.0}}));
  EXPECT_EQ(two.secondary_count, 2);
  EXPECT_NEAR(two.secondary_peak, 18.0, 1e-9);
  EXPECT_NEAR(two.secondary_prominence, 8.0, 1e-9);
  EXPECT_NEAR(two.secondary_displacement, 5.3 * kMm, 1e-12);

  // A stricter threshold (20 % of F_max = 10 N) leaves out the 8 N bump.
  FeatureOptions strict;
  strict.min_prominence = 0.2;
  EXPECT_EQ(extract_features(plateau_with_bumps({{4.5, 8.0}}), strict).secondary_count, 0);
}

// A line of 25 N/mm to 50 N at 2 mm over 4000 points, then a drop, with AR(1) noise of marginal SD `sd` and
// lag-1 correlation `rho`: e_t = rho e_{t-1} + sqrt(1 - rho^2) sd z_t.
Curve noisy_line(double sd, double rho, std::uint64_t seed) {
  Curve c;
  c.source = "noisy";
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> z(0.0, 1.0);
  double e = sd * z(rng);
  constexpr int kLoading = 4000;
  for (int i = 0; i <= kLoading + 200; ++i) {
    const double x = 2.0 * i / kLoading;  // [mm]
    const double f = i <= kLoading ? 25.0 * x : 50.0 - 100.0 * (x - 2.0);
    c.displacement.push_back(x * kMm);
    c.force.push_back(f + e);
    e = rho * e + std::sqrt(1.0 - rho * rho) * sd * z(rng);
  }
  return c;
}

TEST(GapFeatures, NoiseOfKnownVarianceAndCorrelationIsRecovered) {
  constexpr double kSd = 0.05;  // [N]
  const CurveFeatures white = extract_features(noisy_line(kSd, 0.0, 7));
  EXPECT_NEAR(white.noise_sd, kSd, 0.1 * kSd);
  EXPECT_NEAR(white.noise_ar1, 0.0, 0.1);
  // Independent points: the OLS standard error sd / sqrt(Sxx) of the window.
  const Segmentation& s = white.segments;
  double mx = 0.0, sxx = 0.0;
  for (std::size_t i = s.elastic_begin; i < s.elastic_end; ++i) mx += white.displacement[i];
  mx /= static_cast<double>(s.elastic_end - s.elastic_begin);
  for (std::size_t i = s.elastic_begin; i < s.elastic_end; ++i)
    sxx += (white.displacement[i] - mx) * (white.displacement[i] - mx);
  EXPECT_NEAR(white.stiffness_se, kSd / std::sqrt(sxx), 0.15 * kSd / std::sqrt(sxx));
  EXPECT_NEAR(white.stiffness, 25.0 / kMm, 5.0 * white.stiffness_se);

  // Correlated noise of the same variance: recovered through the local line's filter; the slope's standard
  // error grows by about sqrt((1 + rho) / (1 - rho)) = 2.
  const CurveFeatures red = extract_features(noisy_line(kSd, 0.6, 7));
  EXPECT_NEAR(red.noise_ar1, 0.6, 0.1);
  EXPECT_NEAR(red.noise_sd, kSd, 0.15 * kSd);
  EXPECT_GT(red.stiffness_se, 1.5 * white.stiffness_se);
  EXPECT_LT(red.stiffness_se, 3.0 * white.stiffness_se);
}

TEST(GapFeatures, SmoothingAveragesTheForceOverADisplacementSpan) {
  const Curve c = noisy_line(0.05, 0.0, 11);
  FeatureOptions smooth;
  smooth.smooth = 0.0045 * kMm;  // 9 points of 0.0005 mm
  const CurveFeatures raw = extract_features(c), smoothed = extract_features(c, smooth);
  EXPECT_LT(smoothed.noise_sd, 0.5 * raw.noise_sd);
  EXPECT_NEAR(smoothed.force[2000], (c.force[1996] + c.force[1997] + c.force[1998] + c.force[1999] + c.force[2000] +
                                     c.force[2001] + c.force[2002] + c.force[2003] + c.force[2004]) / 9.0,
              1e-12);
}

TEST(GapFeatures, BeamModulusIsEulerBernoulliThreePointBending) {
  // k = 48 E I / L^3 with I = pi D^4 / 64: 100 N/mm, L = 30 mm, D = 4 mm gives E = 4.476 GPa.
  EXPECT_NEAR(beam_modulus(1e5, 30e-3, 4e-3), 4476232774.459556, 1e-3);
  const double e = 3.25e8, d = 3.68e-3, l = 30e-3;
  const double k = 48.0 * e * std::numbers::pi * std::pow(d, 4) / 64.0 / std::pow(l, 3);
  EXPECT_NEAR(beam_modulus(k, l, d), e, 1e-6 * e);
  EXPECT_THROW(beam_modulus(1e5, 0.0, 4e-3), std::invalid_argument);
}

std::string error_of(const Curve& c) {
  try {
    extract_features(c);
  } catch (const DataError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no DataError for " << c.source;
  return {};
}

Curve curve_of(const std::string& name, const std::vector<double>& x_mm, const std::vector<double>& f) {
  Curve c;
  c.source = name;
  for (const double x : x_mm) c.displacement.push_back(x * kMm);
  c.force = f;
  return c;
}

TEST(GapFeatures, DegenerateCurvesAreRefusedNamingTheCurve) {
  std::string m = error_of(curve_of("short.csv", {0, 1, 2, 3, 4, 5, 6, 7, 8}, {0, 1, 2, 3, 4, 5, 4, 3, 2}));
  EXPECT_NE(m.find("short.csv"), std::string::npos) << m;
  EXPECT_NE(m.find("9 points"), std::string::npos) << m;

  m = error_of(curve_of("flat.csv", {0, 1, 2, 3, 4, 5, 6, 7, 8, 9}, {0, 0, 0, 0, 0, 0, 0, 0, 0, 0}));
  EXPECT_NE(m.find("flat.csv"), std::string::npos) << m;
  EXPECT_NE(m.find("no positive force"), std::string::npos) << m;

  m = error_of(curve_of("early.csv", {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10}, {0, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1}));
  EXPECT_NE(m.find("early.csv"), std::string::npos) << m;
  EXPECT_NE(m.find("F_max is reached too early (point 2 of 11)"), std::string::npos) << m;

  m = error_of(curve_of("back.csv", {0, 1, 2, 3, 2, 5, 6, 7, 8, 9, 10, 11}, {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 5}));
  EXPECT_NE(m.find("back.csv"), std::string::npos) << m;
  EXPECT_NE(m.find("decreases on the loading part"), std::string::npos) << m;

  FeatureOptions crossed;
  crossed.elastic_high = 0.97;  // above the peak band
  EXPECT_THROW(extract_features(plateau_with_bumps({}), crossed), std::invalid_argument);

  m = error_of(curve_of("still.csv", {1, 1, 1, 1, 1, 1, 1, 1, 1, 1}, {0, 1, 2, 3, 4, 5, 6, 7, 8, 9}));
  EXPECT_NE(m.find("still.csv"), std::string::npos) << m;
  EXPECT_NE(m.find("does not increase"), std::string::npos) << m;
}

}  // namespace
}  // namespace stalklab::gap
