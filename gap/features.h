// Features of one force–displacement curve, the same for a measured and a simulated curve: toe correction,
// segmentation into phases, and the figures the diagnosis compares per phase.
//
// Toe correction (ASTM D790-style): the elastic slope k is the least-squares line over the steepest window of
// the loading part between 10 % and 60 % of F_max (window = FeatureOptions::elastic_window of the pre-peak
// points); its intercept with F = 0 is the toe end, and displacements are shifted so that it is zero.
// Phases along the (corrected) displacement:
//   toe       [0, toe end)                      before the stiffness is developed
//   elastic   the fitted window                  slope k
//   pre-peak  from the window's end to the peak region's start (the curve bends over: damage)
//   peak      the points with F >= peak_band * F_max around the maximum
//   post-peak after the peak region to the end (softening, secondary peaks)
//   (the elastic phase runs from the toe end; the fitted window lies inside it)
// Secondary peaks: local maxima after the peak region whose prominence (height above the higher of the two
// minima to the neighbouring higher peaks or the curve's ends) is >= min_prominence * F_max.
// Energies: trapezoid rule on the corrected curve, pre-peak from the corrected zero (toe points before it left
// out) to the peak index. Noise: residuals about the 11-point local line over the loading part before the peak
// region (the whole curve when that is short), read as AR(1) noise: the line's own filtering is undone, so
// noise_sd and noise_ar1 are those of the noise itself (|rho| clamped at 0.9).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "gap/dataset.h"

namespace stalklab::gap {

enum class Phase { kToe, kElastic, kPrePeak, kPeak, kPostPeak };
const char* to_string(Phase p);  // "toe" | "elastic" | "pre-peak" | "peak" | "post-peak"
inline constexpr int kPhaseCount = 5;

struct FeatureOptions {
  double elastic_low = 0.10;        // fraction of F_max where the elastic window search starts
  double elastic_high = 0.60;       // ... and ends
  double elastic_window = 0.25;     // window length as a fraction of the points between low and high (>= 5 points)
  double peak_band = 0.95;          // peak region: F >= this * F_max, contiguous around the maximum
  double min_prominence = 0.10;     // secondary peak: prominence >= this * F_max
  double smooth = 0.0;              // [m] centred moving average over this displacement before features (0: none)
};

struct Segmentation {
  std::size_t toe_end = 0;          // first index of each phase (indices into the corrected curve)
  std::size_t elastic_begin = 0, elastic_end = 0;   // [begin, end)
  std::size_t peak_begin = 0, peak_end = 0;         // [begin, end)
  std::size_t peak_index = 0;                       // of F_max
  Phase phase_of(std::size_t i) const;
};

struct CurveFeatures {
  double toe_shift = 0.0;           // [m] displacement removed by the toe correction (>= 0)
  double stiffness = 0.0;           // [N/m] elastic slope k
  double stiffness_se = 0.0;        // [N/m] its standard error, corrected for autocorrelated points (AR(1))
  double f_max = 0.0;               // [N]
  double displacement_at_peak = 0.0;  // [m] after toe correction
  double pre_peak_energy = 0.0;     // [J] area under the corrected curve up to the peak
  double post_peak_energy = 0.0;    // [J] area after the peak index to the curve's end
  double secondary_peak = 0.0;      // [N] highest secondary peak (0: none)
  double secondary_prominence = 0.0;  // [N]
  double secondary_displacement = 0.0;  // [m]
  int secondary_count = 0;
  double noise_sd = 0.0;            // [N] SD of the force about a local line (the curve's point noise)
  double noise_ar1 = 0.0;           // lag-1 autocorrelation of that noise
  Segmentation segments;
  std::vector<double> displacement; // [m] corrected
  std::vector<double> force;        // [N]
};

// Throws DataError naming the curve when it has fewer than 10 points, no positive force, or a non-increasing
// displacement over the loading part.
CurveFeatures extract_features(const Curve& c, const FeatureOptions& opt = {});

// Bending modulus of a round beam from the elastic slope (three-point bending, Euler–Bernoulli):
// E = k L^3 / (48 I), I = pi D^4 / 64 [Pa].
double beam_modulus(double stiffness, double span, double diameter);

}  // namespace stalklab::gap
