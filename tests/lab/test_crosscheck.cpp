// The EDEM cross-check's points and statistics (the runs themselves are `stalklab crosscheck edem`).
#include <gtest/gtest.h>

#include <cmath>

#include "lab/crosscheck.h"
#include "lab/design_table.h"

namespace stalklab::lab {
namespace {

TEST(Crosscheck, SpearmanMatchesHandComputedValuesWithTies) {
  EXPECT_NEAR(spearman({1, 2, 3, 4, 5}, {10, 20, 30, 40, 50}), 1.0, 1e-15);
  EXPECT_NEAR(spearman({1, 2, 3, 4, 5}, {5, 4, 3, 2, 1}), -1.0, 1e-15);
  // Monotone but non-linear: still 1.
  EXPECT_NEAR(spearman({1, 2, 3, 4}, {1, 8, 27, 64}), 1.0, 1e-15);
  // Ties: ranks of {1, 2, 2, 3} are {1, 2.5, 2.5, 4}; with {1, 2, 3, 4}: Pearson of the ranks = 0.9486833.
  EXPECT_NEAR(spearman({1, 2, 2, 3}, {1, 2, 3, 4}), 0.9486832980505138, 1e-12);
  EXPECT_TRUE(std::isnan(spearman({1, 1, 1}, {1, 2, 3})));
  EXPECT_THROW(spearman({1, 2}, {1}), std::invalid_argument);
}

TEST(Crosscheck, PointsComeFromThePapersTables) {
  CrosscheckSettings s;  // docs/validation/reference, from the repository root (the tests' working directory)
  const std::vector<CrosscheckPoint> points = crosscheck_points(s);
  ASSERT_EQ(points.size(), 26u);
  int bending = 0, shear = 0;
  for (const auto& p : points) (p.test == "bending" ? bending : shear) += 1;
  EXPECT_EQ(bending, 17);
  EXPECT_EQ(shear, 9);
  // Table 4 run 2: kn +1, kt -1, Rj 0 -> 9e11, 5e9, 0.185 mm; EDEM 3.63 MPa; strengths 1e7 Pa.
  const CrosscheckPoint& b2 = points[1];
  EXPECT_EQ(b2.point, 2);
  EXPECT_DOUBLE_EQ(b2.kn, 9e11);
  EXPECT_DOUBLE_EQ(b2.kt, 5e9);
  EXPECT_DOUBLE_EQ(b2.rj, 0.185e-3);
  EXPECT_DOUBLE_EQ(b2.edem, 3.63);
  EXPECT_DOUBLE_EQ(b2.sigma_max, 1e7);
  // Table 7 last row: 5.5e9, 5e9 -> 11.68 N with the calibrated stiffnesses.
  const CrosscheckPoint& s9 = points.back();
  EXPECT_EQ(s9.test, "shear");
  EXPECT_DOUBLE_EQ(s9.sigma_max, 5.5e9);
  EXPECT_DOUBLE_EQ(s9.tau_max, 5e9);
  EXPECT_DOUBLE_EQ(s9.edem, 11.68);
  EXPECT_DOUBLE_EQ(s9.kn, 7.201e11);
  const BendSpec spec = crosscheck_bend_spec(b2, s, false);
  EXPECT_DOUBLE_EQ(spec.stalk.bond.normal_stiffness, 9e11);
  EXPECT_DOUBLE_EQ(spec.stalk.particle_radius, s.particle_radius);
  EXPECT_FALSE(spec.bond_torque_feedback);
  EXPECT_DOUBLE_EQ(spec.probe_speed, s.bend_probe_speed);
  EXPECT_DOUBLE_EQ(crosscheck_shear_spec(s9, s, true).blade_speed, s.shear_blade_speed);
}

TEST(Crosscheck, MissingTableNamesTheFile) {
  CrosscheckSettings s;
  s.reference_dir = "no/such/folder";
  try {
    crosscheck_points(s);
    FAIL() << "read a missing table";
  } catch (const DesignTableError& e) {
    EXPECT_NE(std::string(e.what()).find("bending_bbd_levels.csv"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace stalklab::lab
