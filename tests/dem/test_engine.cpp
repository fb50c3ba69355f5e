// Engine-level checks: energy conservation, thread-count determinism, the time-step guard, the stalk builder.
#include <gtest/gtest.h>
#include <omp.h>

#include <set>
#include <tuple>

#include <cmath>
#include <random>

#include <Eigen/Eigenvalues>

#include "dem/cell_grid.h"
#include "dem/neighbor_list.h"
#include "dem/simulation.h"
#include "dem/constants.h"
#include "dem/stalk_builder.h"
#include "lab/three_point_rig.h"
#include "tests/dem/test_support.h"
#include "common/units.h"

namespace stalklab::dem {
namespace {

// An undamped bonded FCC lattice (particles 2 % apart, so no Hertz contact: bonds only) vibrating from random
// velocities and spins conserves kinetic + bond energy. Velocity Verlet is symplectic: the energy measured at the
// steps oscillates by O((omega dt)^2) about a conserved shadow energy and does not drift. The bond normal force is
// exact in the centre distance, and the shear/moment increments are exact in the contact displacement.
struct Lattice {
  std::shared_ptr<const Model> model;
  std::vector<Vec3> velocity, angular_velocity;  // [m/s], [rad/s] at t = 0 (the particles sit at rest positions)
};
const Lattice& bonded_lattice() {
  static const Lattice lattice = [] {
    ModelBuilder b;
    const auto m = b.add_material(test::stalk_material());
    const double r = 0.2e-3, a = 2.0 * std::sqrt(2.0) * r * 1.02;
    const Vec3 basis[4] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 3; ++k)
          for (const Vec3& q : basis) b.add_particle({(i + q.x) * a, (j + q.y) * a, (k + q.z) * a}, r, m);
    BondParams bp;
    bp.contact_radius_scale = 1.05;
    bp.tensile_strength = bp.shear_strength = 1e15;
    b.bond_material(m, bp);
    Lattice l;
    l.model = b.build();
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int i = 0; i < l.model->n_particles(); ++i) {
      l.velocity.push_back({1e-3 * u(rng), 1e-3 * u(rng), 1e-3 * u(rng)});
      l.angular_velocity.push_back({5.0 * u(rng), 5.0 * u(rng), 5.0 * u(rng)});
    }
    return l;
  }();
  return lattice;
}

struct EnergyError {
  double worst = 0.0;   // largest |E - E0| / E0 over the samples
  double lowest = 0.0;  // smallest (E - E0) / E0
  double mean = 0.0;    // mean (E - E0) / E0
  double drift = 0.0;   // mean of the last 20 samples less the mean of the first 20
};
// The relative error of kinetic + bond energy, sampled every 1000 steps over 1e5 steps of dt.
EnergyError lattice_energy_error(double dt) {
  const Lattice& l = bonded_lattice();
  EXPECT_GT(l.model->n_bonds(), 200);
  SimulationSettings set;
  set.dt = dt;
  Simulation sim(l.model, set);
  sim.state().velocity = l.velocity;
  sim.state().angular_velocity = l.angular_velocity;
  sim.initialize();
  auto total = [&] {
    const Energies e = sim.energies();
    EXPECT_EQ(e.contact, 0.0);
    return e.kinetic + e.bond;
  };
  const double e0 = total();
  EnergyError out;
  out.lowest = 1.0;
  double first = 0.0, last = 0.0;
  for (int block = 0; block < 100; ++block) {
    sim.run(1000);
    const double err = (total() - e0) / e0;
    out.worst = std::max(out.worst, std::abs(err));
    out.lowest = std::min(out.lowest, err);
    out.mean += err / 100;
    if (block < 20) first += err / 20;
    if (block >= 80) last += err / 20;
  }
  EXPECT_EQ(sim.state().step, 100000);
  out.drift = last - first;
  return out;
}

// The step-point energy error of velocity Verlet, predicted from the lattice's normal modes. For a mode of
// frequency omega, with x = (omega dt)^2 / 4, the map conserves I = p^2/2 + (1 - x) omega^2 q^2/2 exactly, so the
// step-point energy E = p^2/2 + omega^2 q^2/2 = I + x omega^2 q^2/2. The lattice starts at its rest positions
// (q = 0: E0 = I), so the error of each mode is >= 0, at most I x / (1 - x), and on the discrete orbit (a uniform
// rotation on the ellipse I = const) half that on average. Over the modes, with I_k the kinetic energy the initial
// velocities put into mode k:  mean (E - E0) / E0 = sum_k I_k x_k / (1 - x_k) / (2 E0),  and the peak is at most
// twice that. The modes come from the engine's own linear response, taken apart from any run: the stiffness
// matrix's column for a degree of freedom is minus the forces and torques after one step from rest in which only
// that particle moves (displacement 1e-12 m or rotation 1e-8 rad, strains ~1e-8: linear), mass-normalised and
// diagonalised (Eigen). Rigid-body modes (omega = 0) carry no error.
struct ModalPrediction {
  double mean = 0.0;        // predicted mean relative error
  double omega_max = 0.0;   // [rad/s] the highest mode
  double asymmetry = 0.0;   // max |K - K^T| / max |K| of the measured stiffness
};
ModalPrediction verlet_energy_error_from_modes(double dt) {
  const Lattice& l = bonded_lattice();
  const Model& model = *l.model;
  const int n = model.n_particles(), dofs = 6 * n;
  Eigen::MatrixXd k(dofs, dofs);
  const double probe_dt = 1e-9, shift = 1e-12, turn = 1e-8;  // [s], [m], [rad]
  for (int c = 0; c < dofs; ++c) {
    SimulationSettings set;
    set.dt = probe_dt;
    Simulation sim(l.model, set);
    const int i = c / 6, axis = c % 3;
    const bool rotation = c % 6 >= 3;
    const double amount = rotation ? turn : shift;
    Vec3 rate;
    (axis == 0 ? rate.x : axis == 1 ? rate.y : rate.z) = amount / probe_dt;
    (rotation ? sim.state().angular_velocity[i] : sim.state().velocity[i]) = rate;
    sim.step();
    for (int p = 0; p < n; ++p)
      for (int d = 0; d < 3; ++d) {
        k(6 * p + d, c) = -sim.state().force[p][d] / amount;
        k(6 * p + 3 + d, c) = -sim.state().torque[p][d] / amount;
      }
  }
  ModalPrediction out;
  out.asymmetry = (k - k.transpose()).cwiseAbs().maxCoeff() / k.cwiseAbs().maxCoeff();
  Eigen::VectorXd scale(dofs), p(dofs);  // M^(-1/2); M^(1/2) v
  for (int i = 0; i < n; ++i)
    for (int d = 0; d < 3; ++d) {
      scale(6 * i + d) = std::sqrt(model.inv_mass[i]);
      scale(6 * i + 3 + d) = std::sqrt(model.inv_inertia[i]);
      p(6 * i + d) = l.velocity[i][d] / scale(6 * i + d);
      p(6 * i + 3 + d) = l.angular_velocity[i][d] / scale(6 * i + 3 + d);
    }
  const Eigen::MatrixXd dynamical = scale.asDiagonal() * (0.5 * (k + k.transpose())) * scale.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> modes(dynamical);
  const Eigen::VectorXd amplitude = modes.eigenvectors().transpose() * p;
  const double e0 = 0.5 * p.squaredNorm();
  for (int m = 0; m < dofs; ++m) {
    const double omega = std::sqrt(std::max(0.0, modes.eigenvalues()(m)));
    const double x = 0.25 * omega * omega * dt * dt;
    out.mean += 0.5 * amplitude(m) * amplitude(m) * x / (1.0 - x) / (2.0 * e0);
    out.omega_max = std::max(out.omega_max, omega);
  }
  return out;
}

// Measured: at the stable step (bond-limited, 1.544e-7 s) the samples' error lies between 3.30e-2 and 4.51e-2 with
// mean 3.955e-2 against the modes' 3.946e-2 (+0.23 %); at a tenth of it, 3.578e-4 against 3.563e-4 (+0.42 %). The
// bound on the means, 5 %, is the sampling's: the 100 samples spread over -17/+14 % of their mean at the step
// (-25/+20 % at a tenth), so their mean scatters by about a tenth of that. The highest mode, 5.33e6 rad/s, lies below
// the stable step's Gershgorin bound 1.04e7 rad/s (omega_max dt = 0.82 at the step); the single-mode bound
// x / (1 - x) at omega_max, 0.20, and the sum over the modes, twice the mean (7.9e-2), both hold the largest error.
// An integrator other than velocity Verlet (a first-order or mis-ordered kick), a kick with another mass or inertia
// than the kinetic energy counts, or a bond energy that is not the bond forces' potential fails the means.
TEST(Engine, UndampedBondedLatticeConservesEnergy) {
  const Lattice& l = bonded_lattice();
  const TimeStepReport limit = critical_time_step(*l.model, {}, TimeStepPolicy{});
  const double omega_bound = 2.0 * TimeStepPolicy{}.bond_fraction / limit.bond;  // Gershgorin (dem/time_step.cpp)
  // At a tenth of the stable step the step-point energy stays within 0.1 % for 1e5 steps ...
  const EnergyError fine = lattice_energy_error(0.1 * limit.limit);
  EXPECT_LT(fine.worst, 1e-3);
  EXPECT_LT(std::abs(fine.drift), 1e-4);
  // ... and at the default step it oscillates (O((omega dt)^2), about 4 %) while its running mean stays put:
  // the mean of the last 20 samples is within 0.5 % of the mean of the first 20.
  const EnergyError coarse = lattice_energy_error(limit.limit);
  EXPECT_LT(std::abs(coarse.drift), 5e-3);
  // Against the normal modes (verlet_energy_error_from_modes).
  const ModalPrediction at_fine = verlet_energy_error_from_modes(0.1 * limit.limit);
  const ModalPrediction at_limit = verlet_energy_error_from_modes(limit.limit);
  const double x_max = 0.25 * std::pow(at_limit.omega_max * limit.limit, 2);
  std::printf("energy over 1e5 steps: largest relative error %.2e at dt = limit/10, %.2e at the limit "
              "(drift %.1e); mean %.4e (modes %.4e) and %.4e (modes %.4e), lowest %.2e and %.2e; omega_max %.4g "
              "rad/s (Gershgorin %.4g), omega_max dt %.3f; stiffness asymmetry %.1e\n",
              fine.worst, coarse.worst, coarse.drift, fine.mean, at_fine.mean, coarse.mean, at_limit.mean,
              fine.lowest, coarse.lowest, at_limit.omega_max, omega_bound, at_limit.omega_max * limit.limit,
              at_limit.asymmetry);
  EXPECT_LT(at_limit.asymmetry, 1e-6);  // a conservative bond law; measured 2.9e-8, the probe's rounding
  EXPECT_LT(at_limit.omega_max, omega_bound);
  EXPECT_NEAR(fine.mean / at_fine.mean, 1.0, 0.05);
  EXPECT_NEAR(coarse.mean / at_limit.mean, 1.0, 0.05);
  EXPECT_GT(fine.lowest, 0.0);  // from rest positions the error is never negative
  EXPECT_GT(coarse.lowest, 0.0);
  EXPECT_LT(coarse.worst, 2.0 * at_limit.mean);
  EXPECT_LT(coarse.worst, x_max / (1.0 - x_max));
}

// A weak stalk (bonds break on the way) in the bending rig with a fast probe: the state after 1500 steps.
struct RigRun {
  std::uint64_t hash = 0;
  std::size_t breaks = 0;
  std::int64_t rebuilds = 0;
  double max_skin = 0.0;  // [m] the largest Verlet skin over the run
};
const StalkModel& weak_stalk() {
  static const StalkModel stalk = [] {
    StalkSpec spec;
    spec.length = 20e-3;
    spec.bond.tensile_strength = 3e6;
    spec.bond.shear_strength = 3e6;
    return build_stalk(spec);
  }();
  return stalk;
}
RigRun run_weak_rig(lab::RigGeometry geometry, double skin = 0.0) {
  const StalkModel& stalk = weak_stalk();
  SimulationSettings set;
  set.time_step.max_relative_speed = 2.0;
  set.local_damping = 0.1;
  set.skin = skin;
  Simulation sim(stalk.model, set);
  lab::ThreePointRigSpec rig;
  rig.span = 14e-3;
  rig.material = stalk.tool_material;
  lab::LoadProfile profile;
  profile.speed = 2.0;
  profile.ramp = 0.0;
  const lab::ThreePointRig r = lab::make_three_point_rig(sim, rig, profile, geometry);
  sim.initialize();
  RigRun out;
  for (int k = 0; k < 1500; ++k) {
    if (r.driver.before_step) r.driver.before_step((k + 0.5) * sim.dt());
    sim.step();
    out.max_skin = std::max(out.max_skin, sim.skin());
  }
  out.hash = sim.state_hash();
  out.breaks = sim.breaks().size();
  out.rebuilds = sim.neighbor_rebuilds();
  return out;
}

// The same state hash after N steps of the bending rig on 1, 2 and 3 threads (3: chunks that do not divide the
// loops evenly), with bonds breaking on the way (weak bonds, fast probe) so that the break path is covered too. The
// stalk's particle and bond loops lie above the serial threshold (kParallelMin), so every loop runs threaded.
TEST(Engine, StateHashDoesNotDependOnThreadCount) {
  ASSERT_GE(weak_stalk().model->n_particles(), 2 * kParallelMin);
  ASSERT_GE(weak_stalk().model->n_bonds(), 2 * kParallelMin);
  const int saved = omp_get_max_threads();
  for (const auto geometry : {lab::RigGeometry::kWalls, lab::RigGeometry::kMesh}) {
    omp_set_num_threads(1);
    const RigRun one = run_weak_rig(geometry);
    EXPECT_GT(one.breaks, 0u) << "the run should break bonds (" << lab::to_string(geometry) << " rig)";
    for (const int threads : {2, 3}) {
      omp_set_num_threads(threads);
      const RigRun many = run_weak_rig(geometry);
      EXPECT_EQ(one.breaks, many.breaks) << lab::to_string(geometry) << ", " << threads << " threads";
      EXPECT_EQ(one.hash, many.hash) << lab::to_string(geometry) << ", " << threads << " threads";
    }
  }
  omp_set_num_threads(saved);
}

// The Verlet skin decides which pairs are listed, never a force: the bending rig with bonds breaking and a fast
// probe gives the same state hash with the default skin (which grows with the fastest particle) and with a skin
// of a whole particle radius; the fast run also shows the skin growing.
TEST(Engine, StateHashDoesNotDependOnTheSkin) {
  const double r = weak_stalk().spec.particle_radius;
  const RigRun base = run_weak_rig(lab::RigGeometry::kMesh);
  const RigRun wide = run_weak_rig(lab::RigGeometry::kMesh, r);
  EXPECT_GT(base.breaks, 0u);
  EXPECT_EQ(base.breaks, wide.breaks);
  EXPECT_EQ(base.hash, wide.hash);
  EXPECT_LT(wide.rebuilds, base.rebuilds);  // fewer rebuilds with the wide skin
  EXPECT_GT(base.max_skin, 0.25 * r * (1.0 + 1e-9)) << "the 2 m/s probe should widen the skin";
}

// A free sphere spinning at constant omega turns by |omega| t about omega: the orientation follows the exact
// exponential map and stays a unit quaternion.
TEST(Engine, SpinningSphereOrientationFollowsTheExactRotation) {
  auto model = test::two_particles(1e-3, 5e-3, {0.5, 0.5, 0.0});  // apart: no contact, no bond
  SimulationSettings set;
  set.dt = 1e-6;
  Simulation sim(model, set);
  const Vec3 omega{30.0, -40.0, 120.0};
  sim.state().angular_velocity[0] = omega;
  sim.run(100000);
  const double angle = norm(omega) * sim.state().time;
  const Quat exact = quat_from_rotation_vector(angle / norm(omega) * omega);
  const Quat& q = sim.state().orientation[0];
  const double same = std::abs(q.w * exact.w + q.x * exact.x + q.y * exact.y + q.z * exact.z);
  EXPECT_NEAR(same, 1.0, 1e-9) << "after " << angle << " rad";
  EXPECT_NEAR(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z, 1.0, 1e-13);
  const Vec3 e = rotate(q, {1, 0, 0}) - rotate(exact, {1, 0, 0});
  EXPECT_LT(norm(e), 1e-8);
}

TEST(Engine, UserTimeStepAboveTheLimitIsRefusedWithTheNumbers) {
  const StalkModel stalk = build_stalk(StalkSpec{});
  SimulationSettings set;
  set.dt = 1e-5;
  Simulation sim(stalk.model, set);
  try {
    sim.initialize();
    FAIL() << "a 1e-5 s step was accepted";
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("exceeds the stable limit"), std::string::npos) << msg;
    EXPECT_NE(msg.find("bond"), std::string::npos) << msg;
  }
  SimulationSettings ok;
  Simulation auto_dt(stalk.model, ok);
  auto_dt.initialize();
  EXPECT_GT(auto_dt.dt(), 0.0);
  EXPECT_EQ(auto_dt.dt(), auto_dt.time_step_report().limit);
  EXPECT_EQ(auto_dt.time_step_report().limiting, "bond");
}

// Rayleigh step of the paper's stalk material for r = 0.2 mm: pi r sqrt(rho/G) / (0.1631 nu + 0.8766).
TEST(Engine, RayleighTermMatchesTheFormula) {
  const StalkModel stalk = build_stalk(StalkSpec{});
  const TimeStepReport r = critical_time_step(*stalk.model, {}, TimeStepPolicy{});
  const double g = 3.25e8 / (2.0 * 1.26);
  const double expected = 0.2 * units::kPi * 0.2e-3 * std::sqrt(867.5 / g) / (0.1631 * 0.26 + 0.8766);
  EXPECT_NEAR(r.rayleigh / expected, 1.0, 1e-9);
}

// The peer benchmark's stalk (../shared/peers/gen_stalk.py): 7119 particles, 37040 bonds.
TEST(StalkBuilder, FccStalkMatchesThePeerBenchmark) {
  StalkSpec spec;
  spec.length = 40e-3;
  const StalkModel stalk = build_stalk(spec);
  EXPECT_EQ(stalk.stats.particles, 7119);
  EXPECT_EQ(stalk.stats.bonds, 37040);
  EXPECT_NEAR(stalk.stats.mean_coordination, 2.0 * 37040 / 7119, 1e-9);
  EXPECT_LT(stalk.stats.model_mass, stalk.stats.real_mass);
  EXPECT_EQ(stalk.model->groups.size(), 2u);
}

TEST(StalkBuilder, RandomPackingIsDenseOverlapFreeAndDeterministic) {
  StalkSpec spec;
  spec.packing = Packing::kRandomDense;
  spec.length = 10e-3;
  const StalkModel a = build_stalk(spec);
  const StalkModel b = build_stalk(spec);
  spec.seed = 2;
  const StalkModel c = build_stalk(spec);
  EXPECT_EQ(a.model->initial_position.size(), b.model->initial_position.size());
  for (std::size_t i = 0; i < a.model->initial_position.size(); ++i)
    ASSERT_EQ(norm(a.model->initial_position[i] - b.model->initial_position[i]), 0.0);
  EXPECT_NE(norm(a.model->initial_position[0] - c.model->initial_position[0]), 0.0);
  EXPECT_GT(a.stats.solid_fraction, 0.5);
  EXPECT_GT(a.stats.mean_coordination, 4.0);
  const Model& m = *a.model;
  for (const auto& [i, j] : find_close_pairs(m.initial_position, m.radius, 1.0, 0.0))
    ASSERT_GE(norm(m.initial_position[j] - m.initial_position[i]), m.radius[i] + m.radius[j]) << i << " " << j;
}

// The rind's bond population: bonds between two rind particles carry the rind factors, every other bond the
// stalk's set; the network itself does not change.
TEST(StalkBuilder, RindBondsCarryTheRindFactorsAndTheNetworkIsUnchanged) {
  StalkSpec spec;
  spec.packing = Packing::kRandomDense;
  spec.length = 6e-3;
  const StalkModel plain = build_stalk(spec);
  spec.rind_stiffness_factor = 2.0;
  spec.rind_strength_factor = 0.5;
  const StalkModel two = build_stalk(spec);
  ASSERT_EQ(plain.model->n_bonds(), two.model->n_bonds());
  EXPECT_EQ(plain.model->bond_types.size(), 1u);
  const Model& m = *two.model;
  const std::uint16_t rind = 1;
  ASSERT_EQ(m.groups[rind].name, "rind");
  int rind_bonds = 0;
  for (int b = 0; b < m.n_bonds(); ++b) {
    ASSERT_EQ(m.bond_i[b], plain.model->bond_i[b]);
    ASSERT_EQ(m.bond_j[b], plain.model->bond_j[b]);
    const bool in_rind = m.group[m.bond_i[b]] == rind && m.group[m.bond_j[b]] == rind;
    rind_bonds += in_rind;
    const BondConstants& c = m.bond_constants(b);
    const BondConstants& base = plain.model->bond_constants(b);
    ASSERT_DOUBLE_EQ(c.kn_area, base.kn_area * (in_rind ? 2.0 : 1.0)) << b;
    ASSERT_DOUBLE_EQ(c.kt_area, base.kt_area * (in_rind ? 2.0 : 1.0)) << b;
    ASSERT_DOUBLE_EQ(c.sigma_max, base.sigma_max * (in_rind ? 0.5 : 1.0)) << b;
    ASSERT_DOUBLE_EQ(c.tau_max, base.tau_max * (in_rind ? 0.5 : 1.0)) << b;
  }
  EXPECT_GT(rind_bonds, m.n_bonds() / 5);
  EXPECT_LT(rind_bonds, m.n_bonds());
  spec.rind_strength_factor = 0.0;
  EXPECT_THROW(build_stalk(spec), std::invalid_argument);
}

// The axial (fibre) population: bonds within the cone about x get k_n and sigma_max times their factors (on top
// of the rind's in the rind), k_t and tau_max unchanged; the others are untouched.
TEST(StalkBuilder, AxialBondsAreThoseWithinTheConeAndCarryTheAxialFactors) {
  StalkSpec spec;
  spec.packing = Packing::kRandomDense;
  spec.length = 6e-3;
  const StalkModel plain = build_stalk(spec);
  spec.axial_bond_angle = units::radians(30.0);
  spec.axial_normal_stiffness_factor = 4.0;
  spec.axial_tensile_strength_factor = 3.0;
  spec.rind_strength_factor = 2.0;
  const StalkModel fib = build_stalk(spec);
  const Model& m = *fib.model;
  ASSERT_EQ(m.n_bonds(), plain.model->n_bonds());
  int axial = 0;
  for (int b = 0; b < m.n_bonds(); ++b) {
    const Vec3 n = m.bond_initial_normal[b];
    const bool is_axial = std::abs(n.x) >= std::cos(spec.axial_bond_angle);
    const bool in_rind = m.group[m.bond_i[b]] == 1 && m.group[m.bond_j[b]] == 1;
    axial += is_axial;
    const BondConstants& c = m.bond_constants(b);
    const BondConstants& base = plain.model->bond_constants(b);
    ASSERT_DOUBLE_EQ(c.kn_area, base.kn_area * (is_axial ? 4.0 : 1.0)) << b;
    ASSERT_DOUBLE_EQ(c.kt_area, base.kt_area) << b;
    ASSERT_DOUBLE_EQ(c.sigma_max, base.sigma_max * (is_axial ? 3.0 : 1.0) * (in_rind ? 2.0 : 1.0)) << b;
    ASSERT_DOUBLE_EQ(c.tau_max, base.tau_max * (in_rind ? 2.0 : 1.0)) << b;
  }
  // Random orientations: a 30-degree double cone holds 1 - cos 30 = 13 % of the directions.
  EXPECT_GT(axial, m.n_bonds() / 20);
  EXPECT_LT(axial, m.n_bonds() / 4);
}

// The fine zone: a slab packed with the finer radius, whose bonds get lambda = fine_radius / particle_radius:
// R_B x lambda, k_n and k_t / lambda, the same strengths; a bond joining it to the coarse packing gets R_B x lambda
// and k_n, k_t x 2 / (1 + lambda), its modulus over its length (Potyondy & Cundall 2004). Closed form: the
// bonded FCC lattice's modulus (fcc_youngs_modulus) with the lambda-scaled springs at the lambda-scaled neighbour
// distance is the coarse lattice's, so the zone keeps the stalk's modulus; without the 1/lambda it would fall to
// lambda E.
// A random-packed stalk (r 0.2 mm, R_B 0.18 mm) with a fine zone of 0.12 mm at mid-length.
StalkSpec zoned_stalk(double length, double width, double transition) {
  StalkSpec spec;
  spec.packing = Packing::kRandomDense;
  spec.length = length;
  spec.bond.radius = 0.18e-3;
  spec.fine_radius = 0.12e-3;
  spec.fine_width = width;
  spec.fine_transition = transition;
  return spec;
}

TEST(StalkBuilder, FineZoneIsPackedFineAndItsBondsKeepTheModulus) {
  // A sharp zone: two radius classes (the graded zone is the next test).
  StalkSpec spec = zoned_stalk(10e-3, 3e-3, 0.0);
  const StalkModel st = build_stalk(spec);
  const Model& m = *st.model;
  const double lambda = 0.6, a = 3.5e-3, b = 6.5e-3, r0 = spec.particle_radius;
  int fine = 0;
  double excursion = 0.0;
  std::vector<char> is_fine(m.n_particles());
  for (int i = 0; i < m.n_particles(); ++i) {
    is_fine[i] = m.radius[i] < 0.15e-3;
    fine += is_fine[i];
    const double x = m.initial_position[i].x;
    // The relaxation pushes particles across the zone's faces by up to about a coarse diameter.
    if (is_fine[i]) {
      ASSERT_GT(x, a - 2.0 * r0) << i;
      ASSERT_LT(x, b + 2.0 * r0) << i;
    } else {
      ASSERT_TRUE(x < a + 2.0 * r0 || x > b - 2.0 * r0) << i;
    }
    if (is_fine[i]) excursion = std::max(excursion, std::max(a - x, x - b));
    else if (x > a && x < b) excursion = std::max(excursion, std::min(x - a, b - x));
  }
  EXPECT_EQ(fine, st.stats.fine_particles);
  std::printf("fine zone: %d of %d particles, largest excursion across a face %.3f mm\n", fine, m.n_particles(),
              excursion * 1e3);
  // Volume fractions alike in both zones: the particle counts go like the volumes over r^3.
  const double coarse_per_length = (m.n_particles() - fine) / (spec.length - (b - a));
  const double fine_per_length = fine / (b - a);
  EXPECT_NEAR(fine_per_length / coarse_per_length, 1.0 / (lambda * lambda * lambda), 0.05 / (lambda * lambda * lambda));
  EXPECT_GT(st.stats.solid_fraction, 0.5);
  const double kn = spec.bond.normal_stiffness, kt = spec.bond.shear_stiffness, rb = spec.bond.radius;
  int fine_bonds = 0, joining = 0;
  for (int q = 0; q < m.n_bonds(); ++q) {
    const bool fi = is_fine[m.bond_i[q]], fj = is_fine[m.bond_j[q]];
    const double l = fi || fj ? lambda : 1.0;                         // R_B follows the smaller end
    const double f = fi && fj ? 1.0 / lambda : (fi || fj ? 2.0 / (1.0 + lambda) : 1.0);  // 2 / (s_i + s_j)
    fine_bonds += fi && fj;
    joining += fi != fj;
    const BondConstants& c = m.bond_constants(q);
    ASSERT_NEAR(c.radius, rb * l, 1e-15) << q;
    ASSERT_NEAR(c.kn_area, kn * f * kPi * (rb * l) * (rb * l), 1e-9 * c.kn_area) << q;
    ASSERT_NEAR(c.kt_area, kt * f * kPi * (rb * l) * (rb * l), 1e-9 * c.kt_area) << q;
    ASSERT_EQ(c.sigma_max, spec.bond.tensile_strength) << q;
    ASSERT_EQ(c.tau_max, spec.bond.shear_strength) << q;
  }
  EXPECT_GT(fine_bonds, 3 * fine);  // a bonded network inside the zone
  EXPECT_GT(joining, 100);          // and bonded to the coarse packing across both faces
  const double area = kPi * rb * rb, area_fine = kPi * (lambda * rb) * (lambda * rb);
  EXPECT_NEAR(fcc_youngs_modulus(kn / lambda * area_fine, kt / lambda * area_fine, 2.0 * lambda * r0),
              fcc_youngs_modulus(kn * area, kt * area, 2.0 * r0), 1e-9 * fcc_youngs_modulus(kn * area, kt * area, 2.0 * r0));
  EXPECT_NE(st.stats.describe().find("in the fine zone"), std::string::npos);

  // Bad zones name the key.
  for (auto bad : {+[](StalkSpec& s) { s.fine_radius = s.particle_radius; },
                   +[](StalkSpec& s) { s.packing = Packing::kFcc; },
                   +[](StalkSpec& s) { s.fine_radius = -1e-4; }}) {
    StalkSpec t = spec;
    bad(t);
    try {
      build_stalk(t);
      ADD_FAILURE() << "accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("stalk.fine_radius"), std::string::npos) << e.what();
    }
  }
  StalkSpec off_end = spec;
  off_end.fine_centre = 11e-3;
  EXPECT_THROW(build_stalk(off_end), std::invalid_argument);
}

// Bonded area per cross-section (planes x = const, every 0.05 mm): the sum of the bond areas that cross the plane
// over the section's area. Returns {min over [x0, x1), min over the coarse ends}; the planes within 1 mm of the
// stalk's end faces are left out (the packing is looser against a flat face).
std::pair<double, double> weakest_sections(const Model& m, double length, double x0, double x1) {
  double zone = 1e300, coarse = 1e300;
  for (double c = 1e-3; c < length - 1e-3; c += 0.05e-3) {
    double area = 0.0;
    for (int q = 0; q < m.n_bonds(); ++q) {
      const double xi = m.initial_position[m.bond_i[q]].x, xj = m.initial_position[m.bond_j[q]].x;
      if ((xi - c) * (xj - c) < 0.0) area += m.bond_constants(q).area;
    }
    if (c >= x0 && c < x1) zone = std::min(zone, area);
    else if (c < x0 - 0.5e-3 || c >= x1 + 0.5e-3) coarse = std::min(coarse, area);
  }
  return {zone, coarse};
}

// The graded fine zone has no weak plane: a sharp change of radius leaves a looser layer at its faces (about 25 %
// less bonded area per section than the packing's mean, where the bending test then breaks), while the graded
// zone's weakest section is as strong as the coarse packing's own weakest (within 8 %). Every bond's stiffness
// is its modulus over its length (ModelBuilder::set_bond_scale).
TEST(StalkBuilder, GradedFineZoneHasNoWeakPlaneAndEveryBondKeepsTheModulus) {
  StalkSpec spec = zoned_stalk(11e-3, 2e-3, 1.5e-3);
  const StalkModel graded = build_stalk(spec);
  const Model& m = *graded.model;
  // A bond's scales: s_min = R_B / R_B0 (the smaller end) and s_other = s_min / q^k for a partner k steps coarser,
  // q = 0.6^(1/4) the step ratio; its stiffness factor is 2 / (s_min + s_other).
  const double step = std::pow(0.6, 0.25);
  double smallest = 1.0;
  int same = 0, mixed = 0;
  for (int q = 0; q < m.n_bonds(); ++q) {
    const BondConstants& c = m.bond_constants(q);
    const double s_min = c.radius / spec.bond.radius;
    const double factor = c.kn_area / (spec.bond.normal_stiffness * kPi * c.radius * c.radius);
    int k_found = -1;
    for (int k = 0; k <= 4 && k_found < 0; ++k) {
      const double s_other = std::min(1.0, s_min / std::pow(step, k));
      if (std::abs(factor - 2.0 / (s_min + s_other)) < 1e-9 * factor) k_found = k;
    }
    ASSERT_GE(k_found, 0) << "bond " << q << ": stiffness factor " << factor << " at R_B x " << s_min;
    ASSERT_NEAR(c.kt_area / c.kn_area, spec.bond.shear_stiffness / spec.bond.normal_stiffness, 1e-12) << q;
    ASSERT_EQ(c.sigma_max, spec.bond.tensile_strength) << q;
    (k_found == 0 ? same : mixed) += 1;
    smallest = std::min(smallest, s_min);
  }
  EXPECT_GT(mixed, 100);  // bonds across the steps
  EXPECT_GT(same, 3 * mixed);
  EXPECT_NEAR(smallest, 0.6, 1e-12);
  // Three steps of 0.5 mm each side, geometric: 0.2 * 0.6^(k/4) mm.
  const std::vector<StalkSegment> seg = fine_zone_segments(spec);
  ASSERT_EQ(seg.size(), 9u);
  EXPECT_NEAR(seg[1].mean_radius, 0.2e-3 * std::pow(0.6, 0.25), 1e-15);
  EXPECT_NEAR(seg[4].x0, 4.5e-3, 1e-15);
  EXPECT_NEAR(seg[4].x1, 6.5e-3, 1e-15);
  EXPECT_NEAR(seg[0].x1, 3.0e-3, 1e-15);
  EXPECT_EQ(seg[4].mean_radius, 0.12e-3);
  const auto [g_zone, g_coarse] = weakest_sections(m, spec.length, 3.0e-3, 8.0e-3);
  spec.fine_transition = 0.0;
  const StalkModel sharp = build_stalk(spec);
  const auto [s_zone, s_coarse] = weakest_sections(*sharp.model, spec.length, 3.0e-3, 8.0e-3);
  std::printf("weakest section's bonded area over the coarse packing's weakest: graded %.3f, sharp %.3f\n",
              g_zone / g_coarse, s_zone / s_coarse);
  EXPECT_GT(g_zone / g_coarse, 0.92);
  EXPECT_LT(s_zone / s_coarse, 0.9);  // the check above can tell the two apart
}

// Selective mass scaling of the fine zone (StalkSpec::fine_mass_scaling f): a particle of bond scale lambda gets
// its density times 1 + f (1/lambda^2 - 1), exactly; its weight stays the real one. The Rayleigh step
// pi r sqrt(rho/G) / (0.1631 nu + 0.8766) and the bond step sqrt(m / k_n A) both go like r sqrt(rho) at the zone's
// modulus-keeping bonds (k_n A ~ lambda), so at f = 1 the zoned stalk's step is the uniform coarse stalk's (the
// Rayleigh term: exactly, for the smallest particle; the bond term: within the packing's spread), and at f = 0 it
// is about lambda times it.
TEST(StalkBuilder, FineZoneMassScalingRestoresTheCoarseTimeStep) {
  StalkSpec uniform = zoned_stalk(6e-3, 2e-3, 0.0);
  uniform.fine_radius = 0.0;
  StalkSpec zoned = zoned_stalk(6e-3, 2e-3, 0.0);  // lambda = 0.6, a sharp zone
  const double lambda = zoned.fine_radius / zoned.particle_radius;
  const StalkModel plain = build_stalk(zoned);
  zoned.fine_mass_scaling = 1.0;
  const StalkModel full = build_stalk(zoned);
  zoned.fine_mass_scaling = 0.5;
  const StalkModel half = build_stalk(zoned);
  const Model& m0 = *plain.model;
  const Model& m1 = *full.model;
  const Model& mh = *half.model;
  ASSERT_EQ(m0.n_particles(), m1.n_particles());
  for (int i = 0; i < m0.n_particles(); ++i) {
    const bool fine = m0.radius[i] < 0.15e-3;
    const double f1 = fine ? 1.0 / (lambda * lambda) : 1.0, fh = fine ? 1.0 + 0.5 * (f1 - 1.0) : 1.0;
    ASSERT_NEAR(m1.mass[i] / m0.mass[i], f1, 1e-12 * f1) << i;
    ASSERT_NEAR(mh.mass[i] / m0.mass[i], fh, 1e-12 * fh) << i;
    ASSERT_NEAR(m1.inertia[i] / m0.inertia[i], f1, 1e-12 * f1) << i;
  }
  EXPECT_NEAR(full.stats.max_mass_factor, 1.0 / (lambda * lambda), 1e-12);
  EXPECT_NEAR(full.stats.model_mass, plain.stats.model_mass, 1e-12 * plain.stats.model_mass);
  EXPECT_GT(full.stats.scaled_mass, 1.5 * plain.stats.model_mass);
  EXPECT_NE(full.stats.describe().find("mass scaling"), std::string::npos);

  const TimeStepReport coarse = critical_time_step(*build_stalk(uniform).model, {}, TimeStepPolicy{});
  const TimeStepReport t0 = critical_time_step(m0, {}, TimeStepPolicy{});
  const TimeStepReport t1 = critical_time_step(m1, {}, TimeStepPolicy{});
  std::printf("time step: uniform coarse %.3e s, zoned %.3e s, zoned with full mass scaling %.3e s (%s)\n",
              coarse.limit, t0.limit, t1.limit, t1.limiting.c_str());
  // The smallest particle of each packing sets the Rayleigh term: r (1 - spread) with the fine radius lambda r0.
  EXPECT_NEAR(t0.rayleigh / coarse.rayleigh, lambda, 0.02 * lambda);
  EXPECT_NEAR(t1.rayleigh / coarse.rayleigh, 1.0, 0.02);
  EXPECT_LT(t0.limit / coarse.limit, 0.8);
  EXPECT_NEAR(t1.limit / coarse.limit, 1.0, 0.15);

  // Gravity acts on the real mass: the stalk's weight is unchanged by the scaling.
  for (const Model* m : {&m0, &m1}) {
    SimulationSettings set;
    set.gravity = {0.0, 0.0, -9.81};
    Simulation sim(m == &m0 ? plain.model : full.model, set);
    sim.initialize();
    double weight = 0.0;
    for (int i = 0; i < m->n_particles(); ++i) weight += sim.state().force[i].z;  // bonds and contacts cancel
    EXPECT_NEAR(weight, -9.81 * plain.stats.model_mass, 1e-9 * 9.81 * plain.stats.model_mass);
  }

  StalkSpec no_zone = uniform;
  no_zone.fine_mass_scaling = 1.0;
  EXPECT_THROW(build_stalk(no_zone), std::invalid_argument);
  StalkSpec too_much = zoned;
  too_much.fine_mass_scaling = 1.5;
  try {
    build_stalk(too_much);
    ADD_FAILURE() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("stalk.fine_mass_scaling"), std::string::npos) << e.what();
  }
}

TEST(StalkBuilder, BadSpecNamesTheKey) {
  StalkSpec spec;
  spec.particle_radius = 5e-3;
  try {
    build_stalk(spec);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("stalk.particle_radius"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace stalklab::dem

namespace stalklab::dem {
namespace {

// A small deterministic uniform [0, 1) stream (64-bit LCG) for the neighbour-list clouds.
struct Uniform01 {
  std::uint64_t state;
  double operator()() {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) * 0x1.0p-53;
  }
};

// The neighbour list lists exactly the pairs within r_i + r_j + skin (brute force), also when a few particles have
// flown far from the rest: then the grid bins over the bulk's box and keeps its small cells.
TEST(NeighborList, FarFlungParticlesKeepTheListExactAndTheCellsSmall) {
  std::vector<Vec3> x;
  std::vector<double> r;
  Uniform01 uniform{12345};
  for (int i = 0; i < 3000; ++i) {
    x.push_back({4e-3 * uniform(), 4e-3 * uniform(), 4e-3 * uniform()});
    r.push_back(0.1e-3);
  }
  x.push_back({2.0, 0.0, 0.0});      // debris 2 m away ...
  x.push_back({2.0, 0.15e-3, 0.0});  // ... with a partner next to it
  x.push_back({-1.0, 3.0, -0.5});
  for (int k = 0; k < 3; ++k) r.push_back(0.1e-3);
  const double skin = 0.05e-3;
  NeighborList list;
  list.build(x, r, skin);
  std::set<std::pair<int, int>> brute;
  for (int i = 0; i < static_cast<int>(x.size()); ++i)
    for (int j = i + 1; j < static_cast<int>(x.size()); ++j) {
      const double cut = r[i] + r[j] + skin;
      if (norm2(x[j] - x[i]) <= cut * cut) brute.insert({i, j});
    }
  std::set<std::pair<int, int>> listed;
  for (int k = 0; k < list.n_pairs(); ++k) listed.insert({list.pair_i[k], list.pair_j[k]});
  EXPECT_EQ(listed, brute);
  EXPECT_TRUE(listed.count({3000, 3001}));
  CellGrid grid;
  grid.build(x, 2.5e-4, true);
  EXPECT_LT(grid.cell_size(), 1e-3) << "cells grown to fit the outliers' box";
}

// A packing with a fine zone (radii 0.2 and 0.06 mm, 13x as many fine ones per volume): the list is the brute-force set
// of pairs within r_i + r_j + skin in (i, j) order, bonded pairs left out, and the same vectors on 1, 2 and 3
// threads (each thread fills its own range of i; the ranges differ with the thread count).
TEST(NeighborList, PolydispersePackingIsExactAndIndependentOfTheThreadCount) {
  std::vector<Vec3> x;
  std::vector<double> r;
  Uniform01 uniform{777};
  for (int i = 0; i < 900; ++i) {  // coarse: a 6 mm cube
    x.push_back({6e-3 * uniform(), 6e-3 * uniform(), 6e-3 * uniform()});
    r.push_back(0.2e-3 * (0.9 + 0.2 * uniform()));
  }
  for (int i = 0; i < 4000; ++i) {  // fine: a 2 mm slab across it
    x.push_back({2e-3 + 2e-3 * uniform(), 6e-3 * uniform(), 6e-3 * uniform()});
    r.push_back(0.06e-3 * (0.9 + 0.2 * uniform()));
  }
  x.push_back({-0.5, 0.0, 0.0});  // debris far away, fine and coarse, next to each other
  r.push_back(0.06e-3);
  x.push_back({-0.5, 0.25e-3, 0.0});
  r.push_back(0.2e-3);
  const int n = static_cast<int>(x.size());
  const double skin = 0.015e-3;
  // "Bonds": every third brute-force pair of a particle with an even index, as CSR (ascending partners).
  std::set<std::pair<int, int>> brute, bonded;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      const double cut = r[i] + r[j] + skin;
      if (norm2(x[j] - x[i]) > cut * cut) continue;
      if (i % 2 == 0 && (i + j) % 3 == 0 && j < n - 2) bonded.insert({i, j});
      else brute.insert({i, j});
    }
  std::vector<std::vector<int>> partners(n);
  for (const auto& [i, j] : bonded) {
    partners[i].push_back(j);
    partners[j].push_back(i);
  }
  std::vector<int> offsets{0}, flat;
  for (auto& p : partners) {
    std::sort(p.begin(), p.end());
    flat.insert(flat.end(), p.begin(), p.end());
    offsets.push_back(static_cast<int>(flat.size()));
  }
  ASSERT_GT(bonded.size(), 300u);
  const int saved = omp_get_max_threads();
  std::vector<std::vector<int>> lists_i, lists_j;
  for (int threads : {1, 2, 3}) {
    omp_set_num_threads(threads);
    NeighborList list;
    list.build(x, r, skin, &offsets, &flat);
    list.build(x, r, skin, &offsets, &flat);  // a second build reuses the buffers
    std::set<std::pair<int, int>> listed;
    for (int k = 0; k < list.n_pairs(); ++k) {
      listed.insert({list.pair_i[k], list.pair_j[k]});
      if (k > 0) {
        EXPECT_TRUE(list.pair_i[k - 1] < list.pair_i[k] ||
                    (list.pair_i[k - 1] == list.pair_i[k] && list.pair_j[k - 1] < list.pair_j[k]))
            << "pair " << k << " out of (i, j) order";
      }
    }
    EXPECT_EQ(listed, brute) << threads << " threads";
    lists_i.push_back(list.pair_i);
    lists_j.push_back(list.pair_j);
  }
  omp_set_num_threads(saved);
  EXPECT_TRUE(brute.count({n - 2, n - 1}));
  EXPECT_EQ(lists_i[0], lists_i[1]);
  EXPECT_EQ(lists_j[0], lists_j[1]);
  EXPECT_EQ(lists_i[0], lists_i[2]);
  EXPECT_EQ(lists_j[0], lists_j[2]);
}

}  // namespace
}  // namespace stalklab::dem
