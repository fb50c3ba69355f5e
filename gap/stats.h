// Statistics of the gap diagnosis: bootstrap intervals over samples, permutation tests of residuals against
// covariates with a correction for the number of covariates tried, and the noise of autocorrelated curve points.
// Every routine is deterministic for a given seed.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace stalklab::gap {

struct Interval {
  double estimate = 0.0;
  double lo = 0.0, hi = 0.0;        // percentile interval
  double level = 0.95;
  bool excludes_zero() const { return lo > 0.0 || hi < 0.0; }
};

// Percentile bootstrap of the mean over samples (Efron & Tibshirani 1993, ch. 13). n < 2: [x, x].
Interval bootstrap_mean(const std::vector<double>& x, int resamples, std::uint64_t seed, double level = 0.95);
// Of any statistic of a resample (given the resampled indices): stat(const std::vector<std::size_t>&) -> double.
template <class Statistic>
Interval bootstrap(std::size_t n, const Statistic& stat, int resamples, std::uint64_t seed, double level = 0.95);

// Lag-1 autocorrelation (0 for fewer than 3 points).
double ar1(const std::vector<double>& residuals);
// Effective number of independent points of an AR(1) series: n (1 - rho) / (1 + rho), clamped to [1, n]
// (Bayley & Hammersley 1946).
double effective_points(std::size_t n, double rho);
// Moving-block bootstrap of the mean of an autocorrelated series (Kuensch 1989), block length
// ceil(n^(1/3) * (1 + rho) / (1 - rho)) clamped to [1, n].
Interval block_bootstrap_mean(const std::vector<double>& series, int resamples, std::uint64_t seed,
                              double level = 0.95);

struct PermutationTest {
  std::string covariate;
  double statistic = 0.0;           // Spearman rho (numeric) or the one-way ANOVA F (groups)
  double p_value = 1.0;             // (1 + #{|T*| >= |T|}) / (1 + permutations)
  double p_adjusted = 1.0;          // Holm–Bonferroni over the covariates tried (holm_adjust)
  int n = 0;                        // samples with a value
};
// Spearman's rank correlation of y against x, two-sided permutation p-value. Samples with NaN in x or y are left out.
PermutationTest permutation_spearman(const std::vector<double>& x, const std::vector<double>& y, int permutations,
                                     std::uint64_t seed);
// One-way ANOVA F of y across group labels (empty label: missing), permutation p-value.
PermutationTest permutation_groups(const std::vector<std::string>& groups, const std::vector<double>& y,
                                   int permutations, std::uint64_t seed);
// Holm's step-down adjustment (Holm 1979): adjusted p, monotone, in [0, 1], in the input order.
std::vector<double> holm_adjust(const std::vector<double>& p);

// Spearman rank correlation (average ranks for ties).
double spearman(const std::vector<double>& x, const std::vector<double>& y);

}  // namespace stalklab::gap

#include "gap/stats_impl.h"  // bootstrap<>
