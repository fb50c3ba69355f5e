// Statistics of the gap diagnosis against known answers: bootstrap intervals of a normal sample (width
// 2 * 1.96 sigma / sqrt(n)), AR(1) series of known correlation, permutation tests against exact enumeration and
// a one-way ANOVA value (scipy.stats.f_oneway), Holm's adjustment worked by hand, Spearman with ties.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "gap/stats.h"

namespace stalklab::gap {
namespace {

std::vector<double> normal_sample(std::size_t n, double mean, double sd, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> z(mean, sd);
  std::vector<double> x(n);
  for (double& v : x) v = z(rng);
  return x;
}

// x_t = rho x_{t-1} + sqrt(1 - rho^2) z_t: unit marginal variance.
std::vector<double> ar1_series(std::size_t n, double rho, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> z(0.0, 1.0);
  std::vector<double> x(n);
  x[0] = z(rng);
  for (std::size_t t = 1; t < n; ++t) x[t] = rho * x[t - 1] + std::sqrt(1.0 - rho * rho) * z(rng);
  return x;
}

double mean_of(const std::vector<double>& x) {
  double s = 0.0;
  for (const double v : x) s += v;
  return s / static_cast<double>(x.size());
}

TEST(GapStats, BootstrapMeanOfANormalSampleCoversTheMeanWithTheNormalWidth) {
  constexpr std::size_t kN = 200;
  constexpr double kMean = 10.0, kSd = 2.0;
  const std::vector<double> x = normal_sample(kN, kMean, kSd, 3);
  const Interval ci = bootstrap_mean(x, 4000, 42);
  EXPECT_DOUBLE_EQ(ci.estimate, mean_of(x));
  EXPECT_EQ(ci.level, 0.95);
  EXPECT_LT(ci.lo, kMean);
  EXPECT_GT(ci.hi, kMean);
  EXPECT_TRUE(ci.excludes_zero());
  const double normal_width = 2.0 * 1.96 * kSd / std::sqrt(static_cast<double>(kN));
  EXPECT_NEAR(ci.hi - ci.lo, normal_width, 0.2 * normal_width);
  // A narrower level gives a narrower interval (1.645 / 1.96 of the width).
  const Interval ci90 = bootstrap_mean(x, 4000, 42, 0.90);
  EXPECT_NEAR((ci90.hi - ci90.lo) / (ci.hi - ci.lo), 1.645 / 1.96, 0.1);

  // Deterministic for a seed; another seed draws other resamples.
  const Interval again = bootstrap_mean(x, 4000, 42);
  EXPECT_EQ(again.lo, ci.lo);
  EXPECT_EQ(again.hi, ci.hi);
  EXPECT_NE(bootstrap_mean(x, 4000, 43).lo, ci.lo);

  // Fewer than two samples: [x, x].
  const Interval one = bootstrap_mean({4.5}, 100, 1);
  EXPECT_EQ(one.estimate, 4.5);
  EXPECT_EQ(one.lo, 4.5);
  EXPECT_EQ(one.hi, 4.5);
  EXPECT_FALSE((Interval{0.0, -1.0, 1.0}).excludes_zero());
  EXPECT_THROW(bootstrap_mean(x, 0, 1), std::invalid_argument);
  EXPECT_THROW(bootstrap_mean(x, 10, 1, 1.0), std::invalid_argument);
}

TEST(GapStats, BootstrapOfAnyStatisticDrawsTheSameResamplesAsTheMean) {
  const std::vector<double> x = normal_sample(60, 1.0, 0.5, 9);
  const auto mean_stat = [&](const std::vector<std::size_t>& idx) {
    double s = 0.0;
    for (const std::size_t i : idx) s += x[i];
    return s / static_cast<double>(idx.size());
  };
  const Interval a = bootstrap(x.size(), mean_stat, 1000, 5);
  const Interval b = bootstrap_mean(x, 1000, 5);
  EXPECT_EQ(a.lo, b.lo);
  EXPECT_EQ(a.hi, b.hi);
  // The SD of a normal sample of 60: the interval holds the true 0.5, and its width is 2 * 1.96 standard errors
  // of s by the delta method, SE(s) = sqrt((m4 - m2^2) / n) / (2 sqrt(m2)), with the sample's own moments.
  const auto sd_stat = [&](const std::vector<std::size_t>& idx) {
    const double m = mean_stat(idx);
    double ss = 0.0;
    for (const std::size_t i : idx) ss += (x[i] - m) * (x[i] - m);
    return std::sqrt(ss / static_cast<double>(idx.size() - 1));
  };
  const Interval sd = bootstrap(x.size(), sd_stat, 2000, 5);
  EXPECT_LT(sd.lo, 0.5);
  EXPECT_GT(sd.hi, 0.5);
  const double m = mean_of(x), n = static_cast<double>(x.size());
  double m2 = 0.0, m4 = 0.0;
  for (const double v : x) {
    m2 += (v - m) * (v - m) / n;
    m4 += std::pow(v - m, 4) / n;
  }
  const double se = std::sqrt((m4 - m2 * m2) / n) / (2.0 * std::sqrt(m2));
  EXPECT_NEAR(sd.hi - sd.lo, 2.0 * 1.96 * se, 0.2 * 2.0 * 1.96 * se);
}

TEST(GapStats, Ar1AndEffectivePointsOfAKnownSeries) {
  constexpr std::size_t kN = 5000;
  constexpr double kRho = 0.7;
  const std::vector<double> x = ar1_series(kN, kRho, 17);
  const double rho = ar1(x);
  EXPECT_NEAR(rho, kRho, 0.04);  // sampling SE sqrt((1 - rho^2) / n) = 0.01
  const double expected = kN * (1.0 - kRho) / (1.0 + kRho);
  EXPECT_NEAR(effective_points(kN, rho), expected, 0.15 * expected);
  EXPECT_NEAR(ar1(ar1_series(kN, 0.0, 18)), 0.0, 0.04);

  // Closed forms: alternating signs give -(n - 1) / n; fewer than 3 points, or a constant, 0.
  EXPECT_DOUBLE_EQ(ar1({1, -1, 1, -1, 1, -1}), -5.0 / 6.0);
  EXPECT_EQ(ar1({1.0, 2.0}), 0.0);
  EXPECT_EQ(ar1({3.0, 3.0, 3.0, 3.0}), 0.0);
  EXPECT_DOUBLE_EQ(effective_points(100, 0.0), 100.0);
  EXPECT_DOUBLE_EQ(effective_points(100, 0.5), 100.0 / 3.0);
  EXPECT_DOUBLE_EQ(effective_points(100, -0.5), 100.0);  // clamped to n
  EXPECT_DOUBLE_EQ(effective_points(100, 0.999), 1.0);   // clamped to 1
  EXPECT_DOUBLE_EQ(effective_points(100, 1.0), 1.0);
}

TEST(GapStats, BlockBootstrapWidensTheIntervalOfAnAutocorrelatedMean) {
  constexpr std::size_t kN = 2000;
  constexpr double kRho = 0.7;
  const std::vector<double> x = ar1_series(kN, kRho, 23);
  const Interval block = block_bootstrap_mean(x, 2000, 1);
  const Interval iid = bootstrap_mean(x, 2000, 1);
  EXPECT_DOUBLE_EQ(block.estimate, mean_of(x));
  // The mean of AR(1) points has variance (1 + rho) / (1 - rho) / n (unit marginal variance).
  const double width = 2.0 * 1.96 * std::sqrt((1.0 + kRho) / (1.0 - kRho) / kN);
  EXPECT_NEAR(block.hi - block.lo, width, 0.3 * width);
  EXPECT_GT(block.hi - block.lo, 1.8 * (iid.hi - iid.lo));
  EXPECT_LT(block.lo, 0.0);
  EXPECT_GT(block.hi, 0.0);
  const Interval again = block_bootstrap_mean(x, 2000, 1);
  EXPECT_EQ(again.lo, block.lo);
}

TEST(GapStats, SpearmanWithTies) {
  EXPECT_NEAR(spearman({1, 2, 3, 4, 5}, {10, 20, 30, 40, 50}), 1.0, 1e-15);
  EXPECT_NEAR(spearman({1, 2, 3, 4, 5}, {5, 4, 3, 2, 1}), -1.0, 1e-15);
  EXPECT_NEAR(spearman({1, 2, 3, 4}, {1, 8, 27, 64}), 1.0, 1e-15);  // monotone, not linear
  // Average ranks {1, 2.5, 2.5, 4} against {1, 2, 3, 4}: 4.5 / sqrt(4.5 * 5) (scipy.stats.spearmanr).
  EXPECT_NEAR(spearman({1, 2, 2, 3}, {1, 2, 3, 4}), 0.9486832980505138, 1e-12);
  EXPECT_NEAR(spearman({1, 2, 3, 4, 5}, {1, 2, 3, 5, 4}), 0.9, 1e-15);
  EXPECT_TRUE(std::isnan(spearman({1, 1, 1}, {1, 2, 3})));
  EXPECT_THROW(spearman({1, 2}, {1}), std::invalid_argument);
}

TEST(GapStats, PermutationSpearmanOfAPerfectRelationIndependentDataAndAnExactCase) {
  std::vector<double> x, y;
  for (int i = 1; i <= 20; ++i) {
    x.push_back(i);
    y.push_back(std::pow(i, 3));
  }
  const PermutationTest perfect = permutation_spearman(x, y, 999, 1);
  EXPECT_DOUBLE_EQ(perfect.statistic, 1.0);
  EXPECT_DOUBLE_EQ(perfect.p_value, 1.0 / 1000.0);  // no permutation of 20 ranks reaches |rho| = 1 in practice
  EXPECT_EQ(perfect.n, 20);

  const PermutationTest independent =
      permutation_spearman(normal_sample(50, 0, 1, 101), normal_sample(50, 0, 1, 202), 999, 2);
  EXPECT_GT(independent.p_value, 0.05);
  EXPECT_LT(std::abs(independent.statistic), 0.3);

  // n = 5, rho = 0.9: of the 120 permutations, 10 reach |rho| >= 0.9 (identity, reversal, and the four adjacent
  // swaps of each), so the exact p-value is 1/12; NaN pairs are left out.
  const double nan = std::nan("");
  const PermutationTest exact =
      permutation_spearman({1, 2, nan, 3, 4, 5, 6}, {1, 2, 3, 3, 5, 4, nan}, 20000, 3);
  EXPECT_EQ(exact.n, 5);
  EXPECT_NEAR(exact.statistic, 0.9, 1e-15);
  EXPECT_NEAR(exact.p_value, 1.0 / 12.0, 0.01);  // binomial SE 0.002
  EXPECT_EQ(exact.p_adjusted, exact.p_value);

  // Too few points or a constant variable: no evidence.
  EXPECT_EQ(permutation_spearman({1, 2}, {2, 1}, 100, 4).p_value, 1.0);
  EXPECT_EQ(permutation_spearman({1, 1, 1, 1}, {1, 2, 3, 4}, 100, 4).p_value, 1.0);
}

TEST(GapStats, PermutationGroupsFMatchesOneWayAnova) {
  // Unequal groups: F = 17.587054258791646 (scipy.stats.f_oneway); an empty label and a NaN are left out.
  const std::vector<std::string> g = {"a", "a", "a", "a", "b", "b", "b", "c", "c", "c", "c", "c", "", "c"};
  const std::vector<double> y = {6.2, 5.8, 7.1, 6.6, 7.9, 8.4, 7.2, 5.1, 4.8, 5.9, 5.5, 6.0, 99.0, std::nan("")};
  const PermutationTest t = permutation_groups(g, y, 999, 1);
  EXPECT_NEAR(t.statistic, 17.587054258791646, 1e-10);
  EXPECT_EQ(t.n, 12);
  EXPECT_LT(t.p_value, 0.01);

  // {1,2,3}, {4,5,6}, {7,8,9}: SSB 54, SSW 6, F = 27 / 1 = 27; only the 3! labellings of that partition among
  // the 9! / (3!)^3 = 1680 reach it, so the exact p-value is 6 / 1680.
  const PermutationTest e = permutation_groups({"x", "x", "x", "y", "y", "y", "z", "z", "z"},
                                               {1, 2, 3, 4, 5, 6, 7, 8, 9}, 20000, 2);
  EXPECT_NEAR(e.statistic, 27.0, 1e-12);
  EXPECT_NEAR(e.p_value, 6.0 / 1680.0, 0.002);

  // Groups that do not differ.
  const PermutationTest same = permutation_groups({"x", "y", "x", "y", "x", "y"}, {1, 1, 2, 2, 3, 3}, 999, 3);
  EXPECT_NEAR(same.statistic, 0.0, 1e-12);
  EXPECT_EQ(same.p_value, 1.0);
  // One group only: no test.
  EXPECT_EQ(permutation_groups({"x", "x", "x"}, {1, 2, 3}, 99, 4).p_value, 1.0);
}

TEST(GapStats, HolmAdjustmentWorkedByHand) {
  // Sorted: 0.005 * 4 = 0.02, 0.01 * 3 = 0.03, 0.03 * 2 = 0.06, 0.04 * 1 = 0.04 -> running max 0.06.
  const std::vector<double> adjusted = holm_adjust({0.01, 0.04, 0.03, 0.005});
  ASSERT_EQ(adjusted.size(), 4u);
  EXPECT_NEAR(adjusted[0], 0.03, 1e-15);
  EXPECT_NEAR(adjusted[1], 0.06, 1e-15);
  EXPECT_NEAR(adjusted[2], 0.06, 1e-15);
  EXPECT_NEAR(adjusted[3], 0.02, 1e-15);
  EXPECT_EQ(holm_adjust({0.6, 0.7}), std::vector<double>({1.0, 1.0}));  // capped at 1
  EXPECT_EQ(holm_adjust({0.2}), std::vector<double>({0.2}));
  EXPECT_TRUE(holm_adjust({}).empty());
  EXPECT_THROW(holm_adjust({0.1, 1.5}), std::invalid_argument);
}

}  // namespace
}  // namespace stalklab::gap
