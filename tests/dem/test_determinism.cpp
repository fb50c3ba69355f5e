// A regression net for the physics (cf. Box2D's test/test_determinism.c): the state hash of a short bonded-stalk
// run with contact is the same on 1, 2 and 3 threads in every build, and in the portable build
// (no -march, -ffp-contract=off, the scalar bond law) it is pinned. Every build compiles this file twice: natively
// (the thread-count check) and against the portable copy of the engine (test_dem_determinism_portable, which also
// checks the pinned value). A change that moves the physics updates kPinnedPortableHash on purpose, in its own
// commit that says why.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <array>
#include <cinttypes>
#include <cstdint>
#include <cstdio>

#include "dem/simulation.h"
#include "dem/stalk_builder.h"

namespace stalklab::dem {
namespace {

// State hash of the portable build's run below (GCC 12.2, glibc 2.36, x86-64): the same on 1, 2 and 3 threads.
constexpr std::uint64_t kPinnedPortableHash = 0xa00026eb931dc0d0ull;

// A 9 mm FCC stalk of the paper's material (about 1600 particles and 8300 bonds, so the bond, pair and particle
// loops run on several threads) between a fixed floor and a plane that presses down on it at 2 m/s while sliding
// along it at 0.5 m/s: 400 steps of bonds, bonded-pair and wall contact with friction, and weak bonds that
// break on the way. Returns the state hash.
struct Outcome {
  std::uint64_t hash = 0;
  std::size_t breaks = 0;
  int touching_bonded_pairs = 0;  // bonded pairs whose Hertz contact spring is loaded at the end
};

Outcome run_pressed_stalk() {
  StalkSpec spec;
  spec.length = 9e-3;
  spec.bond.tensile_strength = 2e6;  // [Pa] weak: bonds under the plate break within the run
  spec.bond.shear_strength = 2e6;
  const StalkModel stalk = build_stalk(spec);
  SimulationSettings set;
  set.time_step.max_relative_speed = 2.0;
  set.local_damping = 0.1;
  Simulation sim(stalk.model, set);
  const Model& m = *stalk.model;
  double bottom = 0.0, top = 0.0;  // [m] the lowest and highest particle surfaces
  for (int i = 0; i < m.n_particles(); ++i) {
    bottom = std::min(bottom, m.initial_position[i].z - m.radius[i]);
    top = std::max(top, m.initial_position[i].z + m.radius[i]);
  }
  Wall floor;
  floor.name = "floor";
  floor.point = {0, 0, bottom};
  floor.axis = {0, 0, 1};
  floor.material = stalk.tool_material;
  sim.add_wall(floor);
  Wall press = floor;
  press.name = "press";
  press.point = {0, 0, top - 5e-6};  // [m] 5 um into the top of the stalk
  press.axis = {0, 0, -1};
  press.velocity = {0.5, 0.0, -2.0};      // [m/s]
  sim.add_wall(press);
  sim.run(400);
  Outcome out;
  out.hash = sim.state_hash();
  out.breaks = sim.breaks().size();
  for (const Vec3& h : sim.state().bond_contact_history) out.touching_bonded_pairs += norm2(h) > 0.0;
  return out;
}

// The run on 1, 2 and 3 threads (computed once for both tests).
const std::array<Outcome, 3>& outcomes() {
  static const std::array<Outcome, 3> runs = [] {
    const int saved = omp_get_max_threads();
    std::array<Outcome, 3> o;
    for (int t = 1; t <= 3; ++t) {
      omp_set_num_threads(t);
      o[t - 1] = run_pressed_stalk();
    }
    omp_set_num_threads(saved);
    return o;
  }();
  return runs;
}

TEST(Determinism, PressedStalkGivesTheSameStateHashOnOneTwoAndThreeThreads) {
  const auto& o = outcomes();
  EXPECT_GT(o[0].breaks, 0u) << "the run should break bonds";
  EXPECT_GT(o[0].touching_bonded_pairs, 50) << "the run should load the bonded pairs' contact";
  for (int t = 1; t < 3; ++t) {
    EXPECT_EQ(o[t].hash, o[0].hash) << t + 1 << " threads";
    EXPECT_EQ(o[t].breaks, o[0].breaks) << t + 1 << " threads";
  }
  std::printf("pressed stalk: state hash %016" PRIx64 ", %zu bonds broken, %d bonded pairs in contact\n", o[0].hash,
              o[0].breaks, o[0].touching_bonded_pairs);
}

#if defined(STALKLAB_PORTABLE)
// Compiled only into the portable test binary (test_dem_determinism_portable, built in every build) and into a
// -DSTALKLAB_PORTABLE=ON build: other builds round differently, so there the value would not hold.
TEST(Determinism, PortableBuildReproducesThePinnedStateHash) {
  const std::uint64_t hash = outcomes()[0].hash;
  EXPECT_EQ(hash, kPinnedPortableHash)
      << "the physics moved: this run's state hash is 0x" << std::hex << hash << ". If the change is meant to move "
      << "it, update kPinnedPortableHash in a commit of its own that says why.";
}
#endif

}  // namespace
}  // namespace stalklab::dem
