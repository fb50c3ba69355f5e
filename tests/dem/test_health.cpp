// A run that goes wrong says so (dem/health.h): each trigger of the per-step check stops the run at once with the
// step, the particle and the cause; a stable run never trips it.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "dem/health.h"
#include "dem/simulation.h"
#include "dem/stalk_builder.h"
#include "lab/bend_test.h"
#include "lab/loading.h"
#include "tests/dem/test_support.h"

namespace stalklab::dem {
namespace {

BondParams strong_bond() {
  BondParams b;
  b.normal_stiffness = 2.5e11;
  b.shear_stiffness = 0.8e11;
  b.radius = 0.16e-3;
  b.tensile_strength = b.shear_strength = 1e12;
  return b;
}

Simulation bonded_pair() {
  const BondParams b = strong_bond();
  SimulationSettings settings;
  return Simulation(test::two_particles(0.2e-3, 0.4e-3, {0.5, 0.5, 0.0}, &b), settings);
}

std::string message_of(Simulation& sim, int steps) {
  try {
    sim.run(steps);
  } catch (const InstabilityError& e) {
    EXPECT_EQ(e.problem().step, sim.state().step);  // stopped at the step that went wrong
    return e.what();
  }
  return {};
}

TEST(Health, ANonFiniteForceStopsTheRunAtOnce) {
  Simulation sim = bonded_pair();
  sim.run(3);
  sim.state().external_force[1] = {std::numeric_limits<double>::quiet_NaN(), 0, 0};
  const std::string m = message_of(sim, 10);
  EXPECT_NE(m.find("particle 1 has a non-finite force"), std::string::npos) << m;
  EXPECT_NE(m.find("step 4"), std::string::npos) << m;
  EXPECT_NE(m.find("likely cause"), std::string::npos) << m;
}

TEST(Health, ValuesNearTheLargestDoubleAreNamedAsSuch) {
  Simulation sim = bonded_pair();
  sim.initialize();
  State s = sim.state();
  s.position[0] = {1e308, 1e308, 0};  // finite each, their sum is not (a step would turn the bond force to NaN)
  HealthSettings hs;
  const HealthDomain everywhere{{-1.7e308, -1.7e308, -1.7e308}, {1.7e308, 1.7e308, 1.7e308}};  // none to leave
  const auto p = find_health_problem(sim.model(), s, sim.dt(), everywhere, hs);
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(p->particle, 0);
  EXPECT_NE(p->what.find("near the largest double"), std::string::npos) << p->what;
}

TEST(Health, AParticleFasterThanHalfItsRadiusPerStepStopsTheRun) {
  Simulation sim = bonded_pair();
  sim.initialize();
  // 0.5 r / dt is the bound; a kick of twice that in one step
  sim.state().velocity[0] = {2.0 * 0.5 * 0.2e-3 / sim.dt(), 0, 0};
  const std::string m = message_of(sim, 5);
  EXPECT_NE(m.find("particle 0 moves at"), std::string::npos) << m;
  EXPECT_NE(m.find("time step is too large"), std::string::npos) << m;
}

TEST(Health, AParticleLeavingTheDomainStopsTheRun) {
  Simulation sim = bonded_pair();
  sim.initialize();
  sim.state().position[1] = {5.0, 0, 0};  // flung 5 m away (the domain: the box grown by 1 m at least)
  const std::string m = message_of(sim, 5);
  EXPECT_NE(m.find("particle 1 left the domain"), std::string::npos) << m;
}

TEST(Health, OffLetsTheRunGoOnAndTheCheckCanBeCalledOnItsOwn) {
  const BondParams b = strong_bond();
  SimulationSettings settings;
  settings.health.enabled = false;
  Simulation sim(test::two_particles(0.2e-3, 0.4e-3, {0.5, 0.5, 0.0}, &b), settings);
  sim.initialize();
  sim.state().position[1] = {5.0, 0, 0};
  EXPECT_NO_THROW(sim.run(2));
  const HealthDomain domain = health_domain(State::initial(sim.model()), HealthSettings{});
  const auto p = find_health_problem(sim.model(), sim.state(), sim.dt(), domain, HealthSettings{});
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(p->particle, 1);
}

// A run cannot create energy (lab/loading.h energy_problem): past 10 % of the stroke, a gain of the particles'
// mechanical energy beyond the tool's work stops the stroke as unstable. Here the pair is set drifting at 0.1 m/s
// after the stroke began (kinetic energy 2 x 1/2 m v^2 = 2.9e-10 J from nothing) while the driver reports 1e-12 J.
TEST(Health, EnergyGainedBeyondTheToolsWorkStopsTheStroke) {
  Simulation sim = bonded_pair();
  lab::LoadProfile profile;
  profile.speed = 0.5;
  profile.ramp = 0.01e-3;
  profile.stroke = 0.2e-3;
  bool started = false;
  lab::StrokeDriver driver;
  driver.before_step = [&](double) {
    if (started) return;
    started = true;
    for (int i = 0; i < 2; ++i) sim.state().velocity[i] = {0.1, 0.0, 0.0};
  };
  driver.force = [] { return 0.0; };
  driver.work = [] { return 1e-12; };
  double last_travel = 0.0;
  try {
    lab::run_stroke(sim, profile, driver, 50, [&](const lab::StrokeSample& s) { last_travel = s.travel; }, {});
    ADD_FAILURE() << "a stroke whose energy grew beyond the work went on";
  } catch (const InstabilityError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("mechanical energy grew"), std::string::npos) << m;
    EXPECT_NE(m.find("more than the work"), std::string::npos) << m;
    EXPECT_NE(m.find("likely cause"), std::string::npos) << m;
    // The first sample past 10 % of the stroke: the samples before it went through.
    EXPECT_LT(last_travel, lab::kEnergyCheckFromStroke * profile.stroke);
    EXPECT_EQ(e.problem().step, sim.state().step);
  }
  // The rule on its own, against its closed form: allowed gain = W + 0.1 (W + U_start + U + K_start) + 1e-15 J.
  lab::StrokeSample s;
  s.work = 1e-10;
  s.travel = 0.5 * profile.stroke;
  const lab::MechanicalEnergy start{0.0, 2e-10, 5e-6};  // kinetic, stored, potential
  lab::MechanicalEnergy now{0.0, 4e-10, 5e-6 - 1e-10};  // gravity gave 1e-10 J, the bonds took 2e-10 J
  const double allowed = 1e-10 + 0.1 * (1e-10 + 2e-10 + 4e-10) + 1e-15;
  now.kinetic = allowed - 1e-10 - 1e-12;  // the gain, kinetic + 2e-10 - 1e-10, just inside
  EXPECT_FALSE(lab::energy_problem(s, profile.stroke, 7, start, now).has_value());
  now.kinetic = allowed - 1e-10 + 1e-12;  // just outside
  ASSERT_TRUE(lab::energy_problem(s, profile.stroke, 7, start, now).has_value());
  EXPECT_EQ(lab::energy_problem(s, profile.stroke, 7, start, now)->step, 7);
  s.travel = 0.05 * profile.stroke;  // before 10 % of the stroke: not checked
  EXPECT_FALSE(lab::energy_problem(s, profile.stroke, 7, start, now).has_value());
  s.travel = 0.5 * profile.stroke;
  now.kinetic = std::numeric_limits<double>::quiet_NaN();  // a non-finite energy is a problem too
  EXPECT_TRUE(lab::energy_problem(s, profile.stroke, 7, start, now).has_value());
}

// The health switch also turns the energy check off.
TEST(Health, OffAlsoTurnsTheEnergyCheckOff) {
  const BondParams b = strong_bond();
  SimulationSettings settings;
  settings.health.enabled = false;
  Simulation sim(test::two_particles(0.2e-3, 0.4e-3, {0.5, 0.5, 0.0}, &b), settings);
  lab::LoadProfile profile;
  profile.speed = 0.5;
  profile.ramp = 0.01e-3;
  profile.stroke = 0.05e-3;
  bool started = false;
  lab::StrokeDriver driver;
  driver.before_step = [&](double) {
    if (!started) sim.state().velocity[0] = sim.state().velocity[1] = {0.1, 0.0, 0.0};
    started = true;
  };
  driver.force = [] { return 0.0; };
  driver.work = [] { return 0.0; };
  EXPECT_NO_THROW(lab::run_stroke(sim, profile, driver, 10, [](const lab::StrokeSample&) {}, {}));
}

// A stable protocol run never trips the check, even with a probe driven at 400 m/s: the time-step policy takes the
// tool speed into account (TimeStepPolicy::max_relative_speed), so no particle outruns its step.
TEST(Health, StableBendRunsNeverTripTheCheck) {
  lab::BendSpec spec;
  spec.stalk.length = 10e-3;
  spec.stalk.particle_radius = 0.4e-3;
  spec.rig.span = 7e-3;
  spec.stroke = 0.3e-3;
  spec.ramp = 0.05e-3;
  spec.probe_speed = 0.5;
  spec.curve_points = 30;
  EXPECT_NO_THROW((void)lab::run_bend(spec));
  spec.probe_speed = 400.0;
  spec.stroke = 2e-3;
  spec.ramp = 0.0;
  EXPECT_NO_THROW((void)lab::run_bend(spec));
}

}  // namespace
}  // namespace stalklab::dem
