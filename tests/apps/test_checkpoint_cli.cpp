// `stalklab bend --checkpoint-every-s S` (and `stalklab pick`) killed with SIGKILL after its first checkpoint and
// continued with `--resume RUN_DIR` ends as the uninterrupted run: the same state_hash in summary.json, its curve
// (curve.csv, series.csv) and breaks.csv byte for byte. The killed run ran on 2 threads, the uninterrupted one and
// the resumed one on 1.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "tests/apps/test_files.h"
#include "tests/apps/test_process.h"

namespace stalklab {
namespace {
namespace fs = std::filesystem;
using test::run;
using test::spawn;

// A short coarse stalk that fails under the probe; the whole stroke, a few seconds on one core.
const std::vector<std::string> kBendArgs = {
    "--particle-radius-mm", "0.3", "--length-mm", "12", "--span-mm", "9", "--stroke-mm", "1.2",
    "--speed-mm-per-s", "1000", "--bond-radius-mm", "0.27", "--sigma-max", "4e6", "--tau-max", "1e6",
    "--full-stroke"};

std::vector<std::string> with(std::vector<std::string> args, const std::vector<std::string>& more) {
  args.insert(args.end(), more.begin(), more.end());
  return args;
}

nlohmann::json summary_of(const fs::path& dir) { return nlohmann::json::parse(test::read_text(dir / "summary.json")); }

// The run continued in `resumed` ended as the uninterrupted one in `plain`: the same state_hash and steps, its curve
// file (`curve`: curve.csv, series.csv) and breaks.csv byte for byte, continued from a step inside the stroke, and its
// checkpoint gone.
void expect_resumed_as_uninterrupted(const fs::path& plain, const fs::path& resumed, const std::string& curve) {
  const nlohmann::json a = summary_of(plain), b = summary_of(resumed);
  EXPECT_EQ(b["state_hash"], a["state_hash"]);
  EXPECT_EQ(b["steps"], a["steps"]);
  EXPECT_TRUE(a["resumed_from_step"].is_null());
  ASSERT_TRUE(b["resumed_from_step"].is_number_integer());
  EXPECT_GT(b["resumed_from_step"].get<long long>(), 0);
  EXPECT_LT(b["resumed_from_step"].get<long long>(), b["steps"].get<long long>());
  EXPECT_EQ(test::read_text(resumed / curve), test::read_text(plain / curve));
  EXPECT_EQ(test::read_text(resumed / "breaks.csv"), test::read_text(plain / "breaks.csv"));
  EXPECT_FALSE(fs::exists(resumed / "checkpoint")) << "a finished run's checkpoint goes";
}

TEST(CheckpointCli, BendKilledAfterItsFirstCheckpointAndResumedEndsAsTheUninterruptedRun) {
  const fs::path root = test::fresh_dir("checkpoint_cli");
  const fs::path plain = root / "plain", killed = root / "killed";
  ASSERT_EQ(run(with({"bend", "--out", plain.string(), "--threads", "1"}, kBendArgs), root / "plain.log"), 0)
      << test::read_text(root / "plain.log");

  const pid_t pid = spawn(with({"bend", "--out", killed.string(), "--threads", "2", "--checkpoint-every-s", "0.1"},
                               kBendArgs),
                          root / "killed.log");
  const fs::path checkpoint = killed / "checkpoint" / "checkpoint.bin";
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!fs::exists(checkpoint) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run ended before it could be killed:\n" << test::read_text(root / "killed.log");
  ASSERT_TRUE(fs::exists(checkpoint)) << test::read_text(root / "killed.log");
  ASSERT_FALSE(fs::exists(killed / "summary.json"));
  ASSERT_TRUE(fs::exists(killed / "options.json"));

  // Another stalk on resume is refused, naming the option; the checkpoint stays.
  EXPECT_EQ(run({"bend", "--resume", killed.string(), "--particle-radius-mm", "0.35"}, root / "refused.log"), 2);
  const std::string refused = test::read_text(root / "refused.log");
  EXPECT_NE(refused.find("--particle-radius-mm"), std::string::npos) << refused;
  ASSERT_TRUE(fs::exists(checkpoint));

  ASSERT_EQ(run({"bend", "--resume", killed.string(), "--threads", "1"}, root / "resumed.log"), 0)
      << test::read_text(root / "resumed.log");
  expect_resumed_as_uninterrupted(plain, killed, "curve.csv");
  EXPECT_EQ(summary_of(killed)["F_max_N"], summary_of(plain)["F_max_N"]);

  // A finished run has nothing to resume.
  EXPECT_EQ(run({"bend", "--resume", killed.string()}, root / "again.log"), 0);
  EXPECT_NE(test::read_text(root / "again.log").find("nothing to resume"), std::string::npos);
  fs::remove_all(root);
}

// SIGTERM (a Slurm task at its time limit) and SIGINT (Ctrl-C) stop a run that writes no periodic checkpoints with
// a checkpoint after the step it was in: the exit code is 128 + the signal's number, the message says how to
// continue, and --resume ends as the uninterrupted run, the stroke steps after the signal included.
TEST(CheckpointCli, SigtermOrSigintStopsTheRunWithALastCheckpointThatResumesToTheUninterruptedRun) {
  const fs::path root = test::fresh_dir("checkpoint_cli_signal");
  const fs::path plain = root / "plain";
  ASSERT_EQ(run(with({"bend", "--out", plain.string(), "--threads", "1"}, kBendArgs), root / "plain.log"), 0)
      << test::read_text(root / "plain.log");
  for (const int sig : {SIGTERM, SIGINT}) {
    const std::string name = sig == SIGTERM ? "SIGTERM" : "SIGINT";
    const fs::path dir = root / name, log = root / (name + ".log");
    const pid_t pid = spawn(with({"bend", "--out", dir.string(), "--threads", "1"}, kBendArgs), log);
    // a tenth into the stroke (its progress line), nine tenths before its end
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (test::read_text(log).find("  10%  travel") == std::string::npos && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    ::kill(pid, sig);
    const int code = test::wait_for(pid);
    const std::string text = test::read_text(log);
    if (code == 0) {
      ADD_FAILURE() << name << ": the run ended before the signal came (it takes a few seconds):\n" << text;
      continue;
    }
    EXPECT_EQ(code, 128 + sig) << text;
    EXPECT_NE(text.find("stopped by " + name + " after stroke step"), std::string::npos) << text;
    EXPECT_NE(text.find("stalklab bend --resume " + dir.string()), std::string::npos) << text;
    ASSERT_TRUE(fs::exists(dir / "checkpoint" / "checkpoint.bin")) << text;
    ASSERT_FALSE(fs::exists(dir / "summary.json"));

    ASSERT_EQ(run({"bend", "--resume", dir.string(), "--threads", "1"}, root / (name + "_resumed.log")), 0)
        << test::read_text(root / (name + "_resumed.log"));
    SCOPED_TRACE(name);
    expect_resumed_as_uninterrupted(plain, dir, "curve.csv");
  }
  fs::remove_all(root);
}

// The stalk parameter file edited between the kill and the resume: the run's options are the same, its stalk is
// not, and the resume is refused naming the setting that changed.
TEST(CheckpointCli, ResumeAfterTheStalkFileChangedIsRefusedNamingTheSetting) {
  const fs::path root = test::fresh_dir("checkpoint_cli_stalk");
  const fs::path stalk = root / "stalk.toml", dir = root / "run";
  std::string text = test::read_text(fs::path(STALKLAB_SOURCE_DIR) / "calibration" / "stalk.toml");
  const std::string key = "shear_stiffness_N_per_m3 = ";  // not among kBendArgs' overrides
  const std::size_t at = text.find(key);
  ASSERT_NE(at, std::string::npos);
  std::ofstream(stalk) << text;
  const pid_t pid = spawn(with({"bend", "--out", dir.string(), "--threads", "1", "--checkpoint-every-s", "0.05",
                                "--stalk", stalk.string()},
                               kBendArgs),
                          root / "run.log");
  const fs::path checkpoint = dir / "checkpoint" / "checkpoint.bin";
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!fs::exists(checkpoint) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << test::read_text(root / "run.log");
  text.replace(at + key.size(), text.find('\n', at) - at - key.size(), "1.0e11");
  std::ofstream(stalk) << text;
  EXPECT_EQ(run({"bend", "--resume", dir.string()}, root / "resumed.log"), 2);
  const std::string log = test::read_text(root / "resumed.log");
  EXPECT_NE(log.find("stalk.bond.shear_stiffness"), std::string::npos) << log;
  EXPECT_NE(log.find(checkpoint.string()), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(dir / "summary.json"));
  fs::remove_all(root);
}

// A pick design with the gripper on the fruit (Bullet contact, holding from 1.6 ms) and a blade that cuts a coarse
// stalk onto an anvil from 2.5 ms (severed near 6 ms).
constexpr const char* kPickDesign = R"(
[design]
name = "ckpt_pick"
[stalk]
length_mm = 16
seed = 3
[scenario]
max_time_ms = 9
observe_after_severance_ms = 1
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

TEST(CheckpointCli, PickKilledAfterItsFirstCheckpointAndResumedEndsAsTheUninterruptedRun) {
  const fs::path root = test::fresh_dir("checkpoint_cli_pick");
  const fs::path design = root / "design.toml", plain = root / "plain", killed = root / "killed";
  std::ofstream(design) << kPickDesign;
  // A coarse quick stalk (364 particles; at 0.5 mm the fruit's weight alone breaks it): about a second a run.
  const std::vector<std::string> args = {"pick", design.string(), "--quick", "--particle-radius-mm", "0.4"};
  ASSERT_EQ(run(with(args, {"--out", plain.string(), "--threads", "1"}), root / "plain.log"), 0)
      << test::read_text(root / "plain.log");

  const pid_t pid =
      spawn(with(args, {"--out", killed.string(), "--threads", "2", "--checkpoint-every-s", "0.1"}), root / "killed.log");
  const fs::path checkpoint = killed / "checkpoint" / "checkpoint.bin";
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!fs::exists(checkpoint) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run ended before it could be killed:\n" << test::read_text(root / "killed.log");
  ASSERT_TRUE(fs::exists(checkpoint)) << test::read_text(root / "killed.log");
  ASSERT_FALSE(fs::exists(killed / "summary.json"));
  ASSERT_TRUE(fs::exists(killed / "options.json"));

  // Another grip force on resume is refused, naming the option; the checkpoint stays.
  EXPECT_EQ(run({"pick", "--resume", killed.string(), "--grip-force-n", "4"}, root / "refused.log"), 2);
  const std::string refused = test::read_text(root / "refused.log");
  EXPECT_NE(refused.find("--grip-force-n"), std::string::npos) << refused;
  ASSERT_TRUE(fs::exists(checkpoint));

  ASSERT_EQ(run({"pick", "--resume", killed.string(), "--threads", "1"}, root / "resumed.log"), 0)
      << test::read_text(root / "resumed.log");
  expect_resumed_as_uninterrupted(plain, killed, "series.csv");
  EXPECT_EQ(summary_of(killed)["grip_force_mean_N"], summary_of(plain)["grip_force_mean_N"]);
  EXPECT_EQ(run({"pick", "--resume", killed.string()}, root / "again.log"), 0);
  EXPECT_NE(test::read_text(root / "again.log").find("nothing to resume"), std::string::npos);

  // `stalklab pick --help` lists the options as bend's.
  ASSERT_EQ(run({"pick", "--help"}, root / "help.log"), 0);
  const std::string help = test::read_text(root / "help.log");
  EXPECT_NE(help.find("--checkpoint-every-s"), std::string::npos) << help;
  EXPECT_NE(help.find("--resume"), std::string::npos) << help;
  fs::remove_all(root);
}

}  // namespace
}  // namespace stalklab
