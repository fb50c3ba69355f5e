// The binary form of a State (dem/state_io.h): a decoded State is the encoded one (a Simulation built from it has
// the same state hash and steps on bit-identically), and a truncated, damaged or foreign record is refused with a
// message naming its source, never read as garbage.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <unistd.h>

#include "common/atomic_file.h"
#include "dem/simulation.h"
#include "dem/stalk_builder.h"
#include "dem/state_io.h"
#include "geometry/mesh_generators.h"

namespace stalklab::dem {
namespace {

// A short coarse random-packed stalk on a floor wall that slides under it, pressed by a descending mesh box: bond, pair, wall and
// mesh histories all load within a few hundred steps.
struct Scene {
  StalkModel stalk;
  Wall floor;
  MeshBody press;
  SimulationSettings settings;
};

Scene make_scene() {
  StalkSpec spec;
  spec.length = 6e-3;
  spec.particle_radius = 0.35e-3;
  spec.packing = Packing::kRandomDense;  // unbonded neighbours too (an FCC stalk bonds every neighbour)
  Scene s;
  s.stalk = build_stalk(spec);
  double bottom = std::numeric_limits<double>::max(), top = -bottom;
  const Model& m = *s.stalk.model;
  for (int i = 0; i < m.n_particles(); ++i) {
    bottom = std::min(bottom, m.initial_position[i].z - m.radius[i]);
    top = std::max(top, m.initial_position[i].z + m.radius[i]);
  }
  s.floor.name = "floor";
  s.floor.point = {0, 0, bottom + 2e-6};
  s.floor.axis = {0, 0, 1};
  s.floor.material = s.stalk.tool_material;
  s.floor.velocity = {0.3, 0.0, 0.0};
  s.press.name = "press";
  s.press.bvh = std::make_shared<const geometry::TriangleBvh>(std::make_shared<const geometry::TriangleMesh>(
      geometry::make_box({-5e-3, -5e-3, 0.0}, {12e-3, 5e-3, 2e-3})));
  s.press.material = s.stalk.tool_material;
  const double z0 = top - 1e-6;
  s.press.motion = [z0](double t) {
    MeshMotion mm;
    mm.velocity = Eigen::Vector3d(-0.2, 0.0, -0.5);
    mm.world_from_mesh =
        geometry::RigidTransform::from_translation(Eigen::Vector3d(mm.velocity.x() * t, 0.0, z0 + mm.velocity.z() * t));
    return mm;
  };
  s.press.max_speed = 1.0;
  s.settings.gravity = {0, 0, -9.81};
  s.settings.time_step.max_relative_speed = 1.0;
  return s;
}

std::unique_ptr<Simulation> start(const Scene& scene, const SimulationSettings& settings, State from, const Wall& floor) {
  auto sim = std::make_unique<Simulation>(scene.stalk.model, settings, std::move(from));
  sim->add_wall(floor);
  sim->add_mesh_body(scene.press);
  return sim;
}

TEST(StateIo, RoundTripGivesTheSameStateAndTheSameRun) {
  const Scene scene = make_scene();
  auto a = start(scene, scene.settings, State::initial(*scene.stalk.model), scene.floor);
  a->run(400);
  int mesh_contacts = 0;
  for (const MeshContactHistory& h : a->state().mesh_history.at(0)) mesh_contacts += norm2(h.normal) > 0.0;
  ASSERT_GT(mesh_contacts, 0) << "the press should touch the stalk at the checkpoint";
  ASSERT_FALSE(a->state().pair_i.empty());

  const std::string bytes = encode_state(a->state());
  const State read = decode_state(bytes, "memory");
  EXPECT_EQ(encode_state(read), bytes);  // every field, bit for bit
  EXPECT_EQ(read.forces_evaluated, a->state().forces_evaluated);

  SimulationSettings settings = scene.settings;
  settings.dt = a->dt();
  auto b = start(scene, settings, read, a->wall(0));
  EXPECT_EQ(b->state_hash(), a->state_hash());
  a->run(300);
  b->run(300);
  EXPECT_EQ(b->state_hash(), a->state_hash());
}

// Through a file written atomically (common/atomic_file.h): no temporary file is left, and the bytes read back
// decode to the same State.
TEST(StateIo, FileRoundTripLeavesNoTemporaryFile) {
  const Scene scene = make_scene();
  auto a = start(scene, scene.settings, State::initial(*scene.stalk.model), scene.floor);
  a->run(50);
  const auto dir = std::filesystem::temp_directory_path() / ("stalklab_state_io_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const auto file = dir / "state.bin";
  files::write_file_atomic(file, encode_state(a->state()));
  int entries = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++entries;
  EXPECT_EQ(entries, 1);
  const State read = decode_state(files::read_file_bytes(file), file.string());
  EXPECT_EQ(encode_state(read), encode_state(a->state()));
  std::filesystem::remove_all(dir);
}

// The message of the StateFormatError that decoding `bytes` throws ("" when it throws none).
std::string decode_error(const std::string& bytes) {
  try {
    (void)decode_state(bytes, "run/state.bin");
  } catch (const StateFormatError& e) {
    return e.what();
  }
  return "";
}

TEST(StateIo, TruncatedDamagedAndForeignRecordsAreRefusedNamingTheFile) {
  const Scene scene = make_scene();
  auto a = start(scene, scene.settings, State::initial(*scene.stalk.model), scene.floor);
  a->run(20);
  const std::string bytes = encode_state(a->state());

  for (const std::size_t keep : {std::size_t{0}, std::size_t{5}, std::size_t{20}, bytes.size() / 2, bytes.size() - 1}) {
    const std::string e = decode_error(bytes.substr(0, keep));
    EXPECT_NE(e.find("run/state.bin: "), std::string::npos) << keep << ": " << e;
    EXPECT_NE(e.find("truncated"), std::string::npos) << keep << ": " << e;
  }
  std::string flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x10;
  EXPECT_NE(decode_error(flipped).find("checksum"), std::string::npos) << decode_error(flipped);
  EXPECT_NE(decode_error(bytes + "x").find("trailing"), std::string::npos);
  std::string foreign = bytes;
  foreign.replace(0, 8, "NOTSTATE");
  EXPECT_NE(decode_error(foreign).find("not a StalkLab state record"), std::string::npos) << decode_error(foreign);
  std::string newer = bytes;
  newer[8] = static_cast<char>(kStateFormatVersion + 1);  // the version's low byte (little-endian hosts)
  EXPECT_NE(decode_error(newer).find("version"), std::string::npos) << decode_error(newer);

  // A payload whose sizes disagree, framed with a valid checksum: the field is named.
  State bad = a->state();
  bad.velocity.pop_back();
  const std::string e = decode_error(encode_state(bad));
  EXPECT_NE(e.find("State::velocity"), std::string::npos) << e;
}

}  // namespace
}  // namespace stalklab::dem
