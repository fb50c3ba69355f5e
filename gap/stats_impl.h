// The template part of stats.h (included at its end): the bootstrap of any statistic over resampled indices,
// and the deterministic draws every routine of stats.h makes.
#pragma once

#include <cmath>
#include <cstdint>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "gap/stats.h"

namespace stalklab::gap {
namespace detail {

// A uniform index in [0, n), n >= 1, by rejection from a 64-bit Mersenne Twister: no modulo bias, and the same
// sequence with every standard library (std::uniform_int_distribution's algorithm is left to the implementation).
inline std::size_t uniform_index(std::mt19937_64& rng, std::size_t n) {
  const std::uint64_t range = n;
  const std::uint64_t max = std::mt19937_64::max();
  const std::uint64_t limit = max - max % range;  // [0, limit) holds a whole number of copies of [0, range)
  std::uint64_t v = rng();
  while (v >= limit) v = rng();
  return static_cast<std::size_t>(v % range);
}

// Throws std::invalid_argument unless resamples >= 1 and 0 < level < 1.
void check_resampling(const char* routine, int resamples, double level);

// The percentile interval (Efron & Tibshirani 1993, ch. 13) of the replicated statistics, sample quantiles
// by linear interpolation (Hyndman & Fan 1996, type 7); [estimate, estimate] when there are none.
Interval percentile_interval(std::vector<double> replicates, double estimate, double level);

}  // namespace detail

// `stat` takes the resampled indices (const std::vector<std::size_t>&, n of them, drawn with replacement from
// [0, n)) and returns the statistic; the estimate is its value on 0, 1, ..., n - 1. Replicates that are not
// finite (a degenerate resample) are left out of the interval.
template <class Statistic>
Interval bootstrap(std::size_t n, const Statistic& stat, int resamples, std::uint64_t seed, double level) {
  detail::check_resampling("bootstrap", resamples, level);
  std::vector<std::size_t> indices(n);
  std::iota(indices.begin(), indices.end(), std::size_t{0});
  const double estimate = stat(static_cast<const std::vector<std::size_t>&>(indices));
  if (n < 2) return Interval{estimate, estimate, estimate, level};
  std::mt19937_64 rng(seed);
  std::vector<double> replicates;
  replicates.reserve(static_cast<std::size_t>(resamples));
  for (int r = 0; r < resamples; ++r) {
    for (std::size_t& i : indices) i = detail::uniform_index(rng, n);
    const double t = stat(static_cast<const std::vector<std::size_t>&>(indices));
    if (std::isfinite(t)) replicates.push_back(t);
  }
  return detail::percentile_interval(std::move(replicates), estimate, level);
}

}  // namespace stalklab::gap
