// The vector bond kernel (dem/bond_kernel.h) computes the same physics as the scalar law (evaluate_bond +
// the bonded pair's Hertz–Mindlin contact) to rounding, on a scene that exercises every lane path: two materials
// and two bond populations (gathered, not broadcast, constants), about half of the bonded pairs overlapping,
// Coulomb slip, rolling friction of both models, bond damping, torque feedback on and off, bonds already broken
// and bonds breaking.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "dem/bond_kernel.h"
#include "dem/simulation.h"
#include "tests/dem/test_support.h"

namespace stalklab::dem {
namespace {

constexpr double kR = 0.2e-3;  // particle radius [m]

// `edem`: the weak population uses EDEM's axial-magnitude criterion and loses bonds past 1.001 (R_i + R_j), its
// formation radius; the strong one keeps the signed criterion (both paths in one block, gathered).
std::shared_ptr<const Model> jittered_lattice(std::mt19937_64& rng, bool edem = false) {
  ModelBuilder b;
  const auto soft = b.add_material(test::stalk_material());
  Material stiffer = test::stalk_material();
  stiffer.name = "stiffer";
  stiffer.youngs_modulus *= 2.0;
  const auto hard = b.add_material(stiffer);
  b.set_interaction(soft, soft, {0.5, 0.3, 0.1, RollingModel::kEdemStandard});
  b.set_interaction(hard, hard, {0.4, 0.5, 0.1, RollingModel::kTypeA});
  b.set_interaction(soft, hard, {0.5, 0.5, 0.0, RollingModel::kEdemStandard});
  // FCC with touching neighbours, jittered by +-0.3 % of r: bonds form at a range of rest lengths.
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double a = 2.0 * std::sqrt(2.0) * kR, jitter = 3e-3 * kR;
  const Vec3 basis[4] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k)
        for (const Vec3& q : basis) {
          const Vec3 p{(i + q.x) * a + jitter * u(rng), (j + q.y) * a + jitter * u(rng), (k + q.z) * a + jitter * u(rng)};
          b.add_particle(p, kR, i < 2 ? soft : hard);
        }
  BondParams weak, strong;
  weak.contact_radius_scale = strong.contact_radius_scale = 1.01;
  weak.tensile_strength = weak.shear_strength = 3e5;  // some break under the loads below
  strong.normal_stiffness *= 1.5;
  strong.tensile_strength = strong.shear_strength = 6e5;
  if (edem) {  // bonds of the weak population form within 1.001 (R_i + R_j) and are lost past it
    weak.normal_criterion = NormalCriterion::kAxialMagnitude;
    weak.contact_radius_scale = weak.separation_loss_scale = 1.001;
  }
  b.bond_material(soft, weak);
  b.bond_material(hard, strong);
  return b.build();
}

// Loads the state: displaced particles (about half of the bonded pairs overlap), random velocities and spins,
// random stored bond loads and contact springs, a few bonds already broken.
State loaded_state(const Model& m, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto random_vec = [&](double scale) { return Vec3{scale * u(rng), scale * u(rng), scale * u(rng)}; };
  State s = State::initial(m);
  for (int i = 0; i < m.n_particles(); ++i) {
    s.position[i] += random_vec(3e-3 * kR);
    s.velocity[i] = random_vec(0.05);
    s.angular_velocity[i] = random_vec(200.0);
  }
  for (int b = 0; b < m.n_bonds(); ++b) {
    s.bond_ft[b] = random_vec(0.02);   // ~ 2e5 Pa over A, the size of the axial stress of the displacements
    s.bond_mn[b] = 1e-6 * u(rng);
    s.bond_mt[b] = random_vec(1e-6);
    s.bond_broken[b] = (b % 17 == 3);
  }
  return s;
}

double largest(const std::vector<Vec3>& v) {
  double r = 0.0;
  for (const Vec3& x : v) r = std::max(r, norm(x));
  return r;
}

void expect_close(const std::vector<Vec3>& a, const std::vector<Vec3>& b, double rel, const char* what) {
  ASSERT_EQ(a.size(), b.size());
  const double scale = std::max(largest(a), 1e-300);
  double worst = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) worst = std::max(worst, norm(a[k] - b[k]) / scale);
  EXPECT_LT(worst, rel) << what;
  std::printf("%-20s largest difference %.1e of the largest value\n", what, worst);
}

void compare_kernels(bool edem) {
  std::mt19937_64 rng(11);
  const auto model = jittered_lattice(rng, edem);
  ASSERT_GT(model->n_bonds(), 300);
  ASSERT_NE(model->n_bonds() % simd::kLanes, 0) << "the scalar remainder should be covered too";
  ASSERT_GT(model->bond_types.size(), 1u);
  const State start = loaded_state(*model, rng);
  int overlapping = 0;
  for (int b = 0; b < model->n_bonds(); ++b) {
    const int i = model->bond_i[b], j = model->bond_j[b];
    overlapping += norm(start.position[j] - start.position[i]) < model->radius[i] + model->radius[j];
  }
  EXPECT_GT(overlapping, model->n_bonds() / 4);
  EXPECT_LT(overlapping, 3 * model->n_bonds() / 4);

  for (const bool feedback : {true, false}) {
    SimulationSettings set;
    set.dt = 2e-8;
    set.bond_damping_ratio = 0.05;
    set.bond_torque_feedback = feedback;
    set.vector_kernels = true;
    Simulation vec(model, set, start);
    set.vector_kernels = false;
    Simulation ref(model, set, start);
    for (int k = 0; k < 20; ++k) {
      vec.step();
      ref.step();
    }
    const State& a = vec.state();
    const State& b = ref.state();
    EXPECT_GT(vec.breaks().size(), 0u) << "some bonds should break";
    ASSERT_EQ(vec.breaks().size(), ref.breaks().size());
    for (std::size_t e = 0; e < vec.breaks().size(); ++e) {
      EXPECT_EQ(vec.breaks()[e].bond, ref.breaks()[e].bond);
      EXPECT_EQ(vec.breaks()[e].mode, ref.breaks()[e].mode);
    }
    EXPECT_EQ(a.bond_broken, b.bond_broken);
    // Rounding, compounded over 20 steps. The bond force k_n A (d - d0) cancels: d - d0 is ~1e-3 d here, so one
    // ulp of the centre distance d (5e-20 m of 0.4 mm; the kernel and the scalar law sum the dot product in
    // another FMA order) is already ~1e-13 of the largest force (k_n A = 9e4 N/m, |F| ~ 0.05 N). Up to ten ulps:
    // the plain build differs by 3e-13, the sanitizer build (scripts/sanitize.sh: instrumented code inlines and
    // contracts other products into FMAs) by 5.3e-13; a wrong term of the law would differ by 1e-3 or more.
    const double rel = 1e-12;
    expect_close(a.force, b.force, rel, "force");
    expect_close(a.torque, b.torque, rel, "torque");
    expect_close(a.velocity, b.velocity, rel, "velocity");
    expect_close(a.angular_velocity, b.angular_velocity, rel, "angular velocity");
    expect_close(a.bond_ft, b.bond_ft, rel, "bond shear force");
    expect_close(a.bond_mt, b.bond_mt, rel, "bond bending moment");
    double fn_scale = 0.0, fn_err = 0.0, mn_scale = 0.0, mn_err = 0.0;
    for (int k = 0; k < model->n_bonds(); ++k) {
      fn_scale = std::max(fn_scale, std::abs(b.bond_fn[k]));
      fn_err = std::max(fn_err, std::abs(a.bond_fn[k] - b.bond_fn[k]));
      mn_scale = std::max(mn_scale, std::abs(b.bond_mn[k]));
      mn_err = std::max(mn_err, std::abs(a.bond_mn[k] - b.bond_mn[k]));
    }
    EXPECT_LT(fn_err, rel * fn_scale);
    EXPECT_LT(mn_err, rel * mn_scale);
    if (edem) {
      int separated = 0;
      for (const BreakEvent& e : vec.breaks()) separated += e.mode == BreakMode::kSeparation;
      EXPECT_GT(separated, 0) << "some bonds should be lost to separation";
      EXPECT_LT(separated, static_cast<int>(vec.breaks().size())) << "and some should break by stress";
    }
  }
}

TEST(BondKernel, VectorKernelMatchesTheScalarLaw) {
  if (!simd::kHasVectorKernel)
    GTEST_SKIP() << "this build has no vector bond kernel (" << simd::kLanes << " lanes of " << simd::kIsaName
                 << "): nothing to compare with the scalar law";
  std::printf("%s bond kernel (%d lanes) compiled in: comparing it with the scalar law\n", simd::kIsaName,
              simd::kLanes);
  compare_kernels(false);
}

// EDEM's axial-magnitude criterion and separation loss (dem/bond_law.h) in the vector kernel as in the scalar law.
TEST(BondKernel, VectorKernelMatchesTheScalarLawWithTheEdemBondOptions) {
  if (!simd::kHasVectorKernel)
    GTEST_SKIP() << "this build has no vector bond kernel (" << simd::kLanes << " lanes of " << simd::kIsaName
                 << "): nothing to compare with the scalar law";
  compare_kernels(true);
}

}  // namespace
}  // namespace stalklab::dem
