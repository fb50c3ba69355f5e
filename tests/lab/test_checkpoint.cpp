// Checkpoint and restart of the lab protocols (lab/checkpoint.h): a bend, shear or pick run interrupted at a
// checkpoint mid-stroke and continued from it ends as the uninterrupted run does (state hash, curve, peaks, breaks,
// the whole summary but wall time), on 1 and 2 threads; a checkpoint of other settings, of another protocol or
// damaged is refused with a message naming what is wrong.
#include <gtest/gtest.h>
#include <omp.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "lab/bend_test.h"
#include "lab/checkpoint.h"
#include "lab/design_file.h"
#include "lab/picking.h"
#include "lab/shear_test.h"

namespace stalklab::lab {
namespace {

std::filesystem::path fresh_dir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / ("stalklab_ckpt_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  return d;
}

// A short stalk with weak bonds that fails under the probe (as BendTest.StopAfterFailureKeepsTheFullStrokePeak):
// bonds break before the checkpoint and after it, and the run stops once the stalk has failed.
BendSpec failing_bend() {
  BendSpec s;
  s.stalk.length = 12e-3;
  s.stalk.particle_radius = 0.3e-3;
  s.stalk.bond.radius = 0.27e-3;
  s.stalk.bond.tensile_strength = 4e6;
  s.stalk.bond.shear_strength = 1e6;
  s.rig.span = 9e-3;
  s.stroke = 0.6e-3;
  s.ramp = 0.05e-3;
  s.probe_speed = 1.0;
  s.curve_points = 100;
  s.stop_after_failure = 0.1e-3;
  return s;
}

// The OpenMP thread count for a scope.
struct Threads {
  explicit Threads(int n) : saved(omp_get_max_threads()) { omp_set_num_threads(n); }
  ~Threads() { omp_set_num_threads(saved); }
  int saved;
};

// A short coarse stalk with weak bonds that the blade severs (as ShearTest.WeakStalkIsSeveredAndStrongStalkIsOnlyDented).
ShearSpec cutting_shear() {
  ShearSpec s;
  s.stalk.length = 6e-3;
  s.stalk.particle_radius = 0.3e-3;
  s.stalk.bond.tensile_strength = 2e6;
  s.stalk.bond.shear_strength = 2e6;
  s.blade_speed = 1.0;
  s.curve_points = 120;
  return s;
}

// The summary without what may differ between an uninterrupted and a resumed run.
nlohmann::json comparable(nlohmann::json j) {
  for (const char* key : {"wall_s", "resumed_from_step", "threads"}) j.erase(key);
  return j;
}

template <class Result, class Spec>
void expect_same_run(const Result& full, const Result& resumed, const Spec& spec, const std::string& label) {
  EXPECT_EQ(resumed.state_hash, full.state_hash) << label;
  EXPECT_EQ(resumed.steps, full.steps) << label;
  EXPECT_EQ(resumed.f_max, full.f_max) << label;
  EXPECT_EQ(resumed.f_max_raw, full.f_max_raw) << label;
  ASSERT_EQ(resumed.curve.size(), full.curve.size()) << label;
  for (std::size_t k = 0; k < full.curve.size(); ++k) {
    EXPECT_EQ(resumed.curve[k].force, full.curve[k].force) << label << " point " << k;
    EXPECT_EQ(resumed.curve[k].force_mean, full.curve[k].force_mean) << label << " point " << k;
    EXPECT_EQ(resumed.curve[k].work, full.curve[k].work) << label << " point " << k;
    EXPECT_EQ(resumed.curve[k].kinetic, full.curve[k].kinetic) << label << " point " << k;
    EXPECT_EQ(resumed.curve[k].broken, full.curve[k].broken) << label << " point " << k;
  }
  ASSERT_EQ(resumed.breaks.size(), full.breaks.size()) << label;
  for (std::size_t b = 0; b < full.breaks.size(); ++b) {
    EXPECT_EQ(resumed.breaks[b].time, full.breaks[b].time) << label << " break " << b;
    EXPECT_EQ(resumed.breaks[b].bond, full.breaks[b].bond) << label << " break " << b;
  }
  EXPECT_EQ(comparable(resumed.summary(spec)), comparable(full.summary(spec))) << label;
}

// The stroke step just after the `n`-th break of a run (its log and time step).
template <class Result>
std::int64_t step_after_break(const Result& r, std::size_t n) {
  return static_cast<std::int64_t>(std::ceil(r.breaks.at(n).time / r.dt)) + 5;
}

TEST(Checkpoint, BendRunResumedMidStrokeEndsAsTheUninterruptedRun) {
  const Threads scope(1);
  const BendSpec spec = failing_bend();
  const BendResult full = run_bend(spec);
  ASSERT_GT(full.broken_bonds, 10) << "the stalk must fail for the break log to matter";
  ASSERT_TRUE(full.stopped_at_failure);
  // A checkpoint after the first breaks and well before the end: the break log, the peak and the failure tracker
  // cross it.
  const std::int64_t at = step_after_break(full, full.breaks.size() / 4);
  ASSERT_LT(at, full.steps - 100);
  std::printf("bend: %d particles, %lld steps, %d breaks; checkpoint at step %lld\n", full.particles,
              static_cast<long long>(full.steps), full.broken_bonds, static_cast<long long>(at));
  for (const int threads : {1, 2}) {
    omp_set_num_threads(threads);
    const auto dir = fresh_dir("bend");
    RunCheckpoints write;
    write.policy.dir = dir;
    write.policy.every_steps = at;
    write.policy.after_write = [](std::int64_t) { return true; };  // stop there, as a kill would
    EXPECT_THROW(run_bend(spec, {}, {}, write), RunInterrupted);
    ASSERT_TRUE(std::filesystem::exists(dir / kCheckpointFile));
    RunCheckpoints resume;
    resume.resume = dir;
    const BendResult resumed = run_bend(spec, {}, {}, resume);
    EXPECT_EQ(resumed.resumed_from_step, at);
    EXPECT_EQ(resumed.summary(spec)["resumed_from_step"].get<std::int64_t>(), at);
    EXPECT_TRUE(full.summary(spec)["resumed_from_step"].is_null());
    expect_same_run(full, resumed, spec, std::to_string(threads) + " threads");
    std::filesystem::remove_all(dir);
  }
}

// The analytic-wall rig: the probe wall moves by integration, so its position and speed travel in the checkpoint.
TEST(Checkpoint, BendOnTheWallRigResumesWithTheProbeWhereItWas) {
  const Threads scope(1);
  BendSpec spec = failing_bend();
  spec.geometry = RigGeometry::kWalls;
  spec.stroke = 0.3e-3;
  spec.stop_after_failure = -1.0;
  const BendResult full = run_bend(spec);
  const auto dir = fresh_dir("walls");
  RunCheckpoints write;
  write.policy.dir = dir;
  write.policy.every_steps = full.steps / 2;
  write.policy.after_write = [](std::int64_t) { return true; };
  EXPECT_THROW(run_bend(spec, {}, {}, write), RunInterrupted);
  RunCheckpoints resume;
  resume.resume = dir;
  expect_same_run(full, run_bend(spec, {}, {}, resume), spec, "wall rig");
  std::filesystem::remove_all(dir);
}

TEST(Checkpoint, ShearRunResumedMidStrokeEndsAsTheUninterruptedRun) {
  const Threads scope(1);
  const ShearSpec spec = cutting_shear();
  const ShearResult full = run_shear(spec);
  ASSERT_TRUE(full.severed);
  ASSERT_GT(full.broken_bonds, 10);
  const std::int64_t at = step_after_break(full, full.breaks.size() / 3);
  ASSERT_LT(at, full.steps - 100);
  std::printf("shear: %d particles, %lld steps, %d breaks; checkpoint at step %lld\n", full.particles,
              static_cast<long long>(full.steps), full.broken_bonds, static_cast<long long>(at));
  for (const int threads : {1, 2}) {
    omp_set_num_threads(threads);
    const auto dir = fresh_dir("shear");
    RunCheckpoints write;
    write.policy.dir = dir;
    write.policy.every_steps = at;
    write.policy.after_write = [](std::int64_t) { return true; };
    EXPECT_THROW(run_shear(spec, {}, write), RunInterrupted);
    RunCheckpoints resume;
    resume.resume = dir;
    const ShearResult resumed = run_shear(spec, {}, resume);
    EXPECT_EQ(resumed.resumed_from_step, at);
    EXPECT_EQ(resumed.energy, full.energy);
    EXPECT_EQ(resumed.travel_at_severance, full.travel_at_severance);
    expect_same_run(full, resumed, spec, std::to_string(threads) + " threads");
    std::filesystem::remove_all(dir);
  }
}

// A tapered, oval stalk with Weibull bond-strength scatter (per-bond strengths in the model, the shear rig placed
// against the shaped stalk): resumed as it ran; another scatter seed builds another model and is refused by name.
TEST(Checkpoint, ShapedStalkWithStrengthScatterResumesAndAnotherSeedIsRefused) {
  const Threads scope(1);
  ShearSpec spec = cutting_shear();
  spec.stalk.taper = 0.1;
  spec.stalk.ovality = 0.1;
  spec.stalk.strength_weibull_modulus = 3.0;
  spec.rig.blade.width = 12e-3;
  const ShearResult full = run_shear(spec);
  ASSERT_GT(full.broken_bonds, 10);
  const auto dir = fresh_dir("shaped");
  RunCheckpoints write;
  write.policy.dir = dir;
  write.policy.every_steps = step_after_break(full, full.breaks.size() / 3);
  write.policy.after_write = [](std::int64_t) { return true; };
  EXPECT_THROW(run_shear(spec, {}, write), RunInterrupted);
  RunCheckpoints resume;
  resume.resume = dir;
  ShearSpec other = spec;
  other.stalk.strength_weibull_seed = 2;
  try {
    run_shear(other, {}, resume);
    ADD_FAILURE() << "a resume with another scatter seed should be refused";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("stalk.strength_weibull_seed"), std::string::npos) << e.what();
  }
  expect_same_run(full, run_shear(spec, {}, resume), spec, "shaped stalk");
  std::filesystem::remove_all(dir);
}

// Checkpoints written every few steps by a run that goes on: the run is unchanged by writing them.
TEST(Checkpoint, WritingCheckpointsDoesNotChangeTheRun) {
  const Threads scope(1);
  BendSpec spec = failing_bend();
  spec.stroke = 0.2e-3;
  spec.stop_after_failure = -1.0;
  const BendResult plain = run_bend(spec);
  const auto dir = fresh_dir("often");
  RunCheckpoints write;
  write.policy.dir = dir;
  write.policy.every_steps = plain.steps / 7;
  int written = 0;
  write.policy.after_write = [&](std::int64_t) { return ++written < 0; };
  const BendResult with = run_bend(spec, {}, {}, write);
  EXPECT_GE(written, 6);
  expect_same_run(plain, with, spec, "checkpointed");
  std::filesystem::remove_all(dir);
}

// The message of the CheckpointError a resume throws ("" when none).
template <class Run>
std::string resume_error(const Run& run) {
  try {
    run();
  } catch (const CheckpointError& e) {
    return e.what();
  }
  return "";
}

TEST(Checkpoint, ResumeWithOtherSettingsOrAnotherProtocolOrADamagedFileIsRefused) {
  const Threads scope(1);
  BendSpec spec = failing_bend();
  spec.stroke = 0.2e-3;
  const auto dir = fresh_dir("refuse");
  RunCheckpoints write;
  write.policy.dir = dir;
  write.policy.every_steps = 200;
  write.policy.after_write = [](std::int64_t) { return true; };
  EXPECT_THROW(run_bend(spec, {}, {}, write), RunInterrupted);
  RunCheckpoints resume;
  resume.resume = dir;

  BendSpec other = spec;
  other.stalk.particle_radius = 0.32e-3;
  std::string e = resume_error([&] { run_bend(other, {}, {}, resume); });
  EXPECT_NE(e.find("stalk.particle_radius"), std::string::npos) << e;
  EXPECT_NE(e.find((dir / kCheckpointFile).string()), std::string::npos) << e;
  other = spec;
  other.stalk.bond.tensile_strength *= 1.1;
  other.probe_speed = 0.4;
  e = resume_error([&] { run_bend(other, {}, {}, resume); });
  EXPECT_NE(e.find("stalk.bond.tensile_strength"), std::string::npos) << e;
  EXPECT_NE(e.find("probe_speed"), std::string::npos) << e;
  e = resume_error([&] { run_shear(cutting_shear(), {}, resume); });
  EXPECT_NE(e.find("not of a shear run"), std::string::npos) << e;

  // Truncated: refused naming the file, not a crash.
  const auto file = dir / kCheckpointFile;
  std::filesystem::resize_file(file, std::filesystem::file_size(file) / 2);
  e = resume_error([&] { run_bend(spec, {}, {}, resume); });
  EXPECT_NE(e.find(file.string()), std::string::npos) << e;
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;
  std::filesystem::remove_all(dir);
  e = resume_error([&] { run_bend(spec, {}, {}, resume); });
  EXPECT_NE(e.find("no checkpoint"), std::string::npos) << e;
}

// ---- pick ----

// A short coarse stalk (16 mm, r 0.4 mm: 364 particles; at 0.5 mm the fruit's weight alone breaks it) hanging
// with its fruit; a blade comes down onto an anvil at x = 10 mm from 2.5 ms and cuts it. `on_fruit`: a mirrored gripper closes on the fruit itself (Bullet contact: the pads are kinematic meshes
// in the fruit's world, their manifolds warm-start each Bullet step); otherwise an independent gripper holds the
// stalk at x = 4 mm (its loop reads the pads' DEM reactions).
PickingSpec small_pick(bool on_fruit) {
  std::string s = R"(
[design]
name = "small"
[stalk]
length_mm = 16
particle_radius_mm = 0.4
seed = 3
[scenario]
max_time_ms = 9
observe_after_severance_ms = 1
[fruit]
mass_g = 100
semi_axes_mm = [30, 24, 24]
)";
  s += on_fruit ? R"(
[gripper]
centre_mm = [-30.4, 0, 0]
closing_axis = [0, 1, 0]
pad_mm = [20, 3, 20]
opening_mm = 48.4
close_speed_mm_per_s = 200
force_N = 5
material = "pla"
grips_fruit = true
drive = "mirrored"
)" : R"(
[gripper]
centre_mm = [4, 0, 0]
closing_axis = [0, 1, 0]
pad_mm = [5, 3, 8]
opening_mm = 4.08
close_speed_mm_per_s = 100
force_N = 4
material = "pla"
)";
  s += R"(
[[tools]]
name = "blade"
material = "steel"
[tools.mesh]
generator = "straight_blade"
width_mm = 10
height_mm = 8
thickness_mm = 0.5
wedge_angle_deg = 20
[tools.world_from_tool]
translation_mm = [10, 0, 2.04]
[tools.motion]
type = "linear"
direction = [0, 0, -1]
speed_mm_per_s = 800
acceleration_mm_per_s2 = inf
delay = 0.0025
distance_mm = 3.9

[[tools]]
name = "anvil"
material = "steel"
[tools.mesh]
generator = "anvil"
length_mm = 6
width_mm = 12
thickness_mm = 3
top_z_mm = -1.84
[tools.world_from_tool]
translation_mm = [10, 0, 0]
)";
  return parse_design_toml(s, "small.toml", ".").spec;
}

nlohmann::json comparable_pick(nlohmann::json j) {
  for (const char* key : {"wall_s", "resumed_from_step", "threads", "neighbor_rebuilds"}) j.erase(key);
  return j;
}

void expect_same_pick(const PickingResult& full, const PickingResult& resumed, const PickingSpec& spec,
                      const std::string& label) {
  EXPECT_EQ(hash_text(resumed.state_hash), hash_text(full.state_hash)) << label;
  EXPECT_EQ(resumed.steps, full.steps) << label;
  EXPECT_EQ(resumed.series_csv(), full.series_csv()) << label;
  ASSERT_EQ(resumed.breaks.size(), full.breaks.size()) << label;
  for (std::size_t b = 0; b < full.breaks.size(); ++b) {
    EXPECT_EQ(resumed.breaks[b].time, full.breaks[b].time) << label << " break " << b;
    EXPECT_EQ(resumed.breaks[b].bond, full.breaks[b].bond) << label << " break " << b;
  }
  EXPECT_EQ(comparable_pick(resumed.summary(spec)), comparable_pick(full.summary(spec))) << label;
}

// Interrupted (as a kill would) at step `at`, then continued from the checkpoint, on `threads` threads.
PickingResult pick_resumed_at(const PickingSpec& spec, std::int64_t at, int threads, const std::string& name) {
  omp_set_num_threads(threads);
  const auto dir = fresh_dir(name);
  RunCheckpoints write;
  write.policy.dir = dir;
  write.policy.every_steps = at;
  write.policy.after_write = [](std::int64_t) { return true; };
  EXPECT_THROW(run_picking(spec, {}, write), RunInterrupted);
  EXPECT_TRUE(std::filesystem::exists(dir / kCheckpointFile));
  RunCheckpoints resume;
  resume.resume = dir;
  PickingResult r = run_picking(spec, {}, resume);
  EXPECT_EQ(r.resumed_from_step, at);
  std::filesystem::remove_all(dir);
  return r;
}

// The gripper on the fruit: checkpoints while the fruit settles (before its body exists), once the pads hold it
// (Bullet's manifolds warm-start every step), and mid-cut (breaks on both sides of the checkpoint).
TEST(Checkpoint, PickWithTheGripperOnTheFruitResumedAnywhereEndsAsTheUninterruptedRun) {
  const Threads scope(1);
  const PickingSpec spec = small_pick(true);
  const PickingResult full = run_picking(spec);
  ASSERT_TRUE(full.severed);
  ASSERT_GE(full.grip_hold_time, 0.0);
  ASSERT_GT(full.broken_bonds, 10);
  const auto step_at = [&](double t) { return static_cast<std::int64_t>(std::ceil(t / full.dt)); };
  const std::int64_t settling = step_at(0.5 * spec.settle_time);
  const std::int64_t holding = step_at(full.grip_hold_time) + 50;
  const std::int64_t cutting = step_at(full.breaks.at(full.breaks.size() / 3).time) + 5;
  ASSERT_LT(holding, cutting);
  ASSERT_LT(cutting, full.steps - 100);
  std::printf("pick on the fruit: %d particles, %lld steps, %d breaks, grip holds from %.3f ms; checkpoints at steps "
              "%lld, %lld, %lld\n", full.particles, static_cast<long long>(full.steps), full.broken_bonds,
              full.grip_hold_time * 1e3, static_cast<long long>(settling), static_cast<long long>(holding),
              static_cast<long long>(cutting));
  EXPECT_TRUE(full.summary(spec)["resumed_from_step"].is_null());
  expect_same_pick(full, pick_resumed_at(spec, settling, 1, "pick_settle"), spec, "settling, 1 thread");
  expect_same_pick(full, pick_resumed_at(spec, holding, 1, "pick_hold"), spec, "holding, 1 thread");
  expect_same_pick(full, pick_resumed_at(spec, cutting, 2, "pick_cut"), spec, "cutting, 2 threads");
}

// The gripper on the stalk: its force loop reads the pads' reactions of the last force evaluation, which a
// restarted engine has not made yet (the gripper's checkpoint carries them).
TEST(Checkpoint, PickWithTheGripperOnTheStalkResumedMidCutEndsAsTheUninterruptedRun) {
  const Threads scope(1);
  const PickingSpec spec = small_pick(false);
  const PickingResult full = run_picking(spec);
  ASSERT_TRUE(full.severed);
  ASSERT_GE(full.grip_hold_time, 0.0);
  ASSERT_GT(full.broken_bonds, 10);
  const std::int64_t at = static_cast<std::int64_t>(std::ceil(full.breaks.at(full.breaks.size() / 3).time / full.dt));
  ASSERT_LT(at, full.steps - 100);
  for (const int threads : {1, 2})
    expect_same_pick(full, pick_resumed_at(spec, at, threads, "pick_stalk"), spec,
                     "stalk grip, " + std::to_string(threads) + " threads");
}

// Checkpoints written every few hundred steps by a pick run that goes on: the run is unchanged by writing them;
// a resume with another setting is refused naming it.
TEST(Checkpoint, PickCheckpointsDoNotChangeTheRunAndAnotherSettingIsRefused) {
  const Threads scope(1);
  PickingSpec spec = small_pick(true);
  spec.max_time = 4e-3;
  const PickingResult plain = run_picking(spec);
  const auto dir = fresh_dir("pick_often");
  RunCheckpoints write;
  write.policy.dir = dir;
  write.policy.every_steps = plain.steps / 9;
  int written = 0;
  write.policy.after_write = [&](std::int64_t) { return ++written < 0; };
  expect_same_pick(plain, run_picking(spec, {}, write), spec, "checkpointed");
  EXPECT_GE(written, 8);
  RunCheckpoints resume;
  resume.resume = dir;
  PickingSpec other = spec;
  other.gripper->force_limit = 4.0;
  other.tools[0].kinematics.set_time_scale(1.5);
  std::string e = resume_error([&] { run_picking(other, {}, resume); });
  EXPECT_NE(e.find("gripper.force_limit"), std::string::npos) << e;
  EXPECT_NE(e.find("tools.0.motion_fingerprint"), std::string::npos) << e;
  EXPECT_NE(e.find((dir / kCheckpointFile).string()), std::string::npos) << e;
  e = resume_error([&] { run_bend(failing_bend(), {}, {}, resume); });
  EXPECT_NE(e.find("not of a three_point_bending run"), std::string::npos) << e;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace stalklab::lab
