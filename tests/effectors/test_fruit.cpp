// The fruit as a Bullet rigid body coupled to DEM particles (effectors/fruit.h), against closed-form answers:
// solid-ellipsoid inertia, free fall, a mass on a spring (sag m g / k, period 2 pi sqrt(m / k)), momentum
// conservation of a two-body spring, angular acceleration tau / I, resting and carried contact on a kinematic
// plate, the engine's coupling hook, and spec validation.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "dem/simulation.h"
#include "dem/state_io.h"
#include "effectors/fruit.h"
#include "geometry/mesh_generators.h"

namespace stalklab::effectors {
namespace {

constexpr double kG = 9.81;  // [m/s^2]

// One spherical particle of a soft, dense test material: large Rayleigh step (dt up to ~1e-4 s) and a mass of
// the order of the fruit's when wanted.
std::shared_ptr<const dem::Model> one_particle(const dem::Vec3& position, double radius, double density) {
  dem::ModelBuilder b;
  const auto mat = b.add_material({"test", density, 1e7, 0.3});
  b.add_particle(position, radius, mat);
  return b.build();
}

dem::Simulation make_sim(std::shared_ptr<const dem::Model> model, double dt) {
  dem::SimulationSettings set;
  set.dt = dt;
  return dem::Simulation(std::move(model), set);
}

// Advances a fruit without a DEM engine: apply() with a state whose clock moves by dt (no attached particles).
void advance(FruitBody& fruit, const dem::Model& model, dem::State& s, double dt, int steps) {
  for (int k = 0; k < steps; ++k) {
    s.time += dt;
    fruit.apply(model, s, dt);
  }
}

Eigen::Vector3d to_eigen(const dem::Vec3& v) { return {v.x, v.y, v.z}; }

// ---- 1. inertia and free fall ----

TEST(FruitInertia, SolidEllipsoidClosedForm) {
  const Eigen::Vector3d i = ellipsoid_inertia(0.1, {0.03, 0.024, 0.02});
  EXPECT_NEAR(i.x(), 0.1 * (0.024 * 0.024 + 0.02 * 0.02) / 5.0, 1e-18);
  EXPECT_NEAR(i.y(), 0.1 * (0.03 * 0.03 + 0.02 * 0.02) / 5.0, 1e-18);
  EXPECT_NEAR(i.z(), 0.1 * (0.03 * 0.03 + 0.024 * 0.024) / 5.0, 1e-18);
  // Sphere limit: 2/5 m r^2.
  const Eigen::Vector3d s = ellipsoid_inertia(2.0, {0.05, 0.05, 0.05});
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(s[k], 0.4 * 2.0 * 0.05 * 0.05, 1e-15);
}

TEST(FruitFreeFall, FallsParabolicallyAndKeepsOrientation) {
  FruitSpec spec;
  spec.world_from_fruit = geometry::RigidTransform::from_axis_angle({1, 2, 3}, 0.7, {0.1, -0.2, 1.0});
  spec.gravity = {0, 0, -kG};
  spec.substep = 1e-5;
  FruitBody fruit(spec);
  auto model = one_particle({5, 5, 5}, 1e-3, 1000.0);
  dem::State s = dem::State::initial(*model);
  fruit.apply(*model, s, 0.0);
  const double dt = 2.5e-6;  // four DEM steps per Bullet step
  advance(fruit, *model, s, dt, 40000);
  const double t = fruit.time(), h = spec.substep;
  ASSERT_NEAR(t, 0.1, 1e-12);
  EXPECT_EQ(fruit.bullet_steps(), 10000);
  const Eigen::Vector3d x0 = spec.world_from_fruit.translation;
  // x0 + g t^2 / 2, up to the first-order lag of Bullet's semi-implicit Euler, g h t / 2 (4.9e-6 m here) ...
  const double z_exact = x0.z() - 0.5 * kG * t * t;
  EXPECT_NEAR(fruit.position().z(), z_exact, 0.5 * kG * h * t * 1.001);
  // ... which is exactly the discrete solution x0 + g t (t + h) / 2 at the Bullet step times.
  EXPECT_NEAR(fruit.position().z(), x0.z() - 0.5 * kG * t * (t + h), 1e-12);
  EXPECT_NEAR(fruit.velocity().z(), -kG * t, 1e-11);
  EXPECT_NEAR(fruit.position().x(), x0.x(), 1e-15);
  EXPECT_NEAR(fruit.position().y(), x0.y(), 1e-15);
  EXPECT_LT((fruit.world_from_fruit().rotation - spec.world_from_fruit.rotation).cwiseAbs().maxCoeff(), 1e-13);
  EXPECT_LT(fruit.angular_velocity().norm(), 1e-15);
}

// ---- 2. a fruit hanging on one fixed particle; 6. the engine hook ----

TEST(FruitSpring, StaticSagAndPeriodOnAFixedParticle) {
  const double m = 0.1, k = 400.0;                   // omega = 63.2 rad/s, T = 99.3 ms, sag 2.45 mm
  const double omega = std::sqrt(k / m), period = 2.0 * std::numbers::pi / omega, sag = m * kG / k;
  FruitSpec spec;
  spec.mass = m;
  spec.gravity = {0, 0, -kG};
  spec.attach_stiffness = k;
  spec.attach_damping_ratio = 0.0;
  spec.substep = 1e-5;                               // omega H = 6.3e-4
  auto fruit = std::make_shared<FruitBody>(spec);
  auto model = one_particle({0, 0, spec.semi_axes.z()}, 1e-3, 1000.0);  // at the fruit's top
  dem::Simulation sim = make_sim(model, 1e-6);       // ten DEM steps per Bullet step
  sim.state().fixed[0] = 1;
  fruit->attach_particles({0}, sim.state());
  sim.add_coupling(fruit);
  EXPECT_EQ(sim.n_couplings(), 1);
  sim.initialize();

  // z(t) = -sag (1 - cos omega t): record the Bullet-step samples over 1.3 periods.
  std::vector<double> t_s, z_s;
  std::int64_t seen = fruit->bullet_steps();
  while (sim.state().time < 1.3 * period) {
    sim.step();
    if (fruit->bullet_steps() != seen) {
      seen = fruit->bullet_steps();
      t_s.push_back(fruit->bullet_time());
      z_s.push_back(fruit->position().z());
    }
  }
  double z_min = 0.0, z_max = -1.0;
  std::vector<double> down_crossings;  // of the mid-line z = -sag, downward
  for (std::size_t n = 1; n < z_s.size(); ++n) {
    z_min = std::min(z_min, z_s[n]);
    if (t_s[n] > 0.5 * period) z_max = std::max(z_max, z_s[n]);
    const double a = z_s[n - 1] + sag, b = z_s[n] + sag;
    if (a > 0.0 && b <= 0.0) down_crossings.push_back(t_s[n - 1] + (t_s[n] - t_s[n - 1]) * a / (a - b));
  }
  ASSERT_EQ(down_crossings.size(), 2u);
  const double measured_period = down_crossings[1] - down_crossings[0];
  const double measured_sag = -0.5 * (z_min + z_max);
  std::printf("[fruit spring] period %.6f s (closed form %.6f), sag %.6e m (closed form %.6e), swing %.6e m\n",
              measured_period, period, measured_sag, sag, z_max - z_min);
  EXPECT_NEAR(measured_period / period, 1.0, 0.01);
  EXPECT_NEAR(measured_sag / sag, 1.0, 0.01);
  EXPECT_NEAR((z_max - z_min) / (2.0 * sag), 1.0, 0.01);  // undamped: the swing is 2 m g / k
  // The force reaches the particle: its total force (nothing else acts on it) is minus the force on the fruit.
  EXPECT_LT((to_eigen(sim.state().force[0]) + fruit->stalk_force()).norm(), 1e-12);
  EXPECT_GT(fruit->stalk_force().norm(), 0.1 * m * kG);
}

// A coupling that records the steps it is called with and pushes particle 0 with a constant force.
class RecordingCoupling : public dem::ParticleCoupling {
 public:
  explicit RecordingCoupling(dem::Vec3 f) : force_(f) {}
  void apply(const dem::Model&, dem::State& s, double dt) override {
    dts.push_back(dt);
    times.push_back(s.time);
    s.force[0] += force_;
  }
  std::vector<double> dts, times;

 private:
  dem::Vec3 force_;
};

TEST(FruitCouplingHook, CalledOncePerStepWithTheStepAndItsForceMovesTheParticle) {
  auto model = one_particle({0, 0, 0}, 2e-3, 1000.0);
  dem::Simulation sim = make_sim(model, 2e-6);
  auto rec = std::make_shared<RecordingCoupling>(dem::Vec3{0.0, 3e-4, 0.0});
  sim.add_coupling(rec);
  EXPECT_THROW(sim.add_coupling(nullptr), std::invalid_argument);
  sim.initialize();
  const int steps = 500;
  sim.run(steps);
  ASSERT_EQ(rec->dts.size(), static_cast<std::size_t>(steps + 1));
  EXPECT_EQ(rec->dts[0], 0.0);  // the initial evaluation
  for (int n = 1; n <= steps; ++n) {
    EXPECT_EQ(rec->dts[n], sim.dt());
    EXPECT_NEAR(rec->times[n], n * sim.dt(), 1e-15);
  }
  // Constant force F on a free particle: v = F t / m, y = F t^2 / (2 m) (velocity Verlet is exact here).
  const double t = sim.state().time, mass = model->mass[0], f = 3e-4;
  EXPECT_NEAR(sim.state().velocity[0].y / (f * t / mass), 1.0, 1e-12);
  EXPECT_NEAR(sim.state().position[0].y / (0.5 * f * t * t / mass), 1.0, 1e-10);
}

// ---- 3. momentum ----

TEST(FruitMomentum, TwoBodySpringConservesMomentumAndMovesItsCentreOfMassUniformly) {
  FruitSpec spec;
  spec.attach_stiffness = 1000.0;
  spec.attach_damping_ratio = 0.3;  // damping is internal too: momentum must still hold
  spec.substep = 1e-5;
  auto fruit = std::make_shared<FruitBody>(spec);
  // A particle of about 0.01 kg on the fruit's shoulder (off-centre: the fruit also spins).
  auto model = one_particle({0.01, 0.0, spec.semi_axes.z()}, 5e-3, 20000.0);
  const double mp = model->mass[0], mf = spec.mass;
  dem::Simulation sim = make_sim(model, 2e-6);
  fruit->attach_particles({0}, sim.state());
  sim.state().velocity[0] = {0.10, -0.04, 0.05};  // [m/s] relative to the fruit at rest
  sim.add_coupling(fruit);
  sim.initialize();
  const Eigen::Vector3d p0 = mp * to_eigen(sim.state().velocity[0]);
  const Eigen::Vector3d com0 = (mp * to_eigen(sim.state().position[0]) + mf * fruit->position()) / (mp + mf);
  const Eigen::Vector3d v_com = p0 / (mp + mf);
  double worst_p = 0.0, worst_x = 0.0, max_stretch = 0.0;
  std::int64_t seen = fruit->bullet_steps();
  while (sim.state().time < 0.05) {  // about two periods of the pair (omega = sqrt(k / mu) = 330 rad/s)
    sim.step();
    if (fruit->bullet_steps() == seen) continue;
    seen = fruit->bullet_steps();
    // At the Bullet step times the particle's and the fruit's velocities are synchronous.
    const Eigen::Vector3d p = mp * to_eigen(sim.state().velocity[0]) + mf * fruit->velocity();
    worst_p = std::max(worst_p, (p - p0).norm());
    const Eigen::Vector3d com = (mp * to_eigen(sim.state().position[0]) + mf * fruit->position()) / (mp + mf);
    worst_x = std::max(worst_x, (com - com0 - v_com * sim.state().time).norm());
    max_stretch = std::max(max_stretch, (to_eigen(sim.state().position[0]) - fruit->anchor_position(0)).norm());
  }
  std::printf("[fruit momentum] |P| %.3e, worst |dP| %.3e, worst COM error %.3e m over %.3e m, stretch %.3e m, "
              "fruit spin %.3e rad/s\n", p0.norm(), worst_p, worst_x, v_com.norm() * sim.state().time,
              max_stretch, fruit->angular_velocity().norm());
  EXPECT_GT(max_stretch, 1e-4);                    // the spring did work
  EXPECT_GT(fruit->angular_velocity().norm(), 0.1);
  EXPECT_LT(worst_p, 1e-12 * p0.norm() * 1e3);     // rounding only
  // The fruit lags the exact motion by about H/2 (semi-implicit Euler): ~ (mp/mf) |v_rel| H / 2 = 6e-8 m.
  EXPECT_LT(worst_x, 2e-7);
}

// ---- 4. torque ----

TEST(FruitTorque, OffCentreAnchorGivesAngularAccelerationTauOverI) {
  FruitSpec spec;
  // Fruit x axis along world z: the rotation about world z is resisted by I_x = m (b^2 + c^2) / 5.
  spec.world_from_fruit = geometry::RigidTransform::from_axis_angle({0, 1, 0}, -std::numbers::pi / 2);
  spec.attach_stiffness = 100.0;
  spec.attach_damping_ratio = 0.0;
  spec.substep = 1e-5;
  auto fruit = std::make_shared<FruitBody>(spec);
  const double arm = 0.02, delta = 1e-3;  // [m] anchor at +y arm; particle moved by delta along +x
  auto model = one_particle({0, arm, 0}, 1e-3, 1000.0);
  dem::Simulation sim = make_sim(model, 1e-6);
  fruit->attach_particles({0}, sim.state());
  sim.state().position[0].x += delta;
  sim.state().fixed[0] = 1;
  sim.add_coupling(fruit);
  sim.initialize();
  sim.run(1000);  // 1 ms: the anchor moves by ~1e-6 m, 0.1 % of delta
  const double t = fruit->bullet_time();
  ASSERT_NEAR(t, 1e-3, 1e-12);
  const double f = spec.attach_stiffness * delta;  // on the fruit, +x
  const double tau_z = -arm * f;                   // (0, arm, 0) x (f, 0, 0)
  const double i_x = ellipsoid_inertia(spec.mass, spec.semi_axes).x();
  const Eigen::Vector3d w = fruit->angular_velocity();
  std::printf("[fruit torque] w_z %.6e rad/s (tau t / I_x %.6e), w_x %.2e, w_y %.2e, v_x %.6e (F t / m %.6e)\n",
              w.z(), tau_z * t / i_x, w.x(), w.y(), fruit->velocity().x(), f * t / spec.mass);
  EXPECT_NEAR(w.z() / (tau_z * t / i_x), 1.0, 0.005);
  EXPECT_LT(std::hypot(w.x(), w.y()), 1e-6 * std::abs(w.z()));
  EXPECT_NEAR(fruit->velocity().x() / (f * t / spec.mass), 1.0, 0.005);
  EXPECT_NEAR(fruit->stalk_torque().z() / tau_z, 1.0, 0.005);
}

// ---- 5. contact with a kinematic plate ----

std::shared_ptr<const geometry::TriangleMesh> plate_mesh() {
  // 80 x 80 mm, top face at z = 0; the fruit touches it away from the top face's diagonal edge.
  return std::make_shared<const geometry::TriangleMesh>(
      geometry::make_box({-0.04 + 0.007, -0.04 + 0.003, -0.01}, {0.04 + 0.007, 0.04 + 0.003, 0.0}));
}

TEST(FruitContact, RestingOnAPlateItsWeightIsTheContactForce) {
  FruitSpec spec;
  spec.world_from_fruit = geometry::RigidTransform::from_translation({0, 0, spec.semi_axes.z() + 0.5e-3});
  spec.gravity = {0, 0, -kG};
  spec.substep = 1e-5;
  FruitBody fruit(spec);
  const int plate = fruit.add_kinematic_mesh(plate_mesh(), [](double) { return dem::MeshMotion{}; });
  EXPECT_EQ(fruit.n_kinematic_meshes(), 1);
  auto model = one_particle({5, 5, 5}, 1e-3, 1000.0);
  dem::State s = dem::State::initial(*model);
  fruit.apply(*model, s, 0.0);
  advance(fruit, *model, s, spec.substep, 5000);  // drops 0.5 mm in 10 ms, settles by 50 ms
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  const int n = 10000;
  for (int k = 0; k < n; ++k) {
    advance(fruit, *model, s, spec.substep, 1);
    mean += fruit.contact_force(plate) / n;
  }
  const double weight = spec.mass * kG;
  std::printf("[fruit contact] mean force on plate (%.4e, %.4e, %.6e) N, weight %.6e N, gap %.3e m, "
              "v %.2e m/s, w (%.2e %.2e %.2e), %d points\n", mean.x(), mean.y(), mean.z(), weight,
              fruit.position().z() - spec.semi_axes.z(), fruit.velocity().norm(), fruit.angular_velocity().x(),
              fruit.angular_velocity().y(), fruit.angular_velocity().z(), fruit.contact_points(plate));
  EXPECT_NEAR(-mean.z() / weight, 1.0, 0.005);
  EXPECT_LT(std::hypot(mean.x(), mean.y()), 0.01 * weight);
  EXPECT_EQ(fruit.kinematic_body_force_on(plate), -fruit.contact_force(plate));
  EXPECT_NEAR(fruit.position().z(), spec.semi_axes.z(), 0.2e-3);  // resting on its lowest point
  EXPECT_LT(fruit.velocity().norm(), 1e-4);  // no rolling away (exact contact points)
}

TEST(FruitContact, ATiltedFruitIsTouchedAtItsSupportHeight) {
  // A plate rising under a free fruit tilted by theta about y first pushes when its top reaches the ellipsoid's
  // support height below the centre, h = sqrt(a^2 sin^2 theta + c^2 cos^2 theta) (25.63 mm here). A support
  // function that is not the exact ellipsoid's (btMultiSphereShape with non-uniform scaling gives
  // a sin^2 theta + c cos^2 theta = 25.50 mm) misses it by 0.13 mm.
  FruitSpec spec;
  const double theta = std::numbers::pi / 6;
  spec.world_from_fruit = geometry::RigidTransform::from_axis_angle({0, 1, 0}, theta);
  spec.substep = 1e-5;
  FruitBody fruit(spec);
  const double a = spec.semi_axes.x(), c = spec.semi_axes.z();
  const double h = std::sqrt(a * a * std::sin(theta) * std::sin(theta) + c * c * std::cos(theta) * std::cos(theta));
  const double v = 0.01, z0 = -h - 0.1e-3;  // [m/s] up, from 0.1 mm below
  const int plate = fruit.add_kinematic_mesh(plate_mesh(), [v, z0](double t) {
    dem::MeshMotion m;
    m.world_from_mesh = geometry::RigidTransform::from_translation({0, 0, z0 + v * t});
    m.velocity = {0, 0, v};
    return m;
  });
  auto model = one_particle({5, 5, 5}, 1e-3, 1000.0);
  dem::State s = dem::State::initial(*model);
  fruit.apply(*model, s, 0.0);
  double z_touch = 0.0;
  for (int k = 0; k < 2000 && z_touch == 0.0; ++k) {
    advance(fruit, *model, s, spec.substep, 1);
    if (fruit.contact_force(plate).norm() > 0.0) z_touch = z0 + v * (fruit.bullet_time() - spec.substep);
  }
  std::printf("[fruit tilted] plate top at first push %.7e m below the centre, h = %.7e m, difference %.2e m\n",
              -z_touch, h, -z_touch - h);
  // Within one step of plate travel (v H = 0.1 um): the contact distance is the true ellipsoid's, not that of the
  // rounded shape GJK sees (which bulges out of it by about margin (1 - b/a) = 1 um off its axes).
  EXPECT_NEAR(-z_touch, h, v * spec.substep + 0.1e-6);
  EXPECT_GT(fruit.velocity().z(), 0.0);
}

TEST(FruitContact, APlateMovingUpCarriesTheFruitAtItsSpeed) {
  FruitSpec spec;
  spec.world_from_fruit = geometry::RigidTransform::from_translation({0, 0, spec.semi_axes.z()});
  spec.gravity = {0, 0, -kG};
  spec.substep = 1e-5;
  FruitBody fruit(spec);
  const double v = 0.05;  // [m/s] up
  const int plate = fruit.add_kinematic_mesh(plate_mesh(), [v](double t) {
    dem::MeshMotion m;
    m.world_from_mesh = geometry::RigidTransform::from_translation({0, 0, v * t});
    m.velocity = {0, 0, v};
    return m;
  });
  auto model = one_particle({5, 5, 5}, 1e-3, 1000.0);
  dem::State s = dem::State::initial(*model);
  fruit.apply(*model, s, 0.0);
  advance(fruit, *model, s, spec.substep, 10000);  // 0.1 s, 5 mm of travel
  const double t = fruit.time();
  std::printf("[fruit lift] v_z %.6e m/s (plate %.3e), fruit z - plate z - c = %.3e m, force on plate %.5e N\n",
              fruit.velocity().z(), v, fruit.position().z() - v * t - spec.semi_axes.z(),
              fruit.contact_force(plate).z());
  EXPECT_NEAR(fruit.velocity().z() / v, 1.0, 0.01);
  EXPECT_NEAR(fruit.position().z() - v * t, spec.semi_axes.z(), 0.2e-3);
  EXPECT_LT(std::hypot(fruit.velocity().x(), fruit.velocity().y()), 1e-3 * v);
}

// ---- 7. checkpoint and restart ----

// A fruit (soft contact, gravity) squeezed between two kinematic plates, the upper one sliding sideways (friction),
// whose contact manifolds end up in the dispatcher in another order than the meshes': the fruit rests on the lower
// plate, which then leaves the broadphase's reach while the upper one comes within it (its pair and manifold made
// first) and comes back (its own made anew, after the upper one's). One particle is bonded to the fruit (an anchor
// spring). The fruit restarted from a checkpoint taken while both plates press (two points each) steps on
// bit-identically: every pose, velocity and contact force, and in the end its whole state, Bullet's manifolds
// included, byte for byte.
struct SqueezedFruit {
  static FruitSpec spec() {
    FruitSpec f;
    f.contact_stiffness = 2e4;
    f.attach_stiffness = 50.0;
    f.gravity = {0, 0, -kG};
    f.substep = 1e-5;
    return f;
  }
  // The fruit rests on it; it drops away from 5 to 10 ms (the fruit falls), then comes back 0.3 mm under the
  // fruit's rest height and rises at 20 mm/s for 15 ms.
  static dem::MeshMotion below(double t) {
    dem::MeshMotion m;
    double z = -24.0e-3;
    if (t >= 5e-3 && t < 10e-3) {
      z = -0.1;
    } else if (t >= 10e-3) {
      z = -24.3e-3 + 20e-3 * std::min(t - 10e-3, 15e-3);
      if (t < 25e-3) m.velocity = {0, 0, 20e-3};
    }
    m.world_from_mesh = geometry::RigidTransform::from_translation({0, 0, z});
    return m;
  }
  // Face down, out of reach until 5 ms, then 0.5 mm over the fruit; from 12 ms it comes down at 100 mm/s to 0.2 mm
  // into the fruit's top and stays there, sliding along x at 5 mm/s.
  static dem::MeshMotion above(double t) {
    dem::MeshMotion m;
    m.world_from_mesh = geometry::RigidTransform::from_axis_angle({1, 0, 0}, std::numbers::pi);
    double x = 0.0, z = 0.1;
    if (t >= 5e-3) z = 24.5e-3;
    if (t >= 12e-3) {
      z = std::max(24.5e-3 - 0.1 * (t - 12e-3), 23.8e-3);
      x = 5e-3 * (t - 12e-3);
      m.velocity = {5e-3, 0, z > 23.8e-3 ? -0.1 : 0.0};
    }
    m.world_from_mesh.translation = {x, 0, z};
    return m;
  }
  SqueezedFruit() : fruit(spec()) {
    fruit.add_kinematic_mesh(plate_mesh(), below);
    fruit.add_kinematic_mesh(plate_mesh(), above);
  }
  FruitBody fruit;
};

TEST(FruitCheckpoint, ARestoredFruitStepsOnBitIdenticallyWithItsContactManifolds) {
  auto model = one_particle({-30.5e-3, 0, 0}, 1e-3, 1000.0);
  dem::State s = dem::State::initial(*model);
  SqueezedFruit a;
  a.fruit.attach_particles({0}, s);
  s.position[0].x -= 0.1e-3;  // the anchor spring pulls
  a.fruit.apply(*model, s, 0.0);
  const double dt = SqueezedFruit::spec().substep;
  advance(a.fruit, *model, s, dt, 2500);  // 25 ms: the lower plate carries the fruit up, the upper one presses
  ASSERT_GT(a.fruit.contact_points(0), 0);
  ASSERT_GT(a.fruit.contact_points(1), 0);
  const std::string saved = a.fruit.checkpoint();

  dem::State s_b = s;
  SqueezedFruit b;
  b.fruit.restore(saved, "test");
  EXPECT_EQ(b.fruit.checkpoint(), saved);
  EXPECT_EQ(b.fruit.attached_particles(), a.fruit.attached_particles());
  for (int k = 0; k < 1500; ++k) {
    advance(a.fruit, *model, s, dt, 1);
    advance(b.fruit, *model, s_b, dt, 1);
    ASSERT_EQ(b.fruit.position(), a.fruit.position()) << "step " << k;
    ASSERT_EQ(b.fruit.velocity(), a.fruit.velocity()) << "step " << k;
    ASSERT_EQ(b.fruit.angular_velocity(), a.fruit.angular_velocity()) << "step " << k;
    ASSERT_EQ(b.fruit.stalk_force(), a.fruit.stalk_force()) << "step " << k;
    for (int m = 0; m < 2; ++m) {
      ASSERT_EQ(b.fruit.contact_force(m), a.fruit.contact_force(m)) << "step " << k << " mesh " << m;
      ASSERT_EQ(b.fruit.contact_points(m), a.fruit.contact_points(m)) << "step " << k << " mesh " << m;
    }
  }
  EXPECT_GT(a.fruit.contact_force(1).norm(), 0.1);
  EXPECT_EQ(b.fruit.checkpoint(), a.fruit.checkpoint());
}

TEST(FruitCheckpoint, ARecordOfAnotherFruitIsRefused) {
  auto model = one_particle({5, 5, 5}, 1e-3, 1000.0);
  dem::State s = dem::State::initial(*model);
  SqueezedFruit a;
  a.fruit.apply(*model, s, 0.0);
  advance(a.fruit, *model, s, 1e-5, 10);
  const std::string saved = a.fruit.checkpoint();
  FruitBody one_mesh(SqueezedFruit::spec());
  one_mesh.add_kinematic_mesh(plate_mesh(), SqueezedFruit::below);
  try {
    one_mesh.restore(saved, "fruit.bin");
    ADD_FAILURE() << "a fruit with another number of meshes should refuse the record";
  } catch (const dem::StateFormatError& e) {
    EXPECT_NE(std::string(e.what()).find("fruit.bin"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("kinematic meshes"), std::string::npos) << e.what();
  }
  SqueezedFruit b;
  EXPECT_THROW(b.fruit.restore(saved.substr(0, saved.size() / 2), "fruit.bin"), dem::StateFormatError);
}

// ---- 8. validation ----

void expect_invalid(const FruitSpec& spec, const std::string& key) {
  try {
    spec.validate();
    ADD_FAILURE() << "no error for " << key;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("FruitSpec." + key), std::string::npos) << e.what();
  }
}

TEST(FruitSpecValidate, RejectsBadValuesNamingTheKey) {
  EXPECT_NO_THROW(FruitSpec{}.validate());
  FruitSpec s;
  s.mass = 0.0;
  expect_invalid(s, "mass");
  s = {};
  s.semi_axes = {0.03, -0.01, 0.02};
  expect_invalid(s, "semi_axes");
  s = {};
  s.world_from_fruit.rotation(0, 0) = 2.0;
  expect_invalid(s, "world_from_fruit");
  s = {};
  s.gravity.x() = std::nan("");
  expect_invalid(s, "gravity");
  s = {};
  s.attach_stiffness = -1.0;
  expect_invalid(s, "attach_stiffness");
  s = {};
  s.attach_damping_ratio = -0.1;
  expect_invalid(s, "attach_damping_ratio");
  s = {};
  s.substep = 0.0;
  expect_invalid(s, "substep");
  s = {};
  s.friction = -0.2;
  expect_invalid(s, "friction");
  s = {};
  s.restitution = 1.5;
  expect_invalid(s, "restitution");
  s = {};
  s.velocity.z() = INFINITY;
  expect_invalid(s, "velocity");
  // The constructor validates; attaching needs a positive stiffness and valid, distinct indices.
  s = {};
  s.mass = -1.0;
  EXPECT_THROW(FruitBody{s}, std::invalid_argument);
  auto model = one_particle({0, 0, 0}, 1e-3, 1000.0);
  const dem::State st = dem::State::initial(*model);
  FruitBody loose{FruitSpec{}};
  EXPECT_THROW(loose.attach_particles({0}, st), std::invalid_argument);
  FruitSpec stiff;
  stiff.attach_stiffness = 10.0;
  FruitBody fruit{stiff};
  EXPECT_THROW(fruit.attach_particles({1}, st), std::invalid_argument);
  EXPECT_THROW(fruit.attach_particles({0, 0}, st), std::invalid_argument);
  EXPECT_EQ(fruit.n_attached(), 0);
  fruit.attach_particles({0}, st);
  EXPECT_EQ(fruit.n_attached(), 1);
  EXPECT_THROW(fruit.add_kinematic_mesh(nullptr, [](double) { return dem::MeshMotion{}; }), std::invalid_argument);
  EXPECT_THROW(fruit.add_kinematic_mesh(plate_mesh(), dem::MeshMotionFn{}), std::invalid_argument);
}

}  // namespace
}  // namespace stalklab::effectors
