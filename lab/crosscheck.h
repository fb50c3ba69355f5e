// The EDEM cross-check: StalkLab's bending and shear protocols at the paper's design points (Tables 3-4 and 6-7),
// beside EDEM's published responses, with and without bond torque feedback. This file holds the points, the
// protocol settings for each and the statistics; `stalklab crosscheck edem` (apps/cmd_crosscheck.cpp) runs them,
// caches each run and writes docs/validation/.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "lab/bend_test.h"
#include "lab/shear_test.h"

namespace stalklab::lab {

struct CrosscheckSettings {
  std::filesystem::path reference_dir = "docs/validation/reference";  // the paper's tables (see its README)
  // Particle size and packing are not in the paper; the cross-check compares trends, so it uses a coarser
  // packing than the default stalk (0.2 mm) to keep its 52 runs near half an hour on 2 cores.
  double particle_radius = 0.3e-3;      // [m]
  double bending_strength = 1e7;        // [Pa] sigma_max = tau_max of the Table 4 runs (paper)
  // [m/s] blade speed of the shear points: faster than the shear protocol's default (0.1 m/s), which makes the
  // forces rate-dependent (upper bounds) but does not change what the cross-check shows (docs/validation/).
  double shear_blade_speed = 0.4;
  // [m/s] probe speed of the bending points: faster than the bending protocol's default (0.1 m/s), as the
  // cross-check compares trends across the design points; at half this speed its F_max moved by -1.4 % at the
  // centre point and -2.8 % at point 1 (docs/validation/edem_crosscheck.md), far less than the points differ.
  double bend_probe_speed = 0.4;
  void validate() const;                // throws std::invalid_argument naming the key
};

struct CrosscheckPoint {
  std::string test;                     // "bending" | "shear"
  int point = 0;                        // run number in the paper's table (1-based)
  double kn = 0, kt = 0, rj = 0, sigma_max = 0, tau_max = 0;  // [N/m^3, N/m^3, m, Pa, Pa]
  double edem = 0;                      // EDEM's response in `unit`
  std::string unit;                     // "MPa" (bending strength) | "N" (maximum shear force)
  std::string key() const { return test + "_" + std::to_string(point); }
};

// The 17 bending and 9 shear points with EDEM's responses, from the reference tables. Throws DesignTableError
// naming the file when a table is missing or malformed.
std::vector<CrosscheckPoint> crosscheck_points(const CrosscheckSettings& settings);

// The protocol specs of a point (default stalk and rig, the point's bond parameters, the cross-check's packing).
BendSpec crosscheck_bend_spec(const CrosscheckPoint& p, const CrosscheckSettings& s, bool torque_feedback);
ShearSpec crosscheck_shear_spec(const CrosscheckPoint& p, const CrosscheckSettings& s, bool torque_feedback);

// Spearman rank correlation of two equally long samples (ties get their average rank). NaN when either sample
// is constant or shorter than 2.
double spearman(const std::vector<double>& a, const std::vector<double>& b);

}  // namespace stalklab::lab
