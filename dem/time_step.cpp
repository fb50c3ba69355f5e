#include "dem/time_step.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "dem/constants.h"

namespace stalklab::dem {

std::string TimeStepReport::describe() const {
  char buf[256];
  char hz[32] = "n/a";
  if (hertz > 0.0) std::snprintf(hz, sizeof hz, "%.3e s", hertz);
  std::snprintf(buf, sizeof buf, "dt limit %.3e s (%s): rayleigh %.3e s, bond %.3e s, hertz %s", limit,
                limiting.c_str(), rayleigh, bond, hz);
  return buf;
}

TimeStepReport critical_time_step(const Model& m, const std::vector<Wall>& walls, const TimeStepPolicy& policy) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  TimeStepReport r;
  r.rayleigh = r.bond = r.hertz = kInf;
  const int n = m.n_particles();

  for (int i = 0; i < n; ++i) {
    const Material& mat = m.materials[m.material[i]];
    const double rho = mat.density * m.mass_scale[i];
    const double g = mat.youngs_modulus / (2.0 * (1.0 + mat.poisson_ratio));
    const double t = kPi * m.radius[i] * std::sqrt(rho / g) / (kRayleighNuSlope * mat.poisson_ratio + kRayleighOffset);
    r.rayleigh = std::min(r.rayleigh, policy.rayleigh_fraction * t);
  }

  // Bond step. Per particle, Gershgorin's bound on the mass-normalised stiffness: omega^2 <= 2 sum(k)/m for the
  // translational and 2 sum(k_rot)/I for the rotational degrees of freedom, where a shear spring at lever arm l
  // adds k_t A l (l_i + l_j) to the rotational stiffness. Central differences are stable for dt < 2/omega.
  std::vector<double> k_trans(n, 0.0), k_rot(n, 0.0);
  for (int b = 0; b < m.n_bonds(); ++b) {
    const int i = m.bond_i[b], j = m.bond_j[b];
    const double d = m.bond_rest_length[b];
    const double li = 0.5 * (d + m.radius[i] - m.radius[j]), lj = d - li;
    const BondConstants& c = m.bond_types[m.bond_type[b]];
    const double kt = std::max(c.kn_area, c.kt_area);
    const double kr = std::max(c.kn_inertia, c.kt_polar);
    k_trans[i] += kt;
    k_trans[j] += kt;
    k_rot[i] += kr + c.kt_area * li * d;
    k_rot[j] += kr + c.kt_area * lj * d;
  }
  for (int i = 0; i < n; ++i) {
    if (k_trans[i] > 0.0) r.bond = std::min(r.bond, 2.0 / std::sqrt(2.0 * k_trans[i] * m.inv_mass[i]));
    if (k_rot[i] > 0.0) r.bond = std::min(r.bond, 2.0 / std::sqrt(2.0 * k_rot[i] * m.inv_inertia[i]));
  }
  r.bond *= policy.bond_fraction;

  if (policy.max_relative_speed > 0.0 && n > 0) {
    const double v = policy.max_relative_speed;
    auto duration = [&](double m_eff, double r_eff, double e_star) {
      return kHertzDurationFactor * std::pow(m_eff * m_eff / (r_eff * e_star * e_star * v), 0.2);
    };
    // The smallest, lightest particle decides; against its own kind and against every wall material.
    int i_min = 0;
    for (int i = 1; i < n; ++i)
      if (m.mass[i] < m.mass[i_min]) i_min = i;
    const double mi = m.mass[i_min], ri = m.radius[i_min];
    const MaterialIndex a = m.material[i_min];
    double tc = duration(0.5 * mi, 0.5 * ri, m.coefficients(a, a).e_star);
    for (const Wall& w : walls) tc = std::min(tc, duration(mi, ri, m.coefficients(a, w.material).e_star));
    r.hertz = tc / policy.hertz_steps_per_contact;
  }

  r.limit = r.rayleigh;
  r.limiting = "rayleigh";
  if (r.bond < r.limit) { r.limit = r.bond; r.limiting = "bond"; }
  if (r.hertz < r.limit) { r.limit = r.hertz; r.limiting = "hertz"; }
  if (!std::isfinite(r.bond)) r.bond = 0.0;
  if (!std::isfinite(r.hertz)) r.hertz = 0.0;
  return r;
}

}  // namespace stalklab::dem
