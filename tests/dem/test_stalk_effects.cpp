// The stalk builder's model extensions (candidate unmodelled effects of the gap diagnosis, each off by default):
// bond-strength scatter (Weibull), taper and ovality, against closed forms.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "dem/constants.h"
#include "dem/simulation.h"
#include "dem/stalk_builder.h"
#include "dem/strength_scatter.h"
#include "lab/three_point_rig.h"

namespace stalklab::dem {
namespace {

constexpr double kInside = 1e-9;  // [m] how far a particle may reach past the surface (rounding)

// Closed forms of the mean-one Weibull distribution of modulus m (Weibull 1951): lambda = 1 / Gamma(1 + 1/m),
// P(w <= x) = 1 - exp(-(x/lambda)^m), CV = sqrt(Gamma(1 + 2/m) / Gamma(1 + 1/m)^2 - 1).
double closed_form_cv(double m) {
  const double g1 = std::tgamma(1.0 + 1.0 / m);
  return std::sqrt(std::tgamma(1.0 + 2.0 / m) / (g1 * g1) - 1.0);
}
double closed_form_cdf(double m, double x) {
  const double lambda = 1.0 / std::tgamma(1.0 + 1.0 / m);
  return 1.0 - std::exp(-std::pow(x / lambda, m));
}

std::vector<double> factors_of(const Model& m) {
  std::vector<double> w(static_cast<std::size_t>(m.n_bonds()));
  for (int b = 0; b < m.n_bonds(); ++b) w[static_cast<std::size_t>(b)] = m.strength_factor(b);
  return w;
}

// The closed form itself against tabulated values (Gamma(5/3) = 0.902745, Gamma(4/3) = 0.892980; Gamma(5/4) =
// 0.906402, Gamma(9/8) = 0.941743), and the header's functions against the closed form.
TEST(StalkEffects, WeibullClosedFormMatchesTabulatedGammaValues) {
  EXPECT_NEAR(closed_form_cv(3.0), std::sqrt(0.902745 / (0.892980 * 0.892980) - 1.0), 1e-5);
  EXPECT_NEAR(closed_form_cv(8.0), std::sqrt(0.906402 / (0.941743 * 0.941743) - 1.0), 1e-5);
  for (const double m : {0.5, 1.0, 3.0, 8.0, 50.0}) {
    EXPECT_NEAR(weibull_cv(m), closed_form_cv(m), 1e-14 * closed_form_cv(m)) << m;
    for (const double u : {0.01, 0.3, 0.5, 0.9, 0.999})  // the quantile inverts the CDF
      EXPECT_NEAR(closed_form_cdf(m, weibull_unit_mean_quantile(m, u)), u, 1e-12) << m << " " << u;
  }
  EXPECT_DOUBLE_EQ(weibull_cv(1.0), 1.0);  // the exponential distribution
}

// A built stalk's bond-strength factors (default FCC stalk, 40 000 bonds) have mean 1 within sampling error, the
// closed-form CV within 3 % and the closed-form CDF at three points; each bond's sigma_max and tau_max are its
// population's times its factor.
TEST(StalkEffects, WeibullStrengthFactorsHaveMeanOneAndTheClosedFormScatter) {
  for (const double m : {3.0, 8.0}) {
    StalkSpec spec;
    spec.strength_weibull_modulus = m;
    spec.strength_weibull_seed = 7;
    const StalkModel stalk = build_stalk(spec);
    const Model& model = *stalk.model;
    const std::vector<double> w = factors_of(model);
    const double n = static_cast<double>(w.size());
    ASSERT_GT(n, 3e4);
    double mean = 0.0, var = 0.0;
    for (double v : w) mean += v / n;
    for (double v : w) var += (v - mean) * (v - mean) / (n - 1.0);
    const double cv = std::sqrt(var) / mean, cv0 = closed_form_cv(m);
    EXPECT_NEAR(mean, 1.0, 4.0 * cv0 / std::sqrt(n)) << "m = " << m;  // four standard errors
    EXPECT_NEAR(cv / cv0, 1.0, 0.03) << "m = " << m << ": CV " << cv << ", closed form " << cv0;
    for (const double x : {0.5, 1.0, 1.5}) {
      const double p = closed_form_cdf(m, x);
      const double frac = static_cast<double>(std::count_if(w.begin(), w.end(), [&](double v) { return v <= x; })) / n;
      EXPECT_NEAR(frac, p, 4.0 * std::sqrt(p * (1.0 - p) / n) + 1.0 / n) << "m = " << m << ", P(w <= " << x << ")";
    }
    for (int b = 0; b < model.n_bonds(); ++b) {
      const BondConstants& type = model.bond_types[model.bond_type[b]];
      ASSERT_EQ(model.bond_constants(b).sigma_max, type.sigma_max * w[b]) << b;
      ASSERT_EQ(model.bond_constants(b).tau_max, type.tau_max * w[b]) << b;
      ASSERT_EQ(model.bond_constants(b).kn_area, type.kn_area) << b;  // stiffness untouched
    }
    EXPECT_NEAR(stalk.stats.strength_factor_mean, mean, 1e-12);
    EXPECT_NEAR(stalk.stats.strength_factor_cv, cv, 1e-12);
  }
}

// The factors are the same on a rebuild and on any thread count, follow only the seed and the bond's two
// particles (not the bond order), and apply on top of the rind and axial populations without changing them.
TEST(StalkEffects, WeibullFactorsAreReproducibleAndFollowOnlyTheSeedAndThePair) {
  StalkSpec spec;
  spec.length = 10e-3;
  spec.strength_weibull_modulus = 5.0;
  spec.strength_weibull_seed = 3;
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  const StalkModel one = build_stalk(spec);
  omp_set_num_threads(2);
  const StalkModel two = build_stalk(spec);
  omp_set_num_threads(saved);
  const StalkModel again = build_stalk(spec);
  const std::vector<double> w = factors_of(*one.model);
  EXPECT_EQ(w, factors_of(*two.model));
  EXPECT_EQ(w, factors_of(*again.model));
  for (int b = 0; b < one.model->n_bonds(); ++b)
    ASSERT_EQ(w[b], weibull_strength_factor(5.0, 3, one.model->bond_i[b], one.model->bond_j[b])) << b;

  StalkSpec reseeded = spec;
  reseeded.strength_weibull_seed = 4;
  const std::vector<double> w4 = factors_of(*build_stalk(reseeded).model);
  ASSERT_EQ(w4.size(), w.size());
  int same = 0;
  for (std::size_t b = 0; b < w.size(); ++b) same += w[b] == w4[b];
  EXPECT_EQ(same, 0) << "another seed draws other factors";

  StalkSpec populations = spec;
  populations.rind_strength_factor = 2.0;
  populations.axial_bond_angle = 0.5;
  populations.axial_tensile_strength_factor = 3.0;
  const StalkModel pop = build_stalk(populations);
  StalkSpec plain_populations = populations;
  plain_populations.strength_weibull_modulus = 0.0;
  const StalkModel base = build_stalk(plain_populations);
  ASSERT_EQ(pop.model->n_bonds(), base.model->n_bonds());
  EXPECT_EQ(factors_of(*pop.model), w);  // the same network, the same factors
  for (int b = 0; b < pop.model->n_bonds(); ++b) {
    ASSERT_EQ(pop.model->bond_constants(b).sigma_max, base.model->bond_constants(b).sigma_max * w[b]) << b;
    ASSERT_EQ(pop.model->bond_constants(b).tau_max, base.model->bond_constants(b).tau_max * w[b]) << b;
  }
}

// m = 0 (the default): no factor array, every bond exactly its population's strengths.
TEST(StalkEffects, NoScatterLeavesEveryBondItsPopulationsStrengths) {
  StalkSpec spec;
  spec.length = 10e-3;
  spec.rind_strength_factor = 2.0;
  const StalkModel stalk = build_stalk(spec);
  const Model& m = *stalk.model;
  EXPECT_TRUE(m.bond_strength_factor.empty());
  for (int b = 0; b < m.n_bonds(); ++b) {
    ASSERT_EQ(m.strength_factor(b), 1.0);
    ASSERT_EQ(m.bond_constants(b).sigma_max, m.bond_types[m.bond_type[b]].sigma_max);
    ASSERT_EQ(m.bond_constants(b).tau_max, m.bond_types[m.bond_type[b]].tau_max);
  }
  EXPECT_EQ(stalk.stats.strength_factor_mean, 1.0);
  EXPECT_EQ(stalk.stats.strength_factor_cv, 0.0);
}

// A weak stalk with scattered strengths in the bending rig (fast probe, bonds breaking): the same state hash on 1
// and 2 threads, and not that of the stalk without scatter.
TEST(StalkEffects, ScatteredStalkRunsToTheSameStateOnAnyThreadCount) {
  auto run = [](double modulus) {
    StalkSpec spec;
    spec.length = 9e-3;
    spec.bond.tensile_strength = 3e6;
    spec.bond.shear_strength = 3e6;
    spec.strength_weibull_modulus = modulus;
    const StalkModel stalk = build_stalk(spec);
    SimulationSettings set;
    set.time_step.max_relative_speed = 2.0;
    set.local_damping = 0.1;
    Simulation sim(stalk.model, set);
    lab::ThreePointRigSpec rig;
    rig.span = 7e-3;
    rig.material = stalk.tool_material;
    lab::LoadProfile profile;
    profile.speed = 2.0;
    profile.ramp = 0.0;
    const lab::ThreePointRig r = lab::make_three_point_rig(sim, rig, profile, lab::RigGeometry::kWalls);
    sim.initialize();
    for (int k = 0; k < 1000; ++k) {
      if (r.driver.before_step) r.driver.before_step((k + 0.5) * sim.dt());
      sim.step();
    }
    return std::pair<std::uint64_t, std::size_t>{sim.state_hash(), sim.breaks().size()};
  };
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  const auto one = run(3.0);
  omp_set_num_threads(2);
  const auto two = run(3.0);
  omp_set_num_threads(saved);
  EXPECT_GT(one.second, 0u) << "the run should break bonds";
  EXPECT_EQ(one, two);
  EXPECT_NE(run(0.0).first, one.first);
}

// The local radius of a tapered stalk: R(x) = D/2 (1 + t (x/L - 1/2)).
double local_radius(const StalkSpec& s, double x) { return 0.5 * s.diameter * (1.0 + s.taper * (x / s.length - 0.5)); }

// A tapered stalk (t = +-0.4: the ends' radii differ by 0.74 mm, 3.7 particle radii) on both packings, with a
// fine zone on the random one: no sphere reaches past the local surface, and in the first and last 10 % of the
// length the outermost spheres reach it within one packing step (random: a particle radius, the relaxation
// pushes them against it; FCC: the lattice's plane spacing sqrt(2) r); the rind is every particle reaching within
// rind_thickness of the local surface; the random packing's particles per length follow the area, (D(x)/D)^2.
TEST(StalkEffects, TaperedStalkFollowsTheLocalDiameter) {
  struct Case {
    const char* name;
    Packing packing;
    double length, taper, fine_radius;
  };
  const Case cases[] = {{"fcc", Packing::kFcc, 43.84e-3, 0.4, 0.0},
                        {"fcc, negative taper", Packing::kFcc, 43.84e-3, -0.4, 0.0},
                        {"random", Packing::kRandomDense, 12e-3, 0.4, 0.0},
                        {"random with a fine zone", Packing::kRandomDense, 12e-3, -0.4, 0.15e-3}};
  for (const Case& c : cases) {
    StalkSpec spec;
    spec.packing = c.packing;
    spec.length = c.length;
    spec.taper = c.taper;
    spec.fine_radius = c.fine_radius;
    spec.fine_width = 2e-3;
    spec.fine_transition = 0.5e-3;
    const StalkModel stalk = build_stalk(spec);
    const Model& m = *stalk.model;
    const double L = spec.length, r = spec.particle_radius;
    const double step = c.packing == Packing::kFcc ? std::sqrt(2.0) * r : r;
    const std::uint16_t rind = 1;
    ASSERT_EQ(m.groups[rind].name, "rind");
    double outer[2] = {-1.0, -1.0};  // the largest rho + r_i - R(x) in the first and the last 10 %
    int count[2] = {0, 0};
    for (int i = 0; i < m.n_particles(); ++i) {
      const Vec3& p = m.initial_position[i];
      const double reach = std::hypot(p.y, p.z) + m.radius[i], R = local_radius(spec, p.x);
      ASSERT_LE(reach, R + kInside) << c.name << ": particle " << i << " at x = " << p.x;
      ASSERT_EQ(m.group[i] == rind, reach >= R - spec.rind_thickness) << c.name << ": particle " << i;
      for (int end = 0; end < 2; ++end) {
        if ((end == 0 && p.x < 0.1 * L) || (end == 1 && p.x > 0.9 * L)) {
          outer[end] = std::max(outer[end], reach - R);
          ++count[end];
        }
      }
    }
    for (int end = 0; end < 2; ++end)
      EXPECT_GE(outer[end], -step) << c.name << (end ? ": last" : ": first") << " 10 %";
    if (c.packing == Packing::kRandomDense && c.fine_radius == 0.0) {
      // Particles per slice over the slices' volumes pi R^2 \int f^2 dx (f = D(x)/D linear): equal within 10 %.
      auto volume = [&](double x0, double x1) {
        const double f0 = local_radius(spec, x0) / (0.5 * spec.diameter), f1 = local_radius(spec, x1) / (0.5 * spec.diameter);
        return (x1 - x0) * (f0 * f0 + f0 * f1 + f1 * f1) / 3.0;
      };
      const double ratio = (count[1] / volume(0.9 * L, L)) / (count[0] / volume(0.0, 0.1 * L));
      EXPECT_NEAR(ratio, 1.0, 0.1) << c.name << ": " << count[0] << " and " << count[1] << " particles";
    }
    const double R = 0.5 * spec.diameter;
    EXPECT_NEAR(stalk.stats.real_mass / (spec.material.density * kPi * R * R * L * (1.0 + c.taper * c.taper / 12.0)),
                1.0, 1e-12);
    EXPECT_NEAR(spec.diameter_at(L) - spec.diameter_at(0.0), c.taper * spec.diameter, 1e-15) << c.name;
  }
}

// The support function of the spheres' hull in the direction theta, h = max_i (y_i cos + z_i sin + r_i).
double support(const Model& m, double theta) {
  double h = -std::numeric_limits<double>::max();
  for (int i = 0; i < m.n_particles(); ++i)
    h = std::max(h, m.initial_position[i].y * std::cos(theta) + m.initial_position[i].z * std::sin(theta) + m.radius[i]);
  return h;
}

// An oval stalk (e = 0.2: a = 1.225 R along y, b = 0.816 R along z, a b = R^2) on both packings, with a fine zone
// on the random one: no sphere reaches past the ellipse, the extents along y and z match 2a and 2b within one
// packing step, and on the random packing (whose relaxation presses the outer spheres against the surface) the
// hull's support function is the ellipse's, h(theta)^2 = a^2 cos^2 + b^2 sin^2, within half a radius, and the
// semi-axes fitted to it keep the circle's area, a b = D^2/4, within 2 %.
TEST(StalkEffects, OvalStalkHasTheEllipsesExtentsAndKeepsTheArea) {
  struct Case {
    const char* name;
    Packing packing;
    double fine_radius;
  };
  const Case cases[] = {{"fcc", Packing::kFcc, 0.0},
                        {"random", Packing::kRandomDense, 0.0},
                        {"random with a fine zone", Packing::kRandomDense, 0.15e-3}};
  for (const Case& c : cases) {
    StalkSpec spec;
    spec.packing = c.packing;
    spec.length = 8e-3;
    spec.ovality = 0.2;
    spec.fine_radius = c.fine_radius;
    spec.fine_width = 2e-3;
    spec.fine_transition = 0.5e-3;
    const StalkModel stalk = build_stalk(spec);
    const Model& m = *stalk.model;
    const double R = 0.5 * spec.diameter, r = spec.particle_radius;
    const double a = R * std::sqrt(1.2 / 0.8), b = R * std::sqrt(0.8 / 1.2);
    EXPECT_NEAR(spec.half_width_y(0.0), a, 1e-15);
    EXPECT_NEAR(spec.half_width_z(0.0), b, 1e-15);
    const double step = c.packing == Packing::kFcc ? std::sqrt(2.0) * r : r;
    double ext_y = 0.0, ext_z = 0.0;
    for (int i = 0; i < m.n_particles(); ++i) {
      const Vec3& p = m.initial_position[i];
      ext_y = std::max(ext_y, std::abs(p.y) + m.radius[i]);
      ext_z = std::max(ext_z, std::abs(p.z) + m.radius[i]);
      // The sphere lies in the ellipse: its centre at depth >= r_i (for the closed-form check, the centre lies in
      // the ellipse shrunk by r_i along each axis scaled, a necessary condition).
      ASSERT_LE(std::pow(p.y / (a - m.radius[i] + kInside), 2) + std::pow(p.z / (b - m.radius[i] + kInside), 2),
                1.0 + 1e-9) << c.name << ": particle " << i;
    }
    EXPECT_LE(ext_y, a + kInside) << c.name;
    EXPECT_LE(ext_z, b + kInside) << c.name;
    EXPECT_GE(ext_y, a - step) << c.name;
    EXPECT_GE(ext_z, b - step) << c.name;
    if (c.packing == Packing::kRandomDense) {
      // Least squares of h^2 = A cos^2 + B sin^2 over 72 directions.
      double s_cc = 0, s_ss = 0, s_cs = 0, s_hc = 0, s_hs = 0;
      for (int k = 0; k < 72; ++k) {
        const double th = 2.0 * kPi * k / 72.0, h = support(m, th);
        const double cc = std::cos(th) * std::cos(th), ss = std::sin(th) * std::sin(th);
        EXPECT_NEAR(h, std::sqrt(a * a * cc + b * b * ss), 0.5 * r) << c.name << ": theta " << th;
        s_cc += cc * cc, s_ss += ss * ss, s_cs += cc * ss, s_hc += h * h * cc, s_hs += h * h * ss;
      }
      const double det = s_cc * s_ss - s_cs * s_cs;
      const double a_fit = std::sqrt((s_hc * s_ss - s_hs * s_cs) / det);
      const double b_fit = std::sqrt((s_hs * s_cc - s_hc * s_cs) / det);
      EXPECT_NEAR(a_fit * b_fit / (R * R), 1.0, 0.02) << c.name << ": fitted semi-axes " << a_fit << ", " << b_fit;
      EXPECT_NEAR(a_fit / b_fit, 1.2 / 0.8, 0.05) << c.name;
    }
  }
}

// section_depth against brute force: the distance to 400 000 points of the ellipse, for points inside and outside
// (positive inside, negative outside), and the circle's R - rho without ovality.
TEST(StalkEffects, SectionDepthIsTheDistanceToTheEllipse) {
  StalkSpec spec;
  spec.ovality = 0.3;
  spec.taper = 0.2;
  const double x = 0.3 * spec.length;
  const double a = spec.half_width_y(x), b = spec.half_width_z(x);
  constexpr int kBoundary = 400000;
  std::vector<double> by(kBoundary), bz(kBoundary);
  for (int k = 0; k < kBoundary; ++k) {
    const double t = 2.0 * kPi * k / kBoundary;
    by[k] = a * std::cos(t);
    bz[k] = b * std::sin(t);
  }
  std::uint64_t state = 12345;
  auto uniform = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) * 0x1.0p-53;
  };
  for (int q = 0; q < 300; ++q) {
    const double y = (2.0 * uniform() - 1.0) * 1.3 * a, z = (2.0 * uniform() - 1.0) * 1.3 * b;
    double best = std::numeric_limits<double>::max();
    for (int k = 0; k < kBoundary; ++k) best = std::min(best, std::hypot(by[k] - y, bz[k] - z));
    const bool inside = (y / a) * (y / a) + (z / b) * (z / b) < 1.0;
    EXPECT_NEAR(section_depth(spec, x, y, z), inside ? best : -best, 2e-9) << "(" << y << ", " << z << ")";
  }
  // On the axes, closed forms: b - |z| on the minor axis; on the major axis, for |y| < a - b^2/a (the evolute),
  // b sqrt(1 - y^2 / (a^2 - b^2)).
  EXPECT_NEAR(section_depth(spec, x, 0.0, 0.0), b, 1e-15);
  EXPECT_NEAR(section_depth(spec, x, 0.0, -0.4 * b), 0.6 * b, 1e-15);
  ASSERT_LT(0.5 * a, a - b * b / a);
  EXPECT_NEAR(section_depth(spec, x, 0.5 * a, 0.0), b * std::sqrt(1.0 - 0.25 * a * a / (a * a - b * b)), 1e-15);
  StalkSpec round;
  EXPECT_NEAR(section_depth(round, 0.01, 1e-3, 0.5e-3), 0.5 * round.diameter - std::sqrt(1.25e-6), 1e-18);
}

// Taper and ovality together on the random packing with a fine zone: every sphere in the local ellipse, the
// zone's particles finer, and the outermost spheres of the zone's slab on its surface within a fine radius.
TEST(StalkEffects, TaperAndOvalityTogetherWithAFineZone) {
  StalkSpec spec;
  spec.packing = Packing::kRandomDense;
  spec.length = 10e-3;
  spec.taper = 0.3;
  spec.ovality = 0.15;
  spec.fine_radius = 0.15e-3;
  spec.fine_width = 2e-3;
  spec.fine_transition = 0.5e-3;
  const StalkModel stalk = build_stalk(spec);
  const Model& m = *stalk.model;
  EXPECT_GT(stalk.stats.fine_particles, 0);
  const double xc = spec.fine_zone_centre();
  double ext_y = 0.0, ext_z = 0.0;
  for (int i = 0; i < m.n_particles(); ++i) {
    const Vec3& p = m.initial_position[i];
    const double a = spec.half_width_y(p.x), b = spec.half_width_z(p.x);
    ASSERT_LE(std::abs(p.y) + m.radius[i], a + kInside) << i;
    ASSERT_LE(std::abs(p.z) + m.radius[i], b + kInside) << i;
    ASSERT_GE(section_depth(spec, p.x, p.y, p.z), m.radius[i] - kInside) << i;
    if (std::abs(p.x - xc) < 0.5 * spec.fine_width) {
      ext_y = std::max(ext_y, (std::abs(p.y) + m.radius[i]) / a);
      ext_z = std::max(ext_z, (std::abs(p.z) + m.radius[i]) / b);
    }
  }
  EXPECT_GE(ext_y, 1.0 - spec.fine_radius / spec.half_width_y(xc));
  EXPECT_GE(ext_z, 1.0 - spec.fine_radius / spec.half_width_z(xc));
}

// validate() refuses each bad value, naming the field and the valid range.
TEST(StalkEffects, BadValuesNameTheFieldAndTheRange) {
  struct Case {
    const char* field;
    const char* range;
    void (*set)(StalkSpec&);
  };
  const Case cases[] = {
      {"stalk.taper", "-1 < t < 1", [](StalkSpec& s) { s.taper = 1.0; }},
      {"stalk.taper", "-1 < t < 1", [](StalkSpec& s) { s.taper = -1.2; }},
      {"stalk.taper", "-1 < t < 1", [](StalkSpec& s) { s.taper = std::nan(""); }},
      {"stalk.ovality", "0 <= e < 0.5", [](StalkSpec& s) { s.ovality = 0.5; }},
      {"stalk.ovality", "0 <= e < 0.5", [](StalkSpec& s) { s.ovality = -0.1; }},
      {"stalk.strength_weibull_modulus", "0.5 <= m <= 1000", [](StalkSpec& s) { s.strength_weibull_modulus = 0.2; }},
      {"stalk.strength_weibull_modulus", "0.5 <= m <= 1000", [](StalkSpec& s) { s.strength_weibull_modulus = -1; }},
      {"stalk.strength_weibull_modulus", "0.5 <= m <= 1000", [](StalkSpec& s) { s.strength_weibull_modulus = 2e3; }},
      // The thin end of a strongly tapered oval stalk (2.02 mm x 0.65) cannot hold a 1.6 mm particle.
      {"stalk.taper", "narrowest stalk width",
       [](StalkSpec& s) { s.particle_radius = 0.8e-3; s.taper = 0.9; s.ovality = 0.4; }},
      {"stalk.ovality", "narrowest stalk width", [](StalkSpec& s) { s.particle_radius = 1.1e-3; s.ovality = 0.49; }},
  };
  for (const Case& c : cases) {
    StalkSpec spec;
    c.set(spec);
    try {
      spec.validate();
      ADD_FAILURE() << c.field << " should be refused";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(c.field), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(c.range), std::string::npos) << e.what();
    }
  }
  StalkSpec fine;  // the limits themselves are valid
  fine.taper = -0.99;
  fine.ovality = 0.49;
  fine.strength_weibull_modulus = 0.5;
  EXPECT_NO_THROW(fine.validate());
}

}  // namespace
}  // namespace stalklab::dem
