// Statistics of the gap diagnosis (see stats.h). Every draw comes from a seeded std::mt19937_64 through
// detail::uniform_index, so results depend on the seed only.
#include "gap/stats.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <stdexcept>

#include "common/ranks.h"

namespace stalklab::gap {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Permuted statistics within this relative distance of the observed one count as "at least as extreme": a
// permutation that reorders tied values reproduces the statistic up to rounding.
constexpr double kTieTolerance = 1e-12;

double mean(const std::vector<double>& x) {
  return x.empty() ? kNaN : std::accumulate(x.begin(), x.end(), 0.0) / static_cast<double>(x.size());
}

// Fisher–Yates shuffle (Knuth, TAOCP vol. 2, algorithm 3.4.2 P) with the deterministic index draw.
template <class T>
void shuffle(std::vector<T>& v, std::mt19937_64& rng) {
  for (std::size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[detail::uniform_index(rng, i)]);
}

// Deviations from the mean. Permuting one of two centred series keeps its mean and norm, so the correlation of
// a permutation is one dot product.
std::vector<double> centred(std::vector<double> v) {
  const double m = mean(v);
  for (double& x : v) x -= m;
  return v;
}

double dot(const std::vector<double>& a, const std::vector<double>& b) {
  return std::inner_product(a.begin(), a.end(), b.begin(), 0.0);
}

bool at_least_as_extreme(double permuted, double observed) {
  return std::abs(permuted) >= std::abs(observed) * (1.0 - kTieTolerance);
}

void check_permutations(const char* routine, int permutations) {
  if (permutations < 0)
    throw std::invalid_argument(std::string(routine) + ": permutations must be >= 0 (got " +
                                std::to_string(permutations) + ")");
}

}  // namespace

namespace detail {

void check_resampling(const char* routine, int resamples, double level) {
  if (resamples < 1)
    throw std::invalid_argument(std::string(routine) + ": resamples must be >= 1 (got " + std::to_string(resamples) +
                                ")");
  if (!(level > 0.0 && level < 1.0))
    throw std::invalid_argument(std::string(routine) + ": level must lie in (0, 1) (got " + std::to_string(level) +
                                ")");
}

Interval percentile_interval(std::vector<double> replicates, double estimate, double level) {
  Interval out{estimate, estimate, estimate, level};
  if (replicates.empty()) return out;
  std::sort(replicates.begin(), replicates.end());
  const auto quantile = [&](double q) {
    const double h = q * static_cast<double>(replicates.size() - 1);
    const std::size_t lo = static_cast<std::size_t>(std::floor(h));
    const std::size_t hi = std::min(lo + 1, replicates.size() - 1);
    return replicates[lo] + (h - static_cast<double>(lo)) * (replicates[hi] - replicates[lo]);
  };
  const double tail = 0.5 * (1.0 - level);
  out.lo = quantile(tail);
  out.hi = quantile(1.0 - tail);
  return out;
}

}  // namespace detail

Interval bootstrap_mean(const std::vector<double>& x, int resamples, std::uint64_t seed, double level) {
  return bootstrap(
      x.size(),
      [&](const std::vector<std::size_t>& idx) {
        double sum = 0.0;
        for (const std::size_t i : idx) sum += x[i];
        return idx.empty() ? kNaN : sum / static_cast<double>(idx.size());
      },
      resamples, seed, level);
}

double ar1(const std::vector<double>& residuals) {
  const std::size_t n = residuals.size();
  if (n < 3) return 0.0;
  const std::vector<double> d = centred(residuals);
  double num = 0.0;
  for (std::size_t t = 0; t + 1 < n; ++t) num += d[t] * d[t + 1];
  const double den = dot(d, d);
  return den > 0.0 ? num / den : 0.0;
}

double effective_points(std::size_t n, double rho) {
  const double count = static_cast<double>(n);
  if (n < 1) return count;
  if (!(rho > -1.0)) return count;
  if (!(rho < 1.0)) return 1.0;
  return std::clamp(count * (1.0 - rho) / (1.0 + rho), 1.0, count);
}

Interval block_bootstrap_mean(const std::vector<double>& series, int resamples, std::uint64_t seed, double level) {
  detail::check_resampling("block_bootstrap_mean", resamples, level);
  const std::size_t n = series.size();
  const double estimate = mean(series);
  if (n < 2) return Interval{estimate, estimate, estimate, level};
  // Block length of order n^(1/3) (Hall, Horowitz & Jing 1995), longer the more persistent the series: a block
  // must span the correlation for the resampled blocks to be nearly independent.
  const double rho = std::clamp(ar1(series), -0.99, 0.99);
  const double raw = std::ceil(std::cbrt(static_cast<double>(n)) * (1.0 + rho) / (1.0 - rho));
  const std::size_t block = static_cast<std::size_t>(std::clamp(raw, 1.0, static_cast<double>(n)));
  const std::size_t starts = n - block + 1;
  std::mt19937_64 rng(seed);
  std::vector<double> replicates;
  replicates.reserve(static_cast<std::size_t>(resamples));
  for (int r = 0; r < resamples; ++r) {
    double sum = 0.0;
    std::size_t filled = 0;
    while (filled < n) {
      const std::size_t s = detail::uniform_index(rng, starts);
      for (std::size_t k = 0; k < block && filled < n; ++k, ++filled) sum += series[s + k];
    }
    replicates.push_back(sum / static_cast<double>(n));
  }
  return detail::percentile_interval(std::move(replicates), estimate, level);
}

double spearman(const std::vector<double>& x, const std::vector<double>& y) { return ranks::spearman(x, y); }

PermutationTest permutation_spearman(const std::vector<double>& x, const std::vector<double>& y, int permutations,
                                     std::uint64_t seed) {
  check_permutations("permutation_spearman", permutations);
  if (x.size() != y.size())
    throw std::invalid_argument("permutation_spearman: samples of different lengths (" + std::to_string(x.size()) +
                                " and " + std::to_string(y.size()) + ")");
  std::vector<double> xs, ys;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (std::isfinite(x[i]) && std::isfinite(y[i])) {
      xs.push_back(x[i]);
      ys.push_back(y[i]);
    }
  PermutationTest out;
  out.n = static_cast<int>(xs.size());
  const double rho = xs.size() >= 3 ? spearman(xs, ys) : kNaN;
  if (!std::isfinite(rho)) return out;  // too few points or a constant variable: no evidence, p = 1
  out.statistic = rho;
  // Under H0 (y independent of x) every pairing of the ranks is equally likely (Pitman 1937); the p-value
  // counts the observed pairing among the permutations (Phipson & Smyth 2010).
  const std::vector<double> rx = centred(ranks::average(xs));
  std::vector<double> ry = centred(ranks::average(ys));
  const double norm = std::sqrt(dot(rx, rx) * dot(ry, ry));
  std::mt19937_64 rng(seed);
  int extreme = 0;
  for (int k = 0; k < permutations; ++k) {
    shuffle(ry, rng);
    if (at_least_as_extreme(dot(rx, ry) / norm, rho)) ++extreme;
  }
  out.p_value = (1.0 + extreme) / (1.0 + permutations);
  out.p_adjusted = out.p_value;
  return out;
}

PermutationTest permutation_groups(const std::vector<std::string>& groups, const std::vector<double>& y,
                                   int permutations, std::uint64_t seed) {
  check_permutations("permutation_groups", permutations);
  if (groups.size() != y.size())
    throw std::invalid_argument("permutation_groups: " + std::to_string(groups.size()) + " labels and " +
                                std::to_string(y.size()) + " values");
  std::map<std::string, int> index_of;
  std::vector<int> g;
  std::vector<double> v;
  for (std::size_t i = 0; i < y.size(); ++i) {
    if (groups[i].empty() || !std::isfinite(y[i])) continue;
    g.push_back(index_of.emplace(groups[i], static_cast<int>(index_of.size())).first->second);
    v.push_back(y[i]);
  }
  PermutationTest out;
  out.n = static_cast<int>(v.size());
  const std::size_t k = index_of.size();
  const std::size_t n = v.size();
  if (k < 2 || n <= k) return out;

  // One-way ANOVA (Fisher 1925): F = [SSB / (k - 1)] / [SSW / (n - k)]. SST is the same for every permutation of
  // the values over the labels, so F rises with SSB and the permutation test can compare SSB.
  const double grand = mean(v);
  const auto between = [&](const std::vector<double>& values) {
    std::vector<double> sum(k, 0.0);
    std::vector<int> count(k, 0);
    for (std::size_t i = 0; i < n; ++i) {
      sum[static_cast<std::size_t>(g[i])] += values[i];
      ++count[static_cast<std::size_t>(g[i])];
    }
    double ssb = 0.0;
    for (std::size_t j = 0; j < k; ++j) {
      const double d = sum[j] / count[j] - grand;
      ssb += count[j] * d * d;
    }
    return ssb;
  };
  double sst = 0.0;
  for (const double x : v) sst += (x - grand) * (x - grand);
  const double ssb = between(v);
  const double ssw = std::max(0.0, sst - ssb);
  if (sst == 0.0) return out;  // every value equal: nothing to explain
  const double df_between = static_cast<double>(k - 1), df_within = static_cast<double>(n - k);
  out.statistic = ssw > 0.0 ? (ssb / df_between) / (ssw / df_within) : std::numeric_limits<double>::infinity();

  std::mt19937_64 rng(seed);
  std::vector<double> permuted = v;
  int extreme = 0;
  for (int p = 0; p < permutations; ++p) {
    shuffle(permuted, rng);
    if (at_least_as_extreme(between(permuted), ssb)) ++extreme;
  }
  out.p_value = (1.0 + extreme) / (1.0 + permutations);
  out.p_adjusted = out.p_value;
  return out;
}

std::vector<double> holm_adjust(const std::vector<double>& p) {
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!(p[i] >= 0.0 && p[i] <= 1.0))
      throw std::invalid_argument("holm_adjust: p[" + std::to_string(i) + "] = " + std::to_string(p[i]) +
                                  " is not a probability in [0, 1]");
  // Holm 1979: the i-th smallest of m p-values is multiplied by (m - i + 1), then made monotone by a running
  // maximum, capped at 1.
  const std::size_t m = p.size();
  std::vector<std::size_t> order(m);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p[a] < p[b]; });
  std::vector<double> adjusted(m);
  double running = 0.0;
  for (std::size_t rank = 0; rank < m; ++rank) {
    running = std::max(running, std::min(1.0, static_cast<double>(m - rank) * p[order[rank]]));
    adjusted[order[rank]] = running;
  }
  return adjusted;
}

}  // namespace stalklab::gap
