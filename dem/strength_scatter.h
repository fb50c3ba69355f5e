// Bond-strength scatter: each bond's sigma_max and tau_max times one factor w from a Weibull distribution of shape
// m normalised to mean 1 (Weibull 1951, "A statistical distribution function of wide applicability", J. Appl.
// Mech. 18; a DEM bond population with a strength mean and spread per bond as in Potyondy & Cundall 2004, sec. 3).
//   w = lambda (-ln(1 - u))^(1/m),  lambda = 1 / Gamma(1 + 1/m)   (so E[w] = 1),
//   CV(w) = sqrt(Gamma(1 + 2/m) / Gamma(1 + 1/m)^2 - 1).
// u is drawn from a counter-based hash of the seed and the bond's two particle indices, so a bond's factor does
// not depend on the thread count, the bond order or the other bonds.
#pragma once

#include <cmath>
#include <cstdint>

namespace stalklab::dem {

// SplitMix64 finaliser (Steele, Lea & Flood 2014): a bijective 64-bit mix with full avalanche.
inline std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// Uniform in (0, 1) (never 0 or 1) of the pair (i, j), i < j, and a seed: counter-based, no state.
inline double pair_uniform(std::uint64_t seed, std::uint32_t i, std::uint32_t j) {
  constexpr std::uint64_t kGolden = 0x9E3779B97F4A7C15ull;  // 2^64 / golden ratio: decorrelates nearby seeds
  const std::uint64_t key = (static_cast<std::uint64_t>(i) << 32) | j;
  const std::uint64_t h = mix64(mix64(key + kGolden) ^ mix64(seed * kGolden + 1));
  return (static_cast<double>(h >> 11) + 0.5) * 0x1.0p-53;
}

// Scale lambda = 1 / Gamma(1 + 1/m) of the mean-one Weibull distribution of shape m > 0.
inline double weibull_unit_mean_scale(double m) { return 1.0 / std::tgamma(1.0 + 1.0 / m); }

// Coefficient of variation of a Weibull distribution of shape m > 0 (independent of its scale).
inline double weibull_cv(double m) {
  const double g1 = std::tgamma(1.0 + 1.0 / m);
  return std::sqrt(std::tgamma(1.0 + 2.0 / m) / (g1 * g1) - 1.0);
}

// The mean-one Weibull quantile of u in (0, 1): lambda (-ln(1 - u))^(1/m).
inline double weibull_unit_mean_quantile(double m, double u) {
  return weibull_unit_mean_scale(m) * std::pow(-std::log1p(-u), 1.0 / m);
}

// The strength factor of the bond between particles i < j for Weibull modulus m > 0 and a seed.
inline double weibull_strength_factor(double m, std::uint64_t seed, int i, int j) {
  return weibull_unit_mean_quantile(m, pair_uniform(seed, static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j)));
}

}  // namespace stalklab::dem
