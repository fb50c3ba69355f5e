// The force-limited two-finger gripper (effectors/gripper.h): it holds a bonded stalk at its set force (integral
// action of the admittance loop), closes at close_speed before contact and opens after release (closed form),
// holds against an external body (extra reaction) and rejects bad specs naming the key.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "dem/simulation.h"
#include "dem/stalk_builder.h"
#include "effectors/gripper.h"

namespace stalklab::effectors {
namespace {

// A model with one particle far from the gripper, for the motion tests that need no contact.
std::shared_ptr<const dem::Model> lone_particle_model(dem::MaterialIndex& pad) {
  dem::ModelBuilder b;
  const auto grain = b.add_material({"stalk", 867.5, 3.25e8, 0.26});
  pad = b.add_material(tool_material_preset("rubber").material);
  b.set_interaction(grain, pad, {0.5, 0.5, 0.0});
  b.add_particle({0.0, 0.0, 1.0}, 1e-3, grain);  // 1 m away
  return b.build();
}

dem::SimulationSettings fixed_step(double dt) {
  dem::SimulationSettings set;
  set.dt = dt;
  return set;
}

double measured_force(const dem::Simulation& sim, const Gripper& g, int k) {
  const dem::Vec3 f = sim.mesh_force(g.body(k));
  return -Eigen::Vector3d(f.x, f.y, f.z).dot(g.closing_direction(k));
}

// ---- 1. holding a bonded stalk at the set force ----

struct HoldResult {
  double mean_grip = 0.0;       // [N] mean filtered grip force over the hold window
  double mean_dem = 0.0;        // [N] mean of the engine's pad reactions (sim.mesh_force) over the same window
  double max_dev = 0.0;         // [N] largest |grip - F_set| in the window
  double hold_start = 0.0;      // [s]
  double gap = 0.0;             // [m] at the end
  double t_end = 0.0;           // [s]
  std::uint64_t hash = 0;
  std::int64_t steps = 0;
  std::size_t breaks = 0;
};

// A short coarse stalk (r = 0.4 mm, L = 8 mm, D = 3.68 mm: 135 particles), free (no gravity, no support), between
// rubber pads; the gripper closes on its middle, holds, and the force is averaged over `hold` seconds after
// `settle` seconds of holding.
HoldResult grip_stalk(double force_limit, double settle, double hold) {
  dem::StalkSpec ss;
  ss.particle_radius = 0.4e-3;
  ss.length = 8e-3;
  ss.diameter = 3.68e-3;
  const ToolMaterial rubber = tool_material_preset("rubber");
  ss.extra_tools.push_back({rubber.material, {0.5, 0.8, 0.0, dem::RollingModel::kEdemStandard}});
  const dem::StalkModel stalk = dem::build_stalk(ss);
  dem::SimulationSettings set;
  set.bond_damping_ratio = 0.05;  // some internal damping so the held stalk's vibration dies out
  dem::Simulation sim(stalk.model, set);

  GripperSpec gs;
  gs.centre = Eigen::Vector3d(0.5 * ss.length, 0.0, 0.0);
  gs.pad_size = {6e-3, 2e-3, 6e-3};
  // The coarse FCC lattice's surface lies inside the nominal diameter: open 0.15 mm beyond the particles.
  double half_width = 0.0;
  for (int i = 0; i < stalk.model->n_particles(); ++i)
    half_width = std::max(half_width, std::abs(sim.state().position[i].y) + stalk.model->radius[i]);
  gs.opening = 2.0 * half_width + 0.3e-3;
  gs.close_speed = 0.1;
  gs.force_limit = force_limit;
  gs.material = rubber;
  Gripper g(gs);
  g.attach(sim, stalk.extra_tool_materials[0]);
  sim.initialize();

  HoldResult r;
  const double t_max = 0.05;
  int n = 0;
  while (sim.state().time < t_max) {
    sim.step();
    ++r.steps;
    if (!g.holding()) continue;
    const double since = sim.state().time - g.hold_start_time();
    if (since < settle) continue;
    if (since > settle + hold) break;
    r.mean_grip += g.grip_force();
    // The controller read the reactions of the previous step; the engine's now are those of this step: average
    // both over the same window (a shift by one step).
    r.mean_dem += 0.5 * (measured_force(sim, g, 0) + measured_force(sim, g, 1));
    r.max_dev = std::max(r.max_dev, std::abs(g.grip_force() - force_limit));
    ++n;
  }
  EXPECT_TRUE(g.holding()) << "never reached " << force_limit << " N by t = " << sim.state().time << " s";
  EXPECT_GT(n, 0);
  r.mean_grip /= std::max(n, 1);
  r.mean_dem /= std::max(n, 1);
  r.hold_start = g.hold_start_time();
  r.gap = g.gap();
  r.t_end = sim.state().time;
  r.hash = sim.state_hash();
  r.breaks = sim.breaks().size();
  std::printf("[ gripper ] F_set %.2f N: %d particles, dt %.3g s, hold from %.3f ms, mean grip %.4f N (error %+.3f %%), "
              "DEM %.4f N, max dev %.3f N, gap %.4f mm, %lld steps, %zu breaks\n",
              force_limit, stalk.model->n_particles(), sim.dt(), 1e3 * r.hold_start, r.mean_grip,
              100.0 * (r.mean_grip / force_limit - 1.0), r.mean_dem, r.max_dev, 1e3 * r.gap,
              static_cast<long long>(r.steps), r.breaks);
  return r;
}

TEST(Gripper, HoldsABondedStalkAtTheForceLimit) {
  for (const double f_set : {2.0, 8.0}) {
    const HoldResult r = grip_stalk(f_set, 0.0, 3e-3);  // the whole hold phase, from its start
    EXPECT_NEAR(r.mean_grip / f_set, 1.0, 0.05) << "F_set " << f_set << " N";
    // The controller's force is the engine's pad reaction (through the filter).
    EXPECT_NEAR(r.mean_dem / r.mean_grip, 1.0, 0.02) << "F_set " << f_set << " N";
    EXPECT_LT(r.gap, 3.68e-3) << "the pads closed on the stalk";
    EXPECT_EQ(r.breaks, 0u) << "a grip this soft should not break bonds";
  }
}

TEST(Gripper, StalkGripIsDeterministic) {
  const HoldResult a = grip_stalk(4.0, 0.0, 2e-4);
  const HoldResult b = grip_stalk(4.0, 0.0, 2e-4);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.hash, b.hash);
  EXPECT_EQ(a.mean_grip, b.mean_grip);
}

// ---- 2. approach at close_speed ----

// Closed form before contact: gap(t) = opening - 2 close_speed (t - delay) for t >= delay, opening before; each
// pad translates along its closing direction at close_speed.
TEST(Gripper, ClosesAtCloseSpeedBeforeContact) {
  dem::MaterialIndex pad = 0;
  auto model = lone_particle_model(pad);
  dem::Simulation sim(model, fixed_step(1e-6));
  GripperSpec gs;
  gs.centre = {1e-3, 2e-3, 3e-3};
  gs.closing_axis = {0.0, 1.0, 1.0};  // oblique, to exercise the frame
  gs.opening = 6e-3;
  gs.close_speed = 0.05;
  gs.delay = 1.2345e-4;  // not a multiple of dt
  Gripper g(gs);
  g.attach(sim, pad);
  EXPECT_EQ(sim.mesh_body(g.body(0)).max_speed, gs.close_speed);
  EXPECT_EQ(sim.mesh_body(g.body(1)).max_speed, gs.close_speed);
  const Eigen::Vector3d y = gs.closing_axis.normalized();
  for (int step = 1; step <= 40000; ++step) {  // 40 ms: 2 mm of 3 mm travel per finger
    sim.step();
    const double t = sim.state().time;
    const double exact = t < gs.delay ? gs.opening : gs.opening - 2.0 * gs.close_speed * (t - gs.delay);
    ASSERT_NEAR(g.gap(), exact, 1e-12) << "t = " << t;
    if (step % 1000 == 0) {
      for (int k = 0; k < 2; ++k) {
        const dem::MeshMotion& m = sim.mesh_motion(g.body(k));
        const Eigen::Vector3d d = g.closing_direction(k);
        EXPECT_NEAR((m.velocity - gs.close_speed * d).norm(), 0.0, 1e-9) << "finger " << k << " t = " << t;
        // The pad face (box centre + half thickness along d) is gap/2 from the centre.
        const Eigen::Vector3d face = m.world_from_mesh.translation + 0.5 * gs.pad_size.y() * d;
        EXPECT_NEAR((face - (gs.centre - 0.5 * g.gap() * d)).norm(), 0.0, 1e-12) << "finger " << k;
        EXPECT_NEAR((m.world_from_mesh.rotation.col(1) - y).norm(), 0.0, 1e-12);
      }
    }
  }
  EXPECT_EQ(g.grip_force(), 0.0);
  EXPECT_FALSE(g.holding());
  EXPECT_TRUE(std::isnan(g.hold_start_time()));
}

// ---- 3. release and validation ----

// After release_time the fingers open at close_speed back to the initial opening and stop there.
TEST(Gripper, ReleaseOpensToTheInitialOpening) {
  dem::MaterialIndex pad = 0;
  auto model = lone_particle_model(pad);
  dem::Simulation sim(model, fixed_step(1e-6));
  GripperSpec gs;
  gs.opening = 6e-3;
  gs.close_speed = 0.05;
  gs.release_time = 10e-3;  // closes 2 * 0.5 mm, then opens
  Gripper g(gs);
  g.attach(sim, pad);
  double min_gap = gs.opening;
  while (sim.state().time < 40e-3) {
    sim.step();
    const double t = sim.state().time;
    min_gap = std::min(min_gap, g.gap());
    const double closed = gs.opening - 2.0 * gs.close_speed * gs.release_time;
    const double exact = t <= gs.release_time ? gs.opening - 2.0 * gs.close_speed * t
                                              : std::min(gs.opening, closed + 2.0 * gs.close_speed * (t - gs.release_time));
    ASSERT_NEAR(g.gap(), exact, 1e-12) << "t = " << t;
  }
  EXPECT_NEAR(min_gap, 5e-3, 1e-9);
  EXPECT_EQ(g.gap(), gs.opening);
  EXPECT_EQ(g.closing_speed(0), 0.0);
  EXPECT_EQ(g.travel(1), 0.0);
}

// Stops: an empty gripper closes fully (gap 0) and stays shut; it never crosses.
TEST(Gripper, EmptyGripperClosesToZeroGap) {
  dem::MaterialIndex pad = 0;
  auto model = lone_particle_model(pad);
  dem::Simulation sim(model, fixed_step(1e-6));
  GripperSpec gs;
  gs.opening = 1e-3;
  gs.close_speed = 0.1;
  Gripper g(gs);
  g.attach(sim, pad);
  sim.run(20000);  // 20 ms: twice the time to close
  EXPECT_NEAR(g.gap(), 0.0, 1e-15);
  EXPECT_NEAR(g.travel(0), 0.5e-3, 1e-15);
  EXPECT_NEAR(g.travel(1), 0.5e-3, 1e-15);
  EXPECT_EQ(g.closing_speed(0), 0.0);
}

void expect_rejected(const GripperSpec& s, const std::string& key) {
  try {
    s.validate();
    ADD_FAILURE() << "accepted a bad " << key;
  } catch (const ToolError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(key + " = "), std::string::npos) << m;
    EXPECT_NE(m.find("valid:"), std::string::npos) << m;
    EXPECT_NE(m.find("gripper 'g'"), std::string::npos) << m;
  }
}

TEST(Gripper, ValidateNamesTheKeyAndTheRange) {
  GripperSpec ok;
  ok.name = "g";
  EXPECT_NO_THROW(ok.validate());
  auto bad = [&](auto edit, const std::string& key) {
    GripperSpec s = ok;
    edit(s);
    expect_rejected(s, key);
  };
  bad([](GripperSpec& s) { s.opening = 0.0; }, "opening");
  bad([](GripperSpec& s) { s.opening = kInfinity; }, "opening");
  bad([](GripperSpec& s) { s.close_speed = -0.1; }, "close_speed");
  bad([](GripperSpec& s) { s.force_limit = 0.0; }, "force_limit");
  bad([](GripperSpec& s) { s.force_limit = std::nan(""); }, "force_limit");
  bad([](GripperSpec& s) { s.delay = -1e-3; }, "delay");
  bad([](GripperSpec& s) { s.release_time = 0.0; }, "release_time");  // not after delay = 0
  bad([](GripperSpec& s) { s.gain = -1.0; }, "gain");
  bad([](GripperSpec& s) { s.filter_time = -1e-6; }, "filter_time");
  bad([](GripperSpec& s) { s.pad_size.z() = 0.0; }, "pad_size");
  bad([](GripperSpec& s) { s.closing_axis.setZero(); }, "closing_axis");
  bad([](GripperSpec& s) { s.stalk_axis = {0.0, -2.0, 0.0}; }, "stalk_axis");  // parallel to closing
  bad([](GripperSpec& s) { s.centre.x() = kInfinity; }, "centre");
  GripperSpec s = ok;
  s.force_limit = -3.0;
  EXPECT_THROW(Gripper{s}, ToolError);
  EXPECT_DOUBLE_EQ(ok.effective_gain(), ok.close_speed / (kGripperAutoGainBand * ok.force_limit));
}

// A closed-loop motion is called once per new time; a repeated time returns the same pose, an earlier one throws.
TEST(Gripper, MotionFunctionGuardsRepeatedAndEarlierTimes) {
  dem::MaterialIndex pad = 0;
  auto model = lone_particle_model(pad);
  dem::Simulation sim(model, fixed_step(1e-6));
  Gripper g(GripperSpec{});
  g.attach(sim, pad);
  EXPECT_THROW(g.attach(sim, pad), std::logic_error);
  sim.run(100);
  const dem::MeshMotionFn& fn = sim.mesh_body(g.body(0)).motion;
  const double t = sim.state().time;
  const double gap = g.gap();
  const dem::MeshMotion again = fn(t);
  EXPECT_EQ(g.gap(), gap);
  EXPECT_EQ((again.world_from_mesh.translation - sim.mesh_motion(g.body(0)).world_from_mesh.translation).norm(), 0.0);
  EXPECT_THROW(fn(0.5 * t), std::logic_error);
}

// ---- 4. holding against an external body ----

// A constant F_set opposing closing on each finger, switched on at t_on: the fingers stop. Closed form of the
// coast after the switch (first-order filter tau, speed saturated until F^f = (1 - band) F_set, then
// v = gain F_set e^{-t/tau}): each finger travels close_speed * tau * (ln(1/band) + 1) more, then rests.
TEST(Gripper, ExtraReactionAtTheSetForceStopsTheFingers) {
  dem::MaterialIndex pad = 0;
  auto model = lone_particle_model(pad);
  const double dt = 1e-7;
  dem::Simulation sim(model, fixed_step(dt));
  GripperSpec gs;
  gs.force_limit = 3.0;
  gs.close_speed = 0.05;
  gs.filter_time = 20e-6;
  Gripper g(gs);
  const double t_on = 1e-3;
  const Gripper* gp = &g;
  g.set_extra_reaction([gp, &gs, t_on](int finger) -> Eigen::Vector3d {
    if (gp->time() < t_on) return Eigen::Vector3d::Zero();
    return -gs.force_limit * gp->closing_direction(finger);  // pushes the finger back
  });
  g.attach(sim, pad);
  double gap_on = 0.0;
  while (sim.state().time < t_on) sim.step();
  gap_on = g.gap();
  sim.run(static_cast<std::int64_t>(1e-3 / dt));  // 50 filter times
  const double gap_settled = g.gap();
  sim.run(static_cast<std::int64_t>(1e-3 / dt));
  EXPECT_TRUE(g.holding());
  EXPECT_NEAR(g.grip_force(), gs.force_limit, 1e-9 * gs.force_limit);
  EXPECT_NEAR(g.gap(), gap_settled, 1e-12) << "the fingers still move";
  const double coast = gs.close_speed * gs.filter_time * (std::log(1.0 / kGripperAutoGainBand) + 1.0);
  EXPECT_NEAR((gap_on - g.gap()) / (2.0 * coast), 1.0, 0.02) << "coast " << 0.5 * (gap_on - g.gap()) << " m";
  EXPECT_LT(std::abs(g.closing_speed(0)), 1e-9);
}

// A rigid body of stiffness K on each pad (F = K (s - s_c), s_c = 1 mm): integral action puts each finger at
// s_c + F_set/K exactly, with no steady error, and the loop is stable (gain K dt << 2).
TEST(Gripper, ExtraSpringReactionSettlesAtTheSetForce) {
  dem::MaterialIndex pad = 0;
  auto model = lone_particle_model(pad);
  const double dt = 1e-6;
  dem::Simulation sim(model, fixed_step(dt));
  GripperSpec gs;
  gs.force_limit = 5.0;
  gs.close_speed = 0.1;
  Gripper g(gs);
  const double k_contact = 2e5, s_c = 1e-3;
  const Gripper* gp = &g;
  g.set_extra_reaction([gp, k_contact, s_c](int finger) -> Eigen::Vector3d {
    const double f = k_contact * std::max(0.0, gp->travel(finger) - s_c);
    return -f * gp->closing_direction(finger);
  });
  g.attach(sim, pad);
  sim.run(static_cast<std::int64_t>(20e-3 / dt));  // 10 ms to contact, then >> 1/(gain K) = 50 us
  EXPECT_TRUE(g.holding());
  EXPECT_NEAR(g.grip_force() / gs.force_limit, 1.0, 1e-6);
  for (int k = 0; k < 2; ++k) EXPECT_NEAR(g.travel(k), s_c + gs.force_limit / k_contact, 1e-10) << "finger " << k;
  EXPECT_GT(g.hold_start_time(), s_c / gs.close_speed);
  EXPECT_LT(g.hold_start_time(), s_c / gs.close_speed + 1e-3);
}

// Mirrored drive (one actuator): the body touches finger 0 only; the fingers move together on the mean force, so
// finger 0 ends at 2 F_set (s = s_c + 2 F_set / K) and the mean is F_set. Independent drive: finger 0 holds F_set
// while finger 1, meeting nothing, closes until the pad faces meet (gap 0).
TEST(Gripper, MirroredDriveUsesTheMeanForce) {
  for (const FingerDrive drive : {FingerDrive::kMirrored, FingerDrive::kIndependent}) {
    dem::MaterialIndex pad = 0;
    auto model = lone_particle_model(pad);
    dem::Simulation sim(model, fixed_step(1e-6));
    GripperSpec gs;
    gs.force_limit = 2.0;
    gs.close_speed = 0.1;
    gs.drive = drive;
    Gripper g(gs);
    const double k_contact = 1e5, s_c = 0.5e-3;
    const Gripper* gp = &g;
    g.set_extra_reaction([gp, k_contact, s_c](int finger) -> Eigen::Vector3d {
      if (finger != 0) return Eigen::Vector3d::Zero();
      return -k_contact * std::max(0.0, gp->travel(0) - s_c) * gp->closing_direction(0);
    });
    g.attach(sim, pad);
    sim.run(60000);  // 60 ms: finger 1 needs 6 mm - s0 at 0.1 m/s in the independent case
    if (drive == FingerDrive::kMirrored) {
      EXPECT_NEAR(g.travel(0), s_c + 2.0 * gs.force_limit / k_contact, 1e-10);
      EXPECT_EQ(g.travel(0), g.travel(1));
      EXPECT_NEAR(g.finger_force(0), 2.0 * gs.force_limit, 1e-6);
      EXPECT_NEAR(g.grip_force(), gs.force_limit, 1e-6);
    } else {
      EXPECT_NEAR(g.finger_force(0), gs.force_limit, 1e-6);
      EXPECT_NEAR(g.travel(0), s_c + gs.force_limit / k_contact, 1e-10);
      EXPECT_NEAR(g.gap(), 0.0, 1e-15);
      EXPECT_FALSE(g.holding()) << "the mean (F_set / 2) never reaches the set point";
    }
  }
}

}  // namespace
}  // namespace stalklab::effectors
