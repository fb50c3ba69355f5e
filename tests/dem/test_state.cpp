// The State is the whole state: a Simulation started from a copy of another's state() (a checkpoint) steps on
// bit-identically, contact histories included; the state hash covers them.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstring>
#include <memory>
#include <stdexcept>

#include "dem/simulation.h"
#include "geometry/mesh_generators.h"
#include "tests/dem/test_support.h"

namespace stalklab::dem {
namespace {

// A bonded FCC block (7 x 7 x 5 cells, 980 particles of r = 0.2 mm, nearest neighbours overlapping by 0.5 %, so
// that the bonded pairs' Hertz contact is loaded) on a plane wall that slides under it, and a layer of 98 loose,
// unbonded grains on top that a mesh box presses down and drags the other way: the bond contact springs, the
// unbonded pairs' springs (grain–block and grain–grain), the wall's and the mesh body's histories all load.
// 1078 particles and about 5000 bonds, so the particle, bond and pair loops run on several threads.
struct Scene {
  std::shared_ptr<const Model> model;
  Wall floor;
  MeshBody press;
  SimulationSettings settings;
};

Scene make_scene() {
  constexpr double r = 0.2e-3;
  const double a = 2.0 * std::sqrt(2.0) * r * 0.995;  // FCC cell: neighbours 0.995 * 2r apart
  ModelBuilder b;
  const auto block = b.add_material(test::stalk_material());
  Material grain_material = test::stalk_material();
  grain_material.name = "grain";
  const auto grain = b.add_material(grain_material);
  const auto steel = b.add_material(test::steel_material());
  const InteractionProperties rough{0.5, 0.5, 0.0, RollingModel::kEdemStandard};
  for (auto [p, q] : {std::pair{block, block}, {block, grain}, {grain, grain}, {block, steel}, {grain, steel}})
    b.set_interaction(p, q, rough);
  const Vec3 basis[4] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  for (int i = 0; i < 7; ++i)
    for (int j = 0; j < 7; ++j)
      for (int k = 0; k < 5; ++k)
        for (const Vec3& q : basis) b.add_particle({(i + q.x) * a, (j + q.y) * a, (k + q.z) * a}, r, block);
  const double top = 4.5 * a, grain_z = top + 2.0 * r * 0.999;  // the grains sit 0.4 um into the top layer
  for (int i = 0; i < 7; ++i)
    for (int j = 0; j < 7; ++j) {
      b.add_particle({(i + 0.5) * a, j * a, grain_z}, r, grain);
      b.add_particle({i * a, (j + 0.5) * a, grain_z}, r, grain);
    }
  BondParams bp;
  bp.contact_radius_scale = 1.001;  // the overlapping nearest neighbours only
  b.bond_material(block, bp);

  Scene s;
  s.model = b.build();
  s.floor.name = "floor";
  s.floor.point = {0, 0, -r + 2e-6};  // 2 um into the bottom layer
  s.floor.axis = {0, 0, 1};
  s.floor.material = steel;
  s.floor.velocity = {0.5, 0.2, 0.05};  // [m/s] sliding, and pressing up a little
  const double box_bottom = grain_z + r - 0.5e-6;  // 0.5 um into the grains
  s.press.name = "press";
  s.press.bvh = std::make_shared<const geometry::TriangleBvh>(std::make_shared<const geometry::TriangleMesh>(
      geometry::make_box({-1e-3, -1e-3, 0.0}, {5e-3, 5e-3, 1e-3})));
  s.press.material = steel;
  s.press.motion = [box_bottom](double t) {
    MeshMotion m;
    m.velocity = Eigen::Vector3d(-0.5, 0.0, -0.3);  // [m/s] dragging and pressing down
    m.world_from_mesh = geometry::RigidTransform::from_translation(
        Eigen::Vector3d(m.velocity.x() * t, 0.0, box_bottom + m.velocity.z() * t));
    return m;
  };
  s.press.max_speed = 1.0;  // [m/s] so that an automatic step does not depend on when the body is added
  s.settings.time_step.max_relative_speed = 1.0;
  s.settings.skin = 0.02 * r;  // a thin skin: the lists are rebuilt every few steps, and at different steps in
                               // the restarted run
  return s;
}

int nonzero(const std::vector<Vec3>& v) {
  int c = 0;
  for (const Vec3& x : v) c += x.x != 0.0 || x.y != 0.0 || x.z != 0.0;
  return c;
}

bool same_bits(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(Vec3)) == 0;
}

struct RestartResult {
  std::uint64_t uninterrupted = 0, restarted = 0;
  bool same_positions = false, same_velocities = false;
  std::int64_t rebuilds_after = 0;  // list builds of the uninterrupted run after the checkpoint
  int bond_springs = 0, pair_springs = 0, wall_springs = 0, mesh_contacts = 0;  // non-zero at the checkpoint
  std::uint64_t without_histories = 0;  // restarted with the checkpoint's contact histories zeroed
  std::uint64_t reevaluated = 0;        // restarted with forces_evaluated cleared (forces evaluated anew)
};

RestartResult run_restart(int steps_before, int steps_after, bool also_without_histories) {
  const Scene scene = make_scene();
  Simulation a(scene.model, scene.settings);
  a.add_wall(scene.floor);
  a.add_mesh_body(scene.press);
  a.run(steps_before);
  const State checkpoint = a.state();
  RestartResult out;
  out.bond_springs = nonzero(checkpoint.bond_contact_history);
  out.pair_springs = nonzero(checkpoint.pair_history);
  out.wall_springs = nonzero(checkpoint.wall_history.at(0));
  for (const MeshContactHistory& h : checkpoint.mesh_history.at(0)) out.mesh_contacts += norm2(h.normal) > 0.0;
  EXPECT_TRUE(checkpoint.forces_evaluated);

  SimulationSettings restart_settings = scene.settings;
  restart_settings.dt = a.dt();
  auto restart = [&](State from) {
    auto b = std::make_unique<Simulation>(scene.model, restart_settings, std::move(from));
    b->add_wall(a.wall(0));  // the wall where it is now
    b->add_mesh_body(scene.press);
    return b;
  };
  std::unique_ptr<Simulation> b = restart(checkpoint);
  EXPECT_EQ(b->state().wall_history.size(), 1u);
  EXPECT_EQ(b->state().mesh_history.size(), 1u);
  const std::int64_t rebuilds_before = a.neighbor_rebuilds();
  a.run(steps_after);
  b->run(steps_after);
  EXPECT_EQ(a.dt(), b->dt());
  out.rebuilds_after = a.neighbor_rebuilds() - rebuilds_before;
  out.uninterrupted = a.state_hash();
  out.restarted = b->state_hash();
  out.same_positions = same_bits(a.state().position, b->state().position);
  out.same_velocities = same_bits(a.state().velocity, b->state().velocity);
  if (also_without_histories) {
    State forgetful = checkpoint;
    for (auto& h : forgetful.bond_contact_history) h = Vec3{};
    for (auto& h : forgetful.pair_history) h = Vec3{};
    for (auto& h : forgetful.wall_history[0]) h = Vec3{};
    for (auto& h : forgetful.mesh_history[0]) h = MeshContactHistory{};
    std::unique_ptr<Simulation> c = restart(forgetful);
    c->run(steps_after);
    out.without_histories = c->state_hash();
    State stale = checkpoint;
    stale.forces_evaluated = false;
    std::unique_ptr<Simulation> d = restart(stale);
    d->run(steps_after);
    out.reevaluated = d->state_hash();
  }
  return out;
}

// Run 300 steps, copy the state, start a second Simulation from the copy with the same wall (as it is now) and
// mesh body, and run both 300 more: the same state hash and the same positions and velocities, bit for bit, on 1
// and on 2 threads. Every kind of contact history is loaded at the checkpoint, the lists are rebuilt on the way
// (at other steps in the restarted run). A restart that forgets the histories ends elsewhere, and so does one
// that evaluates the forces anew at the checkpoint (State::forces_evaluated cleared).
TEST(State, CheckpointRestartContinuesBitIdentically) {
  const int saved = omp_get_max_threads();
  std::uint64_t hash_one_thread = 0;
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    const RestartResult r = run_restart(300, 300, threads == 1);
    EXPECT_GT(r.bond_springs, 100) << threads << " threads";
    EXPECT_GT(r.pair_springs, 20) << threads << " threads";
    EXPECT_GT(r.wall_springs, 20) << threads << " threads";
    EXPECT_GT(r.mesh_contacts, 20) << threads << " threads";
    EXPECT_GT(r.rebuilds_after, 2) << threads << " threads";
    EXPECT_EQ(r.uninterrupted, r.restarted) << threads << " threads";
    EXPECT_TRUE(r.same_positions) << threads << " threads";
    EXPECT_TRUE(r.same_velocities) << threads << " threads";
    if (threads == 1) {
      hash_one_thread = r.uninterrupted;
      EXPECT_NE(r.without_histories, r.uninterrupted) << "the contact histories should matter in this scene";
      EXPECT_NE(r.reevaluated, r.uninterrupted) << "a zero-length evaluation at the checkpoint should matter";
      std::printf("checkpoint: %d bond springs, %d pair springs, %d wall springs, %d mesh contacts; %lld list "
                  "builds after it\n", r.bond_springs, r.pair_springs, r.wall_springs, r.mesh_contacts,
                  static_cast<long long>(r.rebuilds_after));
    } else {
      EXPECT_EQ(r.uninterrupted, hash_one_thread) << "the thread count changed the run";
    }
  }
  omp_set_num_threads(saved);
}

// The hash covers the contact histories: changing one pair spring, one wall or mesh history entry, or one bond
// contact spring changes it; a spring of zero (a listed pair that does not touch) does not enter it.
TEST(State, HashCoversTheContactHistories) {
  Scene scene = make_scene();
  scene.settings.skin = 0.2e-3;  // [m] a wide skin: the list holds pairs that do not touch
  Simulation sim(scene.model, scene.settings);
  sim.add_wall(scene.floor);
  sim.add_mesh_body(scene.press);
  sim.run(50);
  const std::uint64_t h0 = sim.state_hash();
  State& s = sim.state();
  auto changes_hash = [&](Vec3& v) {
    const Vec3 kept = v;
    v.x += 1e-12;
    const bool changed = sim.state_hash() != h0;
    v = kept;
    return changed;
  };
  ASSERT_FALSE(s.pair_history.empty());
  EXPECT_TRUE(changes_hash(s.bond_contact_history[0]));
  EXPECT_TRUE(changes_hash(s.pair_history[0]));
  EXPECT_TRUE(changes_hash(s.wall_history[0][0]));
  EXPECT_TRUE(changes_hash(s.mesh_history[0][0].spring));
  EXPECT_EQ(sim.state_hash(), h0);
  // Only the touching pairs enter, by key: renumbering the list's zero springs' keys leaves the hash alone.
  int zero = -1;
  for (std::size_t k = 0; k < s.pair_history.size() && zero < 0; ++k)
    if (norm2(s.pair_history[k]) == 0.0) zero = static_cast<int>(k);
  ASSERT_GE(zero, 0);
  std::swap(s.pair_i[zero], s.pair_j[zero]);
  EXPECT_EQ(sim.state_hash(), h0);
  std::swap(s.pair_i[zero], s.pair_j[zero]);
}

// Walls and mesh bodies added to a Simulation find their histories in the State: zero and sized to the particles
// for a new one, the carried one from a checkpoint; a checkpoint restarted without its walls and bodies is refused
// with the counts, as is a State whose histories do not fit the model.
TEST(State, WallAndMeshHistoriesAreSizedAndCheckedAgainstTheCheckpoint) {
  const Scene scene = make_scene();
  const int n = scene.model->n_particles();
  Simulation fresh(scene.model, scene.settings);
  EXPECT_TRUE(fresh.state().wall_history.empty());
  fresh.add_wall(scene.floor);
  fresh.add_mesh_body(scene.press);
  ASSERT_EQ(fresh.state().wall_history.size(), 1u);
  ASSERT_EQ(fresh.state().mesh_history.size(), 1u);
  EXPECT_EQ(static_cast<int>(fresh.state().wall_history[0].size()), n);
  EXPECT_EQ(static_cast<int>(fresh.state().mesh_history[0].size()), n * kMaxMeshContactsPerParticle);
  fresh.run(20);

  Simulation no_bodies(scene.model, scene.settings, fresh.state());
  try {
    no_bodies.initialize();
    ADD_FAILURE() << "a checkpoint with a wall and a mesh body was restarted without them";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("1 walls and 1 mesh bodies"), std::string::npos) << e.what();
  }
  State bad = fresh.state();
  bad.wall_history[0].pop_back();
  try {
    Simulation refused(scene.model, scene.settings, bad);
    ADD_FAILURE() << "a wall history of the wrong size was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("wall_history[0]"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace stalklab::dem
