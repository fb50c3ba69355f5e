// Parallel bond (Potyondy & Cundall 2004; EDEM "Hertz-Mindlin with bonding") against closed-form answers.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "dem/bond_law.h"
#include "dem/constants.h"
#include "dem/simulation.h"
#include "tests/dem/test_support.h"
#include "common/units.h"

namespace stalklab::dem {
namespace {

constexpr double kR = 0.2e-3;      // particle radius [m]
constexpr double kRb = 0.164e-3;   // bond radius [m]

BondParams bond_params(double sigma_max = 1e12, double tau_max = 1e12) {
  BondParams p;
  p.normal_stiffness = 7.201e11;
  p.shear_stiffness = 2.379e11;
  p.tensile_strength = sigma_max;
  p.shear_strength = tau_max;
  p.radius = kRb;
  return p;
}

const double kArea = kPi * kRb * kRb;
const double kPolar = 0.5 * kPi * kRb * kRb * kRb * kRb;
const double kInertia = 0.5 * kPolar;

// Two bonded particles, both held (fixed), with prescribed velocities and spins.
struct Pair {
  std::shared_ptr<const Model> model;
  std::unique_ptr<Simulation> sim;
  explicit Pair(const BondParams& p, bool torque_feedback = true) {
    model = test::two_particles(kR, 2.0 * kR, {0.5, 0.5, 0.0}, &p);
    SimulationSettings s;
    s.dt = 1e-8;
    s.bond_torque_feedback = torque_feedback;
    sim = std::make_unique<Simulation>(model, s);
    sim->state().fixed = {1, 1};
  }
  State& st() { return sim->state(); }
};

TEST(Bond, FormsBetweenTouchingParticlesWithZeroLoad) {
  Pair p(bond_params());
  ASSERT_EQ(p.model->n_bonds(), 1);
  EXPECT_EQ(p.st().bond_fn[0], 0.0);
  EXPECT_NEAR(p.model->bond_types[0].area, kArea, 1e-20);
}

// Axial, shear, bending and twisting stiffness equal k_n A, k_t A, k_n I, k_t J (PC2004 eq. 8-10).
TEST(Bond, AxialStiffnessIsKnA) {
  Pair p(bond_params());
  p.st().velocity[1] = {1e-3, 0, 0};  // stretch
  p.sim->run(1000);
  const double stretch = p.st().position[1].x - p.st().position[0].x - 2.0 * kR;
  const double f = -p.st().bond_fn[0];
  EXPECT_NEAR(f / (7.201e11 * kArea * stretch), 1.0, 0.005);
  EXPECT_NEAR(p.sim->state().force[1].x / -f, 1.0, 0.005);  // the particle feels it
}

TEST(Bond, ShearStiffnessIsKtA) {
  Pair p(bond_params());
  p.st().velocity[1] = {0, 0, 1e-3};  // slide j sideways, no spin
  p.sim->run(1000);
  const double slide = p.st().position[1].z - p.st().position[0].z;
  EXPECT_NEAR(norm(p.st().bond_ft[0]) / (2.379e11 * kArea * slide), 1.0, 0.005);
}

TEST(Bond, BendingStiffnessIsKnI) {
  Pair p(bond_params());
  const double w = 10.0;  // opposite spins about y: pure relative bending, no contact-point slip
  p.st().angular_velocity[0] = {0, -0.5 * w, 0};
  p.st().angular_velocity[1] = {0, 0.5 * w, 0};
  p.sim->run(1000);
  const double theta = w * p.st().time;
  EXPECT_NEAR(norm(p.st().bond_mt[0]) / (7.201e11 * kInertia * theta), 1.0, 0.005);
  EXPECT_LT(norm(p.st().bond_ft[0]), 1e-9 * norm(p.st().bond_mt[0]) / kR);
}

TEST(Bond, TwistingStiffnessIsKtJ) {
  Pair p(bond_params());
  const double w = 10.0;
  p.st().angular_velocity[1] = {w, 0, 0};
  p.sim->run(1000);
  const double theta = w * p.st().time;
  EXPECT_NEAR(std::abs(p.st().bond_mn[0]) / (2.379e11 * kPolar * theta), 1.0, 0.005);
}

// Breakage at the predicted load (PC2004 eq. 12) in each pure mode, within 1 %.
struct BreakCase {
  const char* name;
  Vec3 vj, wi, wj;
  double predicted;  // load at failure: force [N] or moment [N m]
  BreakMode mode;
};

TEST(Bond, BreaksAtThePredictedLoadInEachPureMode) {
  // Loading rates chosen so that each bond fails after about 1000 steps of 1e-8 s (one step adds 0.1 % load).
  const double smax = 2e6, tmax = 3e5;
  const BreakCase cases[] = {
      {"tension", {0.278, 0, 0}, {}, {}, smax * kArea, BreakMode::kTension},
      {"shear", {0, 0, 0.126}, {}, {}, tmax * kArea, BreakMode::kShear},
      {"bending", {}, {0, -850, 0}, {0, 850, 0}, smax * kInertia / kRb, BreakMode::kBending},
      {"torsion", {}, {}, {770, 0, 0}, tmax * kPolar / kRb, BreakMode::kTorsion},
  };
  for (const BreakCase& c : cases) {
    Pair p(bond_params(smax, tmax));
    p.st().velocity[1] = c.vj;
    p.st().angular_velocity[0] = c.wi;
    p.st().angular_velocity[1] = c.wj;
    double last_load = 0.0;
    for (int k = 0; k < 5000 && p.sim->breaks().empty(); ++k) {
      const State& s = p.st();
      if (c.mode == BreakMode::kTension) last_load = -s.bond_fn[0];
      if (c.mode == BreakMode::kShear) last_load = norm(s.bond_ft[0]);
      if (c.mode == BreakMode::kBending) last_load = norm(s.bond_mt[0]);
      if (c.mode == BreakMode::kTorsion) last_load = std::abs(s.bond_mn[0]);
      p.sim->step();
    }
    ASSERT_EQ(p.sim->breaks().size(), 1u) << c.name;
    const BreakEvent& e = p.sim->breaks()[0];
    EXPECT_EQ(e.mode, c.mode) << c.name;
    EXPECT_NEAR(last_load / c.predicted, 1.0, 0.01) << c.name;
    EXPECT_EQ(p.st().bond_broken[0], 1);
    // A broken bond transmits nothing.
    p.sim->step();
    EXPECT_EQ(norm(p.st().force[1]), 0.0) << c.name;
  }
}

// Combined loads (PC2004 eq. 12, EDEM's normal-stress criterion sigma = -F_n / A + |M_t| R_B / I, F_n < 0 in
// tension): a bond held in tension at 60 % of sigma_max A breaks in bending at 40 % of the pure bending moment
// sigma_max I / R_B; one held in compression at 50 % of it needs 150 %. The axial load is applied first and held,
// then the pair is bent by opposite spins; the predicted moment uses the held normal force at the last step.
TEST(Bond, AxialLoadShiftsTheBendingMomentAtFailureAsTheCriterionSays) {
  const double smax = 2e6, tmax = 1e12;
  struct Case {
    const char* name;
    double axial_fraction;  // of sigma_max A; > 0 tension, < 0 compression
    double moment_fraction;  // predicted M / (sigma_max I / R_B)
    BreakMode mode;
  };
  const Case cases[] = {{"tension 0.6", 0.6, 0.4, BreakMode::kTension},
                        {"compression 0.5", -0.5, 1.5, BreakMode::kBending}};
  for (const Case& c : cases) {
    Pair p(bond_params(smax, tmax));
    // Pull (or push) particle 1 along the bond until |F_n| reaches the fraction, then hold it there.
    const double target = std::abs(c.axial_fraction) * smax * kArea;
    p.st().velocity[1] = {c.axial_fraction > 0 ? 0.01 : -0.01, 0, 0};
    for (int k = 0; k < 100000 && std::abs(p.st().bond_fn[0]) < target; ++k) p.sim->step();
    p.st().velocity[1] = {0, 0, 0};
    p.sim->step();
    const double fn = p.st().bond_fn[0];  // held: tension negative
    ASSERT_NEAR(std::abs(fn) / target, 1.0, 0.01) << c.name;
    ASSERT_TRUE(p.sim->breaks().empty()) << c.name;
    const double w = 400.0;
    p.st().angular_velocity[0] = {0, -0.5 * w, 0};
    p.st().angular_velocity[1] = {0, 0.5 * w, 0};
    double last_moment = 0.0, last_fn = fn;
    for (int k = 0; k < 20000 && p.sim->breaks().empty(); ++k) {
      last_moment = norm(p.st().bond_mt[0]);
      last_fn = p.st().bond_fn[0];
      p.sim->step();
    }
    ASSERT_EQ(p.sim->breaks().size(), 1u) << c.name;
    EXPECT_NEAR(last_fn / fn, 1.0, 1e-6) << c.name << ": the axial load changed while bending";
    const double predicted = (smax + last_fn / kArea) * kInertia / kRb;
    EXPECT_NEAR(last_moment / predicted, 1.0, 0.01) << c.name;
    EXPECT_NEAR(predicted / (smax * kInertia / kRb), c.moment_fraction, 0.01) << c.name;
    EXPECT_EQ(p.sim->breaks()[0].mode, c.mode) << c.name;
  }
}

// EDEM's axial-magnitude criterion (NormalCriterion::kAxialMagnitude, sigma = -|F_n|/A + |M_t| R_B / I): a pure
// pull never breaks the bond (held at 3 sigma_max A it stays intact), and axial load of either sign raises the
// bending moment at failure to (sigma_max + |F_n|/A) I / R_B: 1.6 sigma_max I / R_B under a pull of 0.6 sigma_max A
// (the signed criterion gives 0.4), 1.5 under a push of 0.5 sigma_max A (the same as the signed criterion).
TEST(Bond, EdemAxialMagnitudeCriterionRaisesTheBendingMomentUnderAxialLoadOfEitherSign) {
  const double smax = 2e6, tmax = 1e12;
  {
    BondParams p = bond_params(smax, tmax);
    p.normal_criterion = NormalCriterion::kAxialMagnitude;
    Pair pull(p);
    pull.st().velocity[1] = {0.01, 0, 0};
    const double target = 3.0 * smax * kArea;
    for (int k = 0; k < 200000 && std::abs(pull.st().bond_fn[0]) < target; ++k) pull.sim->step();
    EXPECT_GE(std::abs(pull.st().bond_fn[0]), target);
    EXPECT_TRUE(pull.sim->breaks().empty()) << "a pure pull broke an axial-magnitude bond";
  }
  struct Case {
    const char* name;
    double axial_fraction;   // of sigma_max A; > 0 tension
    double moment_fraction;  // predicted M / (sigma_max I / R_B)
  };
  for (const Case& c : {Case{"tension 0.6", 0.6, 1.6}, Case{"compression 0.5", -0.5, 1.5}}) {
    BondParams p = bond_params(smax, tmax);
    p.normal_criterion = NormalCriterion::kAxialMagnitude;
    Pair pr(p);
    const double target = std::abs(c.axial_fraction) * smax * kArea;
    pr.st().velocity[1] = {c.axial_fraction > 0 ? 0.01 : -0.01, 0, 0};
    for (int k = 0; k < 100000 && std::abs(pr.st().bond_fn[0]) < target; ++k) pr.sim->step();
    pr.st().velocity[1] = {0, 0, 0};
    pr.sim->step();
    const double fn = pr.st().bond_fn[0];
    ASSERT_NEAR(std::abs(fn) / target, 1.0, 0.01) << c.name;
    const double w = 400.0;
    pr.st().angular_velocity[0] = {0, -0.5 * w, 0};
    pr.st().angular_velocity[1] = {0, 0.5 * w, 0};
    double last_moment = 0.0;
    for (int k = 0; k < 40000 && pr.sim->breaks().empty(); ++k) {
      last_moment = norm(pr.st().bond_mt[0]);
      pr.sim->step();
    }
    ASSERT_EQ(pr.sim->breaks().size(), 1u) << c.name;
    const double predicted = (smax + std::abs(fn) / kArea) * kInertia / kRb;
    EXPECT_NEAR(last_moment / predicted, 1.0, 0.01) << c.name;
    EXPECT_NEAR(predicted / (smax * kInertia / kRb), c.moment_fraction, 0.01) << c.name;
    EXPECT_EQ(pr.sim->breaks()[0].mode, BreakMode::kBending) << c.name;
    // The logged stress is the criterion's: -|F_n|/A + |M_t| R_B / I at the break, about sigma_max.
    EXPECT_NEAR(pr.sim->breaks()[0].sigma / smax, 1.0, 0.01) << c.name;
  }
}

// Separation loss (BondParams::separation_loss_scale s): with strengths no load reaches, a pulled bond is lost on the
// first step whose centre distance exceeds s (R_i + R_j), logged as mode "separation"; without it the bond holds
// over twice that travel.
TEST(Bond, SeparationLossDropsTheBondOnceTheCentresPassTheSeparationDistance) {
  const double v = 0.1, dt = 1e-8;  // [m/s], the Pair's step [s]
  for (const double scale : {0.0, 1.05}) {
    BondParams p = bond_params();
    p.separation_loss_scale = scale;
    Pair pr(p);
    pr.st().velocity[1] = {v, 0, 0};
    const double limit = 1.05 * 2.0 * kR;
    const double r0 = norm(pr.st().position[1] - pr.st().position[0]);
    const int steps = static_cast<int>(2.0 * (limit - r0) / (v * dt));
    double at_break = 0.0;
    for (int k = 0; k < steps && pr.sim->breaks().empty(); ++k) {
      pr.sim->step();
      at_break = norm(pr.st().position[1] - pr.st().position[0]);
    }
    if (scale == 0.0) {
      EXPECT_TRUE(pr.sim->breaks().empty());
      continue;
    }
    ASSERT_EQ(pr.sim->breaks().size(), 1u);
    EXPECT_EQ(pr.sim->breaks()[0].mode, BreakMode::kSeparation);
    // The bond is tested on the positions at the start of the step that broke it: they lie within one step's
    // travel past the limit (the positions read here are one step further).
    EXPECT_GT(at_break, limit);
    EXPECT_LE(at_break, limit + 2.0 * v * dt * (1 + 1e-9));
    EXPECT_LT(pr.sim->breaks()[0].sigma, p.tensile_strength);  // not a stress break
  }
  BondParams bad = bond_params();
  bad.separation_loss_scale = 0.9;
  try {
    bad.validate();
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("bond.separation_loss_scale"), std::string::npos) << e.what();
  }
}

// A second bond population (ModelBuilder::bond_group, the stalk's rind): a pair whose two particles are both in
// the group gets the group's constants, and breaks in tension at the group's sigma_max A; a mixed pair keeps the
// material's set. Two separate pairs in one model, each pulled apart at the same rate.
TEST(Bond, AGroupPopulationGetsItsOwnConstantsAndBreaksAtItsOwnStrength) {
  const double smax = 2e6, factor = 3.0;
  ModelBuilder b;
  const auto m = b.add_material(test::stalk_material());
  b.set_interaction(m, m, {0.5, 0.5, 0.0});
  const auto pith = b.add_group("pith");
  const auto rind = b.add_group("rind");
  b.add_particle({0, 0, 0}, kR, m, rind);           // pair 0-1: both rind
  b.add_particle({2 * kR, 0, 0}, kR, m, rind);
  b.add_particle({0, 5e-3, 0}, kR, m, rind);         // pair 2-3: rind and pith (mixed)
  b.add_particle({2 * kR, 5e-3, 0}, kR, m, pith);
  BondParams base = bond_params(smax, 1e12);
  b.bond_material(m, base);
  BondParams strong = base;
  strong.normal_stiffness *= factor;
  strong.tensile_strength *= factor;
  b.bond_group(m, rind, strong);
  EXPECT_THROW(b.bond_group(m, rind, strong), std::invalid_argument);  // one population per group
  EXPECT_THROW(b.bond_group(m, 7, strong), std::invalid_argument);     // no such group
  const auto model = b.build();
  ASSERT_EQ(model->n_bonds(), 2);
  EXPECT_NEAR(model->bond_constants(0).kn_area / (factor * 7.201e11 * kArea), 1.0, 1e-12);
  EXPECT_NEAR(model->bond_constants(1).kn_area / (7.201e11 * kArea), 1.0, 1e-12);
  EXPECT_EQ(model->bond_constants(0).sigma_max, factor * smax);
  EXPECT_EQ(model->bond_constants(1).sigma_max, smax);

  SimulationSettings settings;
  settings.dt = 1e-8;
  Simulation sim(model, settings);
  sim.state().fixed = {1, 1, 1, 1};
  sim.state().velocity[1] = {0.278 / factor, 0, 0};  // the same load rate on both bonds (0.1 % per step)
  sim.state().velocity[3] = {0.278, 0, 0};
  double load[2] = {0, 0}, at_break[2] = {0, 0};
  for (int k = 0; k < 8000 && sim.breaks().size() < 2; ++k) {
    for (int q = 0; q < 2; ++q) load[q] = -sim.state().bond_fn[q];
    const std::size_t before = sim.breaks().size();
    sim.step();
    for (std::size_t e = before; e < sim.breaks().size(); ++e) at_break[sim.breaks()[e].bond] = load[sim.breaks()[e].bond];
  }
  ASSERT_EQ(sim.breaks().size(), 2u);
  EXPECT_NEAR(at_break[0] / (factor * smax * kArea), 1.0, 0.01);
  EXPECT_NEAR(at_break[1] / (smax * kArea), 1.0, 0.01);
}

// Per-bond strengths (ModelBuilder::set_bond_strength_factor, the stalk's Weibull scatter): a bond of factor w has
// sigma_max and tau_max times w and breaks in tension at w sigma_max A, in the vector kernel's blocks and in the
// scalar law alike. Eleven separate pairs (a whole block of the kernel and a scalar remainder), each pulled apart
// at a rate proportional to its strength.
TEST(Bond, PerBondStrengthFactorsSetEachBondsBreakLoad) {
  const double smax = 2e6, tmax = 5e6;
  constexpr int kPairs = 11;
  auto factor = [](int i) { return 0.5 + 0.1 * (i / 2); };  // pair k = particles 2k, 2k+1
  ModelBuilder b;
  const auto m = b.add_material(test::stalk_material());
  b.set_interaction(m, m, {0.5, 0.5, 0.0});
  for (int k = 0; k < kPairs; ++k) {
    b.add_particle({0, 5e-3 * k, 0}, kR, m);
    b.add_particle({2 * kR, 5e-3 * k, 0}, kR, m);
  }
  b.bond_material(m, bond_params(smax, tmax));
  b.set_bond_strength_factor([&](ParticleIndex i, ParticleIndex) { return factor(i); });
  const auto model = b.build();
  ASSERT_EQ(model->n_bonds(), kPairs);
  ASSERT_EQ(model->bond_types.size(), 1u);  // one population: the factors are per bond, not new types
  for (int q = 0; q < kPairs; ++q) {
    EXPECT_EQ(model->strength_factor(q), factor(model->bond_i[q]));
    EXPECT_EQ(model->bond_constants(q).sigma_max, smax * factor(model->bond_i[q]));
    EXPECT_EQ(model->bond_constants(q).tau_max, tmax * factor(model->bond_i[q]));
  }
  for (const bool vector : {true, false}) {
    SimulationSettings settings;
    settings.dt = 1e-8;
    settings.vector_kernels = vector;
    Simulation sim(model, settings);
    sim.state().fixed.assign(2 * kPairs, 1);
    for (int k = 0; k < kPairs; ++k) sim.state().velocity[2 * k + 1] = {0.278 * factor(2 * k), 0, 0};
    std::vector<double> load(kPairs, 0.0), at_break(kPairs, 0.0);
    for (int step = 0; step < 8000 && static_cast<int>(sim.breaks().size()) < kPairs; ++step) {
      for (int q = 0; q < kPairs; ++q) load[q] = -sim.state().bond_fn[q];
      const std::size_t before = sim.breaks().size();
      sim.step();
      for (std::size_t e = before; e < sim.breaks().size(); ++e) at_break[sim.breaks()[e].bond] = load[sim.breaks()[e].bond];
    }
    ASSERT_EQ(static_cast<int>(sim.breaks().size()), kPairs) << (vector ? "vector" : "scalar");
    for (int q = 0; q < kPairs; ++q)
      EXPECT_NEAR(at_break[q] / (factor(model->bond_i[q]) * smax * kArea), 1.0, 0.01)
          << "bond " << q << (vector ? " (vector kernel)" : " (scalar law)");
  }
}

// A strength factor must be positive and finite; the model refuses another, naming the pair.
TEST(Bond, ABadStrengthFactorIsRefused) {
  ModelBuilder b;
  const auto m = b.add_material(test::stalk_material());
  b.add_particle({0, 0, 0}, kR, m);
  b.add_particle({2 * kR, 0, 0}, kR, m);
  b.bond_material(m, bond_params());
  b.set_bond_strength_factor([](ParticleIndex, ParticleIndex) { return 0.0; });
  try {
    (void)b.build();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("particles 0 and 1"), std::string::npos) << e.what();
  }
}

// A bond population by direction (fibres): a pair along the axis gets the rule's constants, a pair across it and
// a pair at 45 degrees (outside a 30-degree cone) keep the material's; a group-restricted rule given later wins.
TEST(Bond, ADirectionPopulationSelectsBondsWithinItsConeOfTheAxis) {
  ModelBuilder b;
  const auto m = b.add_material(test::stalk_material());
  b.set_interaction(m, m, {0.5, 0.5, 0.0});
  const auto pith = b.add_group("pith");
  const auto rind = b.add_group("rind");
  const double c45 = 2 * kR / std::sqrt(2.0);
  b.add_particle({0, 0, 0}, kR, m, pith);            // 0-1 along -x (axial, either sense)
  b.add_particle({-2 * kR, 0, 0}, kR, m, pith);
  b.add_particle({0, 5e-3, 0}, kR, m, pith);         // 2-3 along y (across)
  b.add_particle({0, 5e-3 + 2 * kR, 0}, kR, m, pith);
  b.add_particle({0, 1e-2, 0}, kR, m, pith);         // 4-5 at 45 degrees
  b.add_particle({c45, 1e-2 + c45, 0}, kR, m, pith);
  b.add_particle({0, 0, 5e-3}, kR, m, rind);         // 6-7 along x in the rind
  b.add_particle({2 * kR, 0, 5e-3}, kR, m, rind);
  const BondParams base = bond_params(2e6, 1e6);
  b.bond_material(m, base);
  BondParams fibre = base, rind_fibre = base;
  fibre.tensile_strength = 8e6;
  rind_fibre.tensile_strength = 16e6;
  b.bond_direction(m, {2, 0, 0}, units::radians(30.0), fibre);
  b.bond_direction(m, {1, 0, 0}, units::radians(30.0), rind_fibre, rind);
  EXPECT_THROW(b.bond_direction(m, {0, 0, 0}, 0.5, fibre), std::invalid_argument);
  EXPECT_THROW(b.bond_direction(m, {1, 0, 0}, 2.0, fibre), std::invalid_argument);
  const auto model = b.build();
  ASSERT_EQ(model->n_bonds(), 4);
  auto sigma_of = [&](int i) {
    for (int k = 0; k < model->n_bonds(); ++k)
      if (model->bond_i[k] == std::min(i, i + 1) && model->bond_j[k] == i + 1) return model->bond_constants(k).sigma_max;
    return -1.0;
  };
  EXPECT_EQ(sigma_of(0), 8e6);
  EXPECT_EQ(sigma_of(2), 2e6);
  EXPECT_EQ(sigma_of(4), 2e6);
  EXPECT_EQ(sigma_of(6), 16e6);
}

TEST(Bond, PaperPrintedShearCriterionDoublesTheTwistTerm) {
  BondParams params = bond_params(1e12, 3e5);
  params.shear_criterion = ShearCriterion::kPaperPrinted;
  Pair p(params);
  p.st().angular_velocity[1] = {385, 0, 0};
  double last = 0;
  for (int k = 0; k < 5000 && p.sim->breaks().empty(); ++k) {
    last = std::abs(p.st().bond_mn[0]);
    p.sim->step();
  }
  ASSERT_EQ(p.sim->breaks().size(), 1u);
  EXPECT_NEAR(last / (3e5 * kPolar / kRb / 2.0), 1.0, 0.01);
}

// A rigid rotation of a bonded pair creates no bond force (objectivity), and stored shear force and bending
// moment turn with the bond: after a 90 degree turn about z, a shear force along y points along -x.
TEST(Bond, RigidRotationThroughNinetyDegreesKeepsZeroForceAndCarriesStoredLoads) {
  const BondConstants c = make_bond_constants(7.201e11, 2.379e11, kRb, 1e15, 1e15, 1.0);
  const double rest = 2.0 * kR;
  for (bool preloaded : {false, true}) {
    BondMemory m;
    m.normal = {1, 0, 0};
    if (preloaded) {
      m.ft = {0, 1e-3, 0};
      m.mt = {0, 0, 2e-7};
    }
    const double omega = 50.0, dt = 1e-6;
    const int steps = static_cast<int>(std::lround(0.5 * kPi / (omega * dt)));
    const Vec3 axis{0, 0, 1};
    for (int k = 1; k <= steps; ++k) {
      const double a = omega * dt * k;
      const Vec3 u{std::cos(a), std::sin(a), 0};
      BondKinematics kin;
      kin.xi = -kR * u;
      kin.xj = kR * u;
      kin.wi = kin.wj = omega * axis;
      kin.vi = cross(kin.wi, kin.xi);
      kin.vj = cross(kin.wj, kin.xj);
      kin.ri = kin.rj = kR;
      const BondEvaluation ev = evaluate_bond(c, rest, BondDamping{}, m, kin, dt, true);
      if (!preloaded) {
        ASSERT_LT(norm(ev.force_on_j), 1e-12) << "step " << k;
      }
    }
    if (preloaded) {
      EXPECT_NEAR(m.ft.x, -1e-3, 1e-3 * 1e-6);
      EXPECT_NEAR(m.ft.y, 0.0, 1e-3 * 1e-3);
      EXPECT_NEAR(norm(m.ft), 1e-3, 1e-3 * 1e-9);
      EXPECT_NEAR(m.mt.z, 2e-7, 2e-7 * 1e-9);
    } else {
      EXPECT_LT(std::abs(m.fn) + norm(m.ft) + norm(m.mt) + std::abs(m.mn), 1e-12);
    }
  }
}

// Bond torque feedback (dem/bond_law.h evaluate_bond) changes only what the particles feel. The pair is stretched
// along the bond (x), twisted (particle 1 spins about x) and bent (opposite spins about y), with both particles
// held, so both runs follow the same motion. None of these motions slides the contact point (the spins' contact
// velocities cancel at the mid-point), so the bond carries no shear force and its force, along the bond axis, has no
// lever: the particles' torques are the bond moments alone. With feedback on, particle 1 (j) feels +M_n n + M_t and
// particle 0 (i) the opposite, where M_n = -k_t J theta_twist and |M_t| = k_n I theta_bend (PC2004 eq. 9-10, the
// closed forms of TwistingStiffnessIsKtJ and BendingStiffnessIsKnI, with their 0.5 %; measured: both 1 to six
// digits; the bond's turn with the mean spin, 5e-5 rad, rotates M_t but keeps its length). With it off the torques
// are zero (to rounding), and the forces and the bond's memory (F_n, F_t, M_n, M_t) equal the feedback-on run's bit
// for bit: the moments still grow and count in the breakage stresses.
TEST(Bond, TorqueFeedbackChangesOnlyTheParticlesTorques) {
  const double v = 1e-3, w_twist = 10.0, w_bend = 10.0;
  const int steps = 1000;
  State on_state, off_state;
  for (bool feedback : {true, false}) {
    Pair p(bond_params(), feedback);
    p.st().velocity[1] = {v, 0, 0};
    p.st().angular_velocity[0] = {0, -0.5 * w_bend, 0};
    p.st().angular_velocity[1] = {w_twist, 0.5 * w_bend, 0};
    p.sim->run(steps);
    (feedback ? on_state : off_state) = p.st();
  }
  const State& on = on_state;
  const double t = on.time;
  const Vec3 n = {1, 0, 0};
  // The bond's loads against the closed forms.
  const double twist = on.bond_mn[0] / (-2.379e11 * kPolar * w_twist * t);
  const double bend = norm(on.bond_mt[0]) / (7.201e11 * kInertia * w_bend * t);
  std::printf("twist M_n / (-k_t J theta) = %.6f, bend |M_t| / (k_n I theta) = %.6f\n", twist, bend);
  const double stretch = on.position[1].x - on.position[0].x - 2.0 * kR;
  EXPECT_NEAR(-on.bond_fn[0] / (7.201e11 * kArea * stretch), 1.0, 0.005);
  EXPECT_NEAR(twist, 1.0, 0.005);  // the sign too: the moment opposes the twist
  EXPECT_NEAR(bend, 1.0, 0.005);
  EXPECT_LT(on.bond_mt[0].y, 0.0);  // opposes the bend
  EXPECT_LT(norm(on.bond_ft[0]), 1e-9 * std::abs(on.bond_fn[0]));
  // Feedback on: the torques are the bond moment, +M on j and -M on i (to rounding: the force has no lever).
  const Vec3 moment = on.bond_mn[0] * n + on.bond_mt[0];
  const double scale = norm(moment);
  EXPECT_LT(norm(on.torque[1] - moment), 1e-12 * scale);
  EXPECT_LT(norm(on.torque[0] + moment), 1e-12 * scale);
  EXPECT_NEAR(on.torque[1].x / (-2.379e11 * kPolar * w_twist * t), 1.0, 0.005);
  // Feedback off: no torque but the force's lever, which is rounding (l_i and l_j differ by an ulp, so the spins
  // leave a shear force of ~1e-20 N: measured 5.4e-24 N m, 2e-16 of the moment), and everything else the same to
  // the bit. What the feedback adds is the moment.
  const State& off = off_state;
  for (int i = 0; i < 2; ++i) EXPECT_LT(norm(off.torque[i]), 1e-12 * scale) << i;
  EXPECT_LT(norm(on.torque[1] - off.torque[1] - moment), 1e-12 * scale);
  EXPECT_LT(norm(on.torque[0] - off.torque[0] + moment), 1e-12 * scale);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(off.force[i].x, on.force[i].x) << i;
    EXPECT_EQ(off.force[i].y, on.force[i].y) << i;
    EXPECT_EQ(off.force[i].z, on.force[i].z) << i;
  }
  EXPECT_NEAR(on.force[1].x / on.bond_fn[0], 1.0, 1e-12);  // tension pulls j back (F_n < 0)
  EXPECT_EQ(off.bond_fn[0], on.bond_fn[0]);
  EXPECT_EQ(off.bond_mn[0], on.bond_mn[0]);
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(off.bond_ft[0][c], on.bond_ft[0][c]) << c;
    EXPECT_EQ(off.bond_mt[0][c], on.bond_mt[0][c]) << c;
  }
}

// The stored energy counts a bond's moment springs only with torque feedback: without it the moments act on no
// particle and take no work from them (the energy balance of the health check would otherwise see energy appear).
// A held pair twisted by theta: 0.5 k_t J theta^2 with feedback, nothing without.
TEST(Bond, StoredEnergyCountsTheMomentsOnlyWithTorqueFeedback) {
  for (bool feedback : {true, false}) {
    const BondParams params = bond_params();
    Pair p(params, feedback);
    p.st().angular_velocity[1] = {10.0, 0, 0};  // twist about the bond axis (x)
    p.sim->run(100);
    const double theta = 10.0 * 100 * 1e-8;
    const double twist = 0.5 * params.shear_stiffness * kPolar * theta * theta;
    if (feedback) EXPECT_NEAR(p.sim->energies().bond / twist, 1.0, 1e-6);
    else EXPECT_EQ(p.sim->energies().bond, 0.0);
    EXPECT_NEAR(std::abs(p.st().bond_mn[0]), params.shear_stiffness * kPolar * theta, 1e-9 * std::abs(p.st().bond_mn[0]));
  }
}

TEST(Bond, InvalidParametersNameTheField) {
  BondParams p = bond_params();
  p.normal_stiffness = -1;
  try {
    p.validate();
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("bond.normal_stiffness"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace stalklab::dem
