#include "lab/crosscheck.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include "common/ranks.h"
#include "lab/design_table.h"

namespace stalklab::lab {
namespace {

// Level of a coded factor (-1, 0, 1) from a levels table.
double level(const DesignTable& levels, const std::string& column, double code) {
  const auto& codes = levels.column("code");
  const auto& values = levels.column(column);
  for (std::size_t r = 0; r < codes.size(); ++r)
    if (codes[r] == code) return values[r];
  throw DesignTableError(levels.source + ": no level with code " + std::to_string(code) + " for " + column +
                         " (valid codes: -1, 0, 1)");
}

}  // namespace

void CrosscheckSettings::validate() const {
  if (!(particle_radius > 0.0))
    throw std::invalid_argument("crosscheck.particle_radius = " + std::to_string(particle_radius) + " (valid: > 0 m)");
  if (!(shear_blade_speed > 0.0))
    throw std::invalid_argument("crosscheck.shear_blade_speed = " + std::to_string(shear_blade_speed) +
                                " (valid: > 0 m/s)");
  if (!(bend_probe_speed > 0.0))
    throw std::invalid_argument("crosscheck.bend_probe_speed = " + std::to_string(bend_probe_speed) +
                                " (valid: > 0 m/s)");
  if (!(bending_strength > 0.0))
    throw std::invalid_argument("crosscheck.bending_strength = " + std::to_string(bending_strength) +
                                " (valid: > 0 Pa)");
}

std::vector<CrosscheckPoint> crosscheck_points(const CrosscheckSettings& s) {
  s.validate();
  std::vector<CrosscheckPoint> points;
  const DesignTable levels = read_design_table(s.reference_dir / "bending_bbd_levels.csv");
  const DesignTable bend = read_design_table(s.reference_dir / "bending_bbd_results_edem.csv");
  const dem::BondParams calibrated;
  for (std::size_t r = 0; r < bend.num_rows(); ++r) {
    CrosscheckPoint p;
    p.test = "bending";
    p.point = static_cast<int>(bend.column("run")[r]);
    p.kn = level(levels, "kn_N_per_m3", bend.column("kn_code")[r]);
    p.kt = level(levels, "kt_N_per_m3", bend.column("kt_code")[r]);
    p.rj = level(levels, "Rj_m", bend.column("Rj_code")[r]);
    p.sigma_max = p.tau_max = s.bending_strength;
    p.edem = bend.column("sigma_c_MPa")[r];
    p.unit = "MPa";
    points.push_back(p);
  }
  const DesignTable shear = read_design_table(s.reference_dir / "shear_results_edem.csv");
  for (std::size_t r = 0; r < shear.num_rows(); ++r) {
    CrosscheckPoint p;
    p.test = "shear";
    p.point = static_cast<int>(r) + 1;
    p.kn = calibrated.normal_stiffness;
    p.kt = calibrated.shear_stiffness;
    p.rj = calibrated.radius;
    p.sigma_max = shear.column("sigma_max_Pa")[r];
    p.tau_max = shear.column("tau_max_Pa")[r];
    p.edem = shear.column("Fc_N")[r];
    p.unit = std::string("N");  // (a literal assignment trips GCC 12 bug 105329, a false -Wrestrict)
    points.push_back(p);
  }
  return points;
}

namespace {
void apply_point(dem::StalkSpec& stalk, const CrosscheckPoint& p, const CrosscheckSettings& s) {
  stalk.particle_radius = s.particle_radius;
  stalk.bond.normal_stiffness = p.kn;
  stalk.bond.shear_stiffness = p.kt;
  stalk.bond.radius = p.rj;
  stalk.bond.tensile_strength = p.sigma_max;
  stalk.bond.shear_strength = p.tau_max;
}
}  // namespace

BendSpec crosscheck_bend_spec(const CrosscheckPoint& p, const CrosscheckSettings& s, bool torque_feedback) {
  BendSpec spec;
  apply_point(spec.stalk, p, s);
  spec.probe_speed = s.bend_probe_speed;
  spec.bond_torque_feedback = torque_feedback;
  return spec;
}

ShearSpec crosscheck_shear_spec(const CrosscheckPoint& p, const CrosscheckSettings& s, bool torque_feedback) {
  ShearSpec spec;
  apply_point(spec.stalk, p, s);
  spec.blade_speed = s.shear_blade_speed;
  spec.bond_torque_feedback = torque_feedback;
  return spec;
}

double spearman(const std::vector<double>& a, const std::vector<double>& b) { return ranks::spearman(a, b); }

}  // namespace stalklab::lab
