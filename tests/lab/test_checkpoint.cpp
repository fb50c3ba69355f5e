// Checkpoint and restart of the lab protocols (lab/checkpoint.h): a bend or shear run interrupted at a checkpoint
// mid-stroke and continued from it ends as the uninterrupted run does (state hash, curve, peaks, breaks, the whole
// summary but wall time), on 1 and 2 threads; a checkpoint of other settings, of another protocol or damaged is
// refused with a message naming what is wrong.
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

}  // namespace
}  // namespace stalklab::lab
