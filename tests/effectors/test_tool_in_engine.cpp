// A tool described in TOML drives a mesh body in the engine: its motion reaches the contact (a plate moving up
// launches a resting sphere at twice its speed, elastic contact) and its time step check sees the tool speed.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "dem/simulation.h"
#include "effectors/tool.h"

namespace stalklab::effectors {
namespace {

// A 10 x 10 mm steel plate (top face at z = 0) moving up at `speed_mm_per_s`, described in TOML.
Tool lifter(int speed_mm_per_s) {
  const std::string toml = R"(
name = "lifter"
material = "steel"
[mesh]
generator = "box"
min_mm = [-5, -5, -1]
max_mm = [5, 5, 0]
[motion]
type = "linear"
direction = [0, 0, 1]
speed_mm_per_s = )" + std::to_string(speed_mm_per_s) + "\n";
  return build_tool(parse_tool_toml(toml, "lifter.toml", "."));
}

TEST(ToolInEngine, TomlToolMovesAndPushesAParticle) {
  const Tool tool = lifter(200);
  dem::ModelBuilder b;
  const auto grain = b.add_material({"stalk", 867.5, 3.25e8, 0.26});
  const auto steel = b.add_material({"steel", 7850.0, 2.06e11, 0.30});
  b.set_interaction(grain, steel, {1.0, 0.0, 0.0});  // elastic, frictionless
  const double r = 1e-3;
  b.add_particle({0, 0, r + 1e-6}, r, grain);
  auto model = b.build();
  dem::SimulationSettings set;
  set.time_step.hertz_steps_per_contact = 200;
  dem::Simulation sim(model, set);
  const dem::MeshBody body = to_mesh_body(tool, steel);
  EXPECT_NEAR(body.max_speed, 0.2, 1e-12);
  const int k = sim.add_mesh_body(body);
  sim.initialize();
  EXPECT_EQ(sim.time_step_report().limiting, "hertz");  // the tool's speed sets the Hertz term
  for (int step = 0; step < 400000; ++step) {
    sim.step();
    if (step > 10 && sim.mesh_contact_count(k) == 0 && sim.state().velocity[0].z > 0.2) break;
  }
  EXPECT_NEAR(sim.state().velocity[0].z / 0.4, 1.0, 0.005);
  EXPECT_NEAR(sim.mesh_motion(k).world_from_mesh.translation.z(), 0.2 * sim.state().time, 1e-9);
}

// The cutting-energy metric is the tool's work on the particles (Simulation::mesh_work, the per-step sum of
// contact force times tool velocity). Prescribed-force case: a plate moving up at v carries a particle loaded with
// a constant force -F0 z; once the impact has rung down the plate's power is F0 v, so its work over [t0, t1] is
// F0 v (t1 - t0).
TEST(ToolInEngine, ToolWorkIsForceTimesVelocityUnderAPrescribedLoad) {
  const Tool tool = lifter(50);
  dem::ModelBuilder b;
  const auto grain = b.add_material({"stalk", 867.5, 3.25e8, 0.26});
  const auto steel = b.add_material({"steel", 7850.0, 2.06e11, 0.30});
  b.set_interaction(grain, steel, {0.2, 0.0, 0.0});  // strongly damped impact, frictionless
  const double r = 1e-3, F0 = 0.5, v = 0.05;
  b.add_particle({0, 0, r}, r, grain);
  auto model = b.build();
  dem::SimulationSettings set;
  set.time_step.hertz_steps_per_contact = 100;
  dem::Simulation sim(model, set);
  sim.state().external_force[0] = {0.0, 0.0, -F0};
  const int k = sim.add_mesh_body(to_mesh_body(tool, steel));
  sim.initialize();
  const double settle = 20e-3, window = 20e-3;
  while (sim.state().time < settle) sim.step();
  const double t0 = sim.state().time, w0 = sim.mesh_work(k);
  while (sim.state().time < settle + window) sim.step();
  const double work = sim.mesh_work(k) - w0, expected = F0 * v * (sim.state().time - t0);
  EXPECT_NEAR(work / expected, 1.0, 1e-3) << "work " << work << " J, F0 v t " << expected << " J";
  EXPECT_NEAR(sim.mesh_force(k).z, -F0, 1e-3 * F0);  // the particle presses the plate down with F0
  EXPECT_NEAR(sim.state().velocity[0].z, v, 1e-3 * v);
}

}  // namespace
}  // namespace stalklab::effectors
