// Features of one force–displacement curve (see features.h): toe correction, phases, peaks, energies and the
// curve's point noise.
#include "gap/features.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

#include "common/units.h"
#include "gap/stats.h"

namespace stalklab::gap {
namespace {

constexpr std::size_t kMinPoints = 10;         // a curve with fewer is not segmented
constexpr std::size_t kMinWindow = 5;          // points of the elastic fit, at least
constexpr std::size_t kNoiseWindow = 11;       // points of the local line the noise is measured about (odd)
constexpr double kBackstepTolerance = 1e-3;    // a step back on the loading part allowed as encoder jitter,
                                               // as a fraction of the travel to the peak
// |lag-1 correlation| the noise estimate is clamped to: beyond it the residuals of an 11-point line barely tell
// correlations apart (their own lag-1 correlation flattens towards 0.5), and the variance scale-up would grow
// without bound (2.3 in SD at 0.9).
constexpr double kMaxNoiseRho = 0.9;

struct LineFit {
  double slope = 0.0;      // [N/m]
  double intercept = 0.0;  // [N]
  double slope_se = 0.0;   // [N/m] ordinary least-squares standard error, independent errors
};

// Least-squares line through the points [b, e).
LineFit fit_line(const std::vector<double>& x, const std::vector<double>& y, std::size_t b, std::size_t e) {
  const double n = static_cast<double>(e - b);
  double mx = 0.0, my = 0.0;
  for (std::size_t i = b; i < e; ++i) {
    mx += x[i];
    my += y[i];
  }
  mx /= n;
  my /= n;
  double sxx = 0.0, sxy = 0.0;
  for (std::size_t i = b; i < e; ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
  }
  LineFit fit;
  if (sxx <= 0.0) return fit;
  fit.slope = sxy / sxx;
  fit.intercept = my - fit.slope * mx;
  if (e - b > 2) {
    double ssr = 0.0;
    for (std::size_t i = b; i < e; ++i) {
      const double r = y[i] - fit.intercept - fit.slope * x[i];
      ssr += r * r;
    }
    fit.slope_se = std::sqrt(ssr / (n - 2.0) / sxx);
  }
  return fit;
}

// Residuals of y about the least-squares line through the w points centred on each point of [b, e) (shifted
// inwards at the ends).
std::vector<double> local_line_residuals(const std::vector<double>& x, const std::vector<double>& y, std::size_t b,
                                         std::size_t e, std::size_t w) {
  std::vector<double> r;
  for (std::size_t i = b; i < e; ++i) {
    const std::size_t lo = std::clamp(i >= b + w / 2 ? i - w / 2 : b, b, e - w);
    const LineFit fit = fit_line(x, y, lo, lo + w);
    r.push_back(y[i] - fit.intercept - fit.slope * x[i]);
  }
  return r;
}

// Autocovariance at lag k of the residuals about a centred local line of w equally spaced points, for AR(1)
// noise of unit variance and lag-1 correlation rho (gamma_e(j) = rho^|j|; Box & Jenkins 1976, ch. 3). At
// the centre of a symmetric window the local line's value is the window mean, so r_i = sum_j c_j e_{i+j} with
// c_0 = 1 - 1/w, c_j = -1/w (0 < |j| <= w/2), and gamma_r(k) = sum_j sum_l c_j c_l gamma_e(k + l - j).
double residual_autocovariance(double rho, int w, int k) {
  const int m = w / 2;
  const auto c = [&](int j) { return (j == 0 ? 1.0 : 0.0) - 1.0 / w; };
  double sum = 0.0;
  for (int j = -m; j <= m; ++j)
    for (int l = -m; l <= m; ++l) sum += c(j) * c(l) * std::pow(rho, std::abs(k + l - j));
  return sum;
}

struct Noise {
  double sd = 0.0;   // [N] of the noise itself
  double rho = 0.0;  // its lag-1 correlation
};

// The point noise of a curve from the residuals about a local line. The residuals are not the noise: the line
// absorbs part of it, so their variance is smaller and their lag-1 correlation lower (about -1/w for white
// noise). The AR(1) correlation whose residuals would show the observed lag-1 correlation is found by bisection
// (the residuals' correlation rises with rho), and the variance is scaled back by gamma_r(0).
Noise estimate_noise(const std::vector<double>& residuals, int w) {
  Noise noise;
  if (residuals.size() < 3) return noise;
  double ss = 0.0;
  for (const double r : residuals) ss += r * r;
  const double observed = ar1(residuals);
  const auto residual_rho = [&](double rho) {
    return residual_autocovariance(rho, w, 1) / residual_autocovariance(rho, w, 0);
  };
  double lo = -kMaxNoiseRho, hi = kMaxNoiseRho;
  if (observed <= residual_rho(lo)) {
    noise.rho = lo;
  } else if (observed >= residual_rho(hi)) {
    noise.rho = hi;
  } else {
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (lo + hi);
      (residual_rho(mid) < observed ? lo : hi) = mid;
    }
    noise.rho = 0.5 * (lo + hi);
  }
  noise.sd = std::sqrt(ss / static_cast<double>(residuals.size()) / residual_autocovariance(noise.rho, w, 0));
  return noise;
}

// Centred moving average over a displacement span.
std::vector<double> smooth_force(const std::vector<double>& x, const std::vector<double>& f, double span) {
  std::vector<double> out(f.size());
  const double half = 0.5 * span;
  for (std::size_t i = 0; i < f.size(); ++i) {
    double sum = f[i];
    int count = 1;
    for (std::size_t j = i; j-- > 0 && std::abs(x[j] - x[i]) <= half; ++count) sum += f[j];
    for (std::size_t j = i + 1; j < f.size() && std::abs(x[j] - x[i]) <= half; ++j, ++count) sum += f[j];
    out[i] = sum / count;
  }
  return out;
}

// Trapezoid rule over [b, e] (Press et al. 2007, eq. 4.1.11), counting only x >= x_from: the segment that
// crosses x_from is cut there, the force linearly interpolated.
double trapezoid(const std::vector<double>& x, const std::vector<double>& f, std::size_t b, std::size_t e,
                 double x_from = -std::numeric_limits<double>::infinity()) {
  double area = 0.0;
  for (std::size_t i = b + 1; i <= e; ++i) {
    double x0 = x[i - 1], f0 = f[i - 1];
    const double x1 = x[i], f1 = f[i];
    if (x1 <= x_from) continue;
    if (x0 < x_from) {
      f0 += (f1 - f0) * (x_from - x0) / (x1 - x0);
      x0 = x_from;
    }
    area += 0.5 * (f0 + f1) * (x1 - x0);
  }
  return area;
}

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

const char* to_string(Phase p) {
  switch (p) {
    case Phase::kToe: return "toe";
    case Phase::kElastic: return "elastic";
    case Phase::kPrePeak: return "pre-peak";
    case Phase::kPeak: return "peak";
    case Phase::kPostPeak: return "post-peak";
  }
  return "?";
}

Phase Segmentation::phase_of(std::size_t i) const {
  if (i < toe_end) return Phase::kToe;
  if (i < elastic_end) return Phase::kElastic;  // the rise below the fitted window is elastic too
  if (i < peak_begin) return Phase::kPrePeak;
  if (i < peak_end) return Phase::kPeak;
  return Phase::kPostPeak;
}

CurveFeatures extract_features(const Curve& c, const FeatureOptions& opt) {
  // The fractions must nest: the elastic band below the peak band, both within F_max.
  if (!(opt.elastic_low >= 0.0 && opt.elastic_low < opt.elastic_high && opt.elastic_high < opt.peak_band &&
        opt.peak_band <= 1.0 && opt.elastic_window > 0.0 && opt.elastic_window <= 1.0 && opt.min_prominence >= 0.0 &&
        opt.smooth >= 0.0))
    throw std::invalid_argument("FeatureOptions: need 0 <= elastic_low (" + fmt(opt.elastic_low) +
                                ") < elastic_high (" + fmt(opt.elastic_high) + ") < peak_band (" + fmt(opt.peak_band) +
                                ") <= 1, 0 < elastic_window (" + fmt(opt.elastic_window) +
                                ") <= 1, min_prominence (" + fmt(opt.min_prominence) + ") >= 0, smooth (" +
                                fmt(opt.smooth) + " m) >= 0");
  const std::string name = c.source.empty() ? std::string("curve") : c.source;
  const std::size_t n = c.force.size();
  if (c.displacement.size() != n)
    throw DataError(name + ": " + std::to_string(c.displacement.size()) + " displacements and " + std::to_string(n) +
                    " forces (one of each per point)");
  if (n < kMinPoints)
    throw DataError(name + ": " + std::to_string(n) + " points (the features need at least " +
                    std::to_string(kMinPoints) + ")");
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(c.force[i]) || !std::isfinite(c.displacement[i]))
      throw DataError(name + ": point " + std::to_string(i + 1) + " is not finite (displacement " +
                      fmt(c.displacement[i]) + " m, force " + fmt(c.force[i]) + " N)");

  CurveFeatures out;
  const std::vector<double>& x = c.displacement;
  out.force = opt.smooth > 0.0 ? smooth_force(x, c.force, opt.smooth) : c.force;
  const std::vector<double>& f = out.force;
  Segmentation& seg = out.segments;

  seg.peak_index = static_cast<std::size_t>(std::max_element(f.begin(), f.end()) - f.begin());
  const std::size_t p = seg.peak_index;
  out.f_max = f[p];
  if (out.f_max <= 0.0) throw DataError(name + ": no positive force (the largest is " + fmt(out.f_max) + " N)");

  // The loading part must advance: a step back larger than encoder jitter means the columns are not a travel.
  const double travel = x[p] - x[0];
  if (!(travel > 0.0))
    throw DataError(name + ": the displacement does not increase up to the peak (" + fmt(x[0]) + " m at the start, " +
                    fmt(x[p]) + " m at F_max, point " + std::to_string(p + 1) + ")");
  for (std::size_t i = 1; i <= p; ++i)
    if (x[i] < x[i - 1] - kBackstepTolerance * travel)
      throw DataError(name + ": the displacement decreases on the loading part, from " + fmt(x[i - 1]) + " m to " +
                      fmt(x[i]) + " m at point " + std::to_string(i + 1) + " (before F_max at point " +
                      std::to_string(p + 1) + ")");

  // Elastic window: the steepest of the windows of the loading part between elastic_low and elastic_high F_max.
  std::size_t a = 0;
  while (a < p && f[a] < opt.elastic_low * out.f_max) ++a;
  std::size_t b = a;
  while (b < p && f[b] <= opt.elastic_high * out.f_max) ++b;
  const std::size_t band = b - a;
  if (band < kMinWindow)
    throw DataError(name + ": F_max is reached too early (point " + std::to_string(p + 1) + " of " +
                    std::to_string(n) + "): the loading part has " + std::to_string(band) + " points between " +
                    fmt(100 * opt.elastic_low) + " % and " + fmt(100 * opt.elastic_high) +
                    " % of F_max, the elastic fit needs at least " + std::to_string(kMinWindow));
  const std::size_t w = std::clamp<std::size_t>(
      static_cast<std::size_t>(std::lround(opt.elastic_window * static_cast<double>(band))), kMinWindow, band);
  LineFit elastic;
  elastic.slope = -std::numeric_limits<double>::infinity();
  for (std::size_t s = a; s + w <= b; ++s) {
    const LineFit fit = fit_line(x, f, s, s + w);
    if (fit.slope > elastic.slope) {
      elastic = fit;
      seg.elastic_begin = s;
    }
  }
  seg.elastic_end = seg.elastic_begin + w;
  if (!(elastic.slope > 0.0))
    throw DataError(name + ": the loading part does not rise between " + fmt(100 * opt.elastic_low) + " % and " +
                    fmt(100 * opt.elastic_high) + " % of F_max (steepest slope " + fmt(elastic.slope) + " N/m)");
  out.stiffness = elastic.slope;

  // Toe correction (toe compensation of ASTM D790): the elastic line's intercept with F = 0 is the
  // corrected zero of displacement. A curve that starts already loaded (intercept before its origin) keeps
  // its displacements.
  out.toe_shift = std::max(0.0, -elastic.intercept / elastic.slope);
  out.displacement.resize(n);
  for (std::size_t i = 0; i < n; ++i) out.displacement[i] = x[i] - out.toe_shift;
  const std::vector<double>& xc = out.displacement;
  while (seg.toe_end < seg.elastic_begin && xc[seg.toe_end] < 0.0) ++seg.toe_end;

  // Peak region: contiguous around the maximum while F >= peak_band * F_max.
  const double band_force = opt.peak_band * out.f_max;
  seg.peak_begin = p;
  while (seg.peak_begin > seg.elastic_end && f[seg.peak_begin - 1] >= band_force) --seg.peak_begin;
  seg.peak_end = p + 1;
  while (seg.peak_end < n && f[seg.peak_end] >= band_force) ++seg.peak_end;

  out.displacement_at_peak = xc[p];
  out.pre_peak_energy = trapezoid(xc, f, 0, p, 0.0);
  out.post_peak_energy = trapezoid(xc, f, p, n - 1);

  // Secondary peaks after the peak region, by topographic prominence (the definition of scipy.signal's
  // peak_prominences): the height above the higher of the lowest points between the peak and the nearest
  // higher point on either side, or the curve's end where there is none.
  const double min_prominence = opt.min_prominence * out.f_max;
  for (std::size_t i = std::max<std::size_t>(seg.peak_end, 1); i + 1 < n; ++i) {
    if (!(f[i] > f[i - 1])) continue;
    std::size_t j = i;  // a flat top counts once, at its first point
    while (j + 1 < n && f[j + 1] == f[i]) ++j;
    if (j + 1 >= n || !(f[j + 1] < f[i])) continue;
    const double h = f[i];
    double left_min = h, right_min = h;
    for (std::size_t k = i; k-- > 0 && f[k] <= h;) left_min = std::min(left_min, f[k]);
    for (std::size_t k = j + 1; k < n && f[k] <= h; ++k) right_min = std::min(right_min, f[k]);
    const double prominence = h - std::max(left_min, right_min);
    if (prominence >= min_prominence) {
      ++out.secondary_count;
      if (h > out.secondary_peak) {
        out.secondary_peak = h;
        out.secondary_prominence = prominence;
        out.secondary_displacement = xc[i];
      }
    }
    i = j;
  }

  // Point noise over the loading part before the peak region, where the force is smooth (a fracture's drops
  // after the peak are not noise); the whole curve when that part is short.
  std::size_t noise_end = seg.peak_begin;
  if (noise_end < 2 * kNoiseWindow) noise_end = n;
  if (noise_end >= kNoiseWindow + 2) {
    const Noise noise = estimate_noise(local_line_residuals(x, f, 0, noise_end, kNoiseWindow),
                                       static_cast<int>(kNoiseWindow));
    out.noise_sd = noise.sd;
    out.noise_ar1 = noise.rho;
  }

  // The slope's OLS standard error assumes independent points; with AR(1) noise the window holds fewer
  // independent points, and the variance grows by n / n_eff (Bayley & Hammersley 1946; Bence 1995,
  // Ecology 76, 628-639).
  out.stiffness_se = elastic.slope_se * std::sqrt(static_cast<double>(w) / effective_points(w, out.noise_ar1));
  return out;
}

double beam_modulus(double stiffness, double span, double diameter) {
  if (!(span > 0.0) || !(diameter > 0.0))
    throw std::invalid_argument("beam_modulus: span " + fmt(span) + " m and diameter " + fmt(diameter) +
                                " m must be positive");
  // Euler–Bernoulli beam, simply supported, loaded at mid-span: deflection P L^3 / (48 E I) (e.g. Gere &
  // Timoshenko, Mechanics of Materials, table of beam deflections); I = pi D^4 / 64 for a solid round section.
  const double second_moment = units::kPi * std::pow(diameter, 4) / 64.0;
  return stiffness * std::pow(span, 3) / (48.0 * second_moment);
}

}  // namespace stalklab::gap
