// The virtual tensile test (lab/tensile_test.h) against closed forms: on an FCC segment, whose bonds deform
// affinely under uniaxial stress along a cube axis (every particle is a centre of symmetry, so none rotates and
// only the bonds' axial and shear springs carry load), the modulus is the lattice's (dem::fcc_youngs_modulus) times
// the share of the nominal section its bonds fill, and Poisson's ratio is C12 / (C11 + C12) = (k_n - k_t) /
// (3 k_n + k_t) with k = k A per bond (derivation in dem/stalk_builder.cpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "dem/constants.h"
#include "lab/tensile_test.h"

namespace stalklab::lab {
namespace {

TEST(TensileTest, LineFitRecoversAKnownLine) {
  const std::vector<double> x = {0, 1, 2, 3, 4}, y = {1, 3, 5, 7, 9};
  const LineFit f = fit_line(x, y);
  EXPECT_DOUBLE_EQ(f.slope, 2.0);
  EXPECT_DOUBLE_EQ(f.intercept, 1.0);
  EXPECT_DOUBLE_EQ(f.r2, 1.0);
  // residuals (+1, -1, 0, +1, -1) around y = 2 x: slope 2 - 0.1 (their covariance with x over S_xx = 10)
  const LineFit g = fit_line(x, {2, 2, 5, 8, 8});
  EXPECT_NEAR(g.slope, 1.8, 1e-12);
  EXPECT_LT(g.r2, 1.0);
  EXPECT_EQ(fit_line({1.0}, {2.0}).slope, 0.0);
  EXPECT_EQ(fit_line({1.0, 1.0}, {2.0, 3.0}).slope, 0.0);
}

TensileSpec fcc_spec() {
  TensileSpec s;
  s.stalk.packing = dem::Packing::kFcc;
  s.stalk.particle_radius = 0.3e-3;
  s.stalk.bond.radius = 0.27e-3;
  s.stalk.length = 12e-3;
  s.grip_length = 1.5e-3;
  s.strain = 1e-3;
  s.speed = 0.02;
  s.curve_points = 60;
  return s;
}

// Measured at r 0.3 mm (606 particles): E -1.4 % from the prediction, nu 0.238 against 0.221; the differences are
// the free surface's non-affine relaxation and shrink with the particle size (at k_t / k_n = 0.33: -1.0 % and
// +0.015 at r 0.3 mm, -0.55 % and +0.005 at r 0.2 mm; with k_t = k_n, nu = 0 and E within 0.2 %). The grips' reading
// is dampingless (dem::Simulation does not damp fixed particles: a damped moving grip read 1 + alpha/2 = 1.15 times).
TEST(TensileTest, FccSegmentHasTheLatticeModulusAndPoissonRatio) {
  const TensileSpec spec = fcc_spec();
  const TensileResult r = run_tensile(spec);
  // The prediction, from the model's own bonds between the extensometer slabs: the axial-strain stiffness of the
  // bonds (k_n n_x^4 + k_t n_x^2 (1 - n_x^2)) b^2 summed over a length, over C11, is the section the lattice fills.
  const dem::StalkModel stalk = dem::build_stalk(spec.stalk);
  const dem::Model& m = *stalk.model;
  const double L = spec.stalk.length, xa = 0.25 * L, xb = 0.75 * L, b0 = 2.0 * spec.stalk.particle_radius;
  const dem::BondConstants c = m.bond_constants(0);
  double sw = 0.0;
  for (int q = 0; q < m.n_bonds(); ++q) {
    const dem::Vec3 d = m.initial_position[m.bond_j[q]] - m.initial_position[m.bond_i[q]];
    const double x1 = std::min(m.initial_position[m.bond_i[q]].x, m.initial_position[m.bond_j[q]].x);
    const double x2 = std::max(m.initial_position[m.bond_i[q]].x, m.initial_position[m.bond_j[q]].x);
    const double inside = std::min(x2, xb) - std::max(x1, xa);
    if (x2 - x1 < 1e-12 || inside <= 0.0) continue;  // along the section (no axial stiffness), or outside
    const double b2 = dem::norm2(d), nx2 = d.x * d.x / b2;
    sw += (c.kn_area * nx2 * nx2 + c.kt_area * nx2 * (1.0 - nx2)) * b2 * inside / (x2 - x1);
  }
  const double c11 = std::sqrt(2.0) * (c.kn_area + c.kt_area) / b0;
  const double filled = sw / ((xb - xa) * c11);  // [m^2]
  const double nominal = 0.25 * dem::kPi * spec.stalk.diameter * spec.stalk.diameter;
  const double e_expected = dem::fcc_youngs_modulus(c.kn_area, c.kt_area, b0) * filled / nominal;
  const double nu_expected = (c.kn_area - c.kt_area) / (3.0 * c.kn_area + c.kt_area);
  std::printf("FCC segment: E %.4g Pa (lattice over the filled section %.4g Pa; %+.2f %%), R^2 %.5f, from the grips "
              "%.4g Pa; nu %.4f (lattice %.4f); %d particles, %lld steps, kinetic/work %.2g\n",
              r.youngs_modulus, e_expected, 100.0 * (r.youngs_modulus / e_expected - 1.0), r.youngs_modulus_r2,
              r.youngs_modulus_grips, r.poisson_ratio, nu_expected, r.particles, static_cast<long long>(r.steps),
              r.kinetic_to_work_max);
  EXPECT_EQ(r.broken_bonds, 0);
  EXPECT_TRUE(r.quasi_static);
  EXPECT_GT(r.youngs_modulus_r2, 0.999);
  EXPECT_NEAR(r.youngs_modulus / e_expected, 1.0, 0.03);
  EXPECT_NEAR(r.poisson_ratio, nu_expected, 0.03);
  // The grips' travel over their gap reads softer (the grips' own end bonds and the held section near them)
  // but within a few per cent on this segment.
  EXPECT_NEAR(r.youngs_modulus_grips / r.youngs_modulus, 1.0, 0.15);
  const nlohmann::json j = r.summary(spec);
  EXPECT_EQ(j["E_Pa"].get<double>(), r.youngs_modulus);
  EXPECT_EQ(j["nu"].get<double>(), r.poisson_ratio);
  EXPECT_EQ(j["test"], "uniaxial_tension");
  EXPECT_GT(j["gauge_section_particles"].get<int>(), 100);
}

TEST(TensileTest, BadSpecNamesTheKey) {
  auto error_of = [](TensileSpec s) {
    try {
      run_tensile(s);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  TensileSpec s = fcc_spec();
  s.strain = 0.2;
  EXPECT_NE(error_of(s).find("tensile.strain"), std::string::npos);
  s = fcc_spec();
  s.grip_length = 5.5e-3;
  EXPECT_NE(error_of(s).find("tensile.grip_length"), std::string::npos);
  s = fcc_spec();
  s.grip_length = 0.1e-3;
  EXPECT_NE(error_of(s).find("tensile.grip_length"), std::string::npos);
  s = fcc_spec();
  s.speed = 0.0;
  EXPECT_NE(error_of(s).find("tensile.speed"), std::string::npos);
}

}  // namespace
}  // namespace stalklab::lab
