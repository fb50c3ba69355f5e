// The Slurm engine against a real one-node Slurm on this machine (scripts/slurm-local.sh, Debian's slurmctld, slurmd,
// slurm-client and munge), each result against the local engine's:
//   - the smoke sweep as a job array with one task cancelled, the rerun that resubmits only that run, `stalklab
//     jobs status`;
//   - `stalklab compare` of two designs on a coarse stalk;
//   - a bend whose task is cancelled after its first checkpoint: the rerun's task continues it (resumed_from_step
//     > 0) and it ends with the uninterrupted run's state_hash;
//   - `stalklab calibrate shear --verify-only` on a coarse stalk: two stages (verification, rate check), two arrays.
// About a minute; one test, so that ctest never runs two clusters at once. Fails (does not skip) where Slurm is not
// installed.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <functional>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "tests/apps/test_files.h"

namespace {
namespace fs = std::filesystem;
using stalklab::test::read_text;

const fs::path kSource = STALKLAB_SOURCE_DIR;
const std::string kExe = STALKLAB_EXE;

struct Result {
  int status = -1;
  std::string output;
};

Result sh(const std::string& cmd) {
  Result r;
  std::FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) r.output.append(buf, n);
  const int st = ::pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

// results.csv without the columns that differ between two runs of the same sweep by design: wall_s, and the
// folder's parent (the --out folder); the rows otherwise (inputs, seeds, metrics, status, version) must agree.
std::string comparable(const fs::path& csv) {
  std::istringstream in(read_text(csv));
  std::string out;
  for (std::string line; std::getline(in, line);) {
    const auto folder = line.find_last_of(',');
    const auto wall = line.find_last_of(',', folder - 1);
    out += line.substr(0, wall) + "," + fs::path(line.substr(folder + 1)).filename().string() + "\n";
  }
  return out;
}

// A results.csv with a wall_s column (compare's) without that column.
std::string without_wall(const fs::path& csv) {
  std::istringstream in(read_text(csv));
  std::string out;
  int wall = -1;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells(1);
    for (char c : line) {
      if (c == ',') cells.emplace_back();
      else cells.back() += c;
    }
    if (wall < 0)
      for (std::size_t k = 0; k < cells.size(); ++k)
        if (cells[k] == "wall_s") wall = static_cast<int>(k);
    for (std::size_t k = 0; k < cells.size(); ++k)
      if (static_cast<int>(k) != wall) out += cells[k] + ",";
    out += "\n";
  }
  return out;
}

// A text without its lines that contain `what` (a report's wall time).
std::string without_lines(const std::string& text, const std::string& what) {
  std::istringstream in(text);
  std::string out;
  for (std::string line; std::getline(in, line);)
    if (line.find(what) == std::string::npos) out += line + "\n";
  return out;
}

// A JSON file without the keys (at any depth) that differ between two runs of the same thing by design.
nlohmann::json without_keys(const fs::path& file, const std::vector<std::string>& keys) {
  nlohmann::json j = nlohmann::json::parse(read_text(file));
  std::function<void(nlohmann::json&)> strip = [&](nlohmann::json& v) {
    if (v.is_object()) {
      for (const std::string& k : keys) v.erase(k);
      for (auto& [_, e] : v.items()) strip(e);
    } else if (v.is_array()) {
      for (auto& e : v) strip(e);
    }
  };
  strip(j);
  return j;
}

// The run folders under `dir`, sorted.
std::vector<fs::path> folders(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_directory()) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

int count(const std::string& text, const std::string& what) {
  int n = 0;
  for (auto p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

// Brings the cluster down however the test ends.
struct Cluster {
  ~Cluster() { sh("bash '" + (kSource / "scripts/slurm-local.sh").string() + "' down"); }
};

TEST(SlurmCluster, SweepCompareCalibrateAndACancelledTaskContinuedFromItsCheckpointMatchTheLocalEngine) {
  const auto t0 = std::chrono::steady_clock::now();
  for (const char* b : {"sbatch", "squeue", "scancel", "slurmctld", "slurmd", "munged"}) {
    ASSERT_EQ(sh(std::string("PATH=$PATH:/usr/sbin command -v ") + b).status, 0)
        << "Slurm is not installed here (" << b << " missing): scripts/setup.sh installs slurmctld, slurmd, "
           "slurm-client and munge from Debian's packages; see its output for why that failed";
  }
  const fs::path dir = stalklab::test::fresh_dir("slurm_cluster");
  const std::string slurm_dir = (dir / "cluster").string();
  ::setenv("STALKLAB_SLURM_DIR", slurm_dir.c_str(), 1);
  ::setenv("SLURM_CONF", (dir / "cluster" / "slurm.conf").c_str(), 1);
  Cluster guard;
  const Result up = sh("bash '" + (kSource / "scripts/slurm-local.sh").string() + "' up");
  ASSERT_EQ(up.status, 0) << up.output << read_text(dir / "cluster" / "slurmctld.log") << read_text(dir / "cluster" / "slurmd.log");

  const std::string sweep = kExe + " sweep '" + (kSource / "examples/sweeps/smoke.toml").string() + "'";
  const fs::path out = dir / "slurm_out";
  // First pass: submit, and cancel the last task (pending behind the first runs, or killed if already running).
  Result first;
  std::thread run([&] { first = sh(sweep + " --engine slurm --poll-s 0.5 --out '" + out.string() + "'"); });
  for (int i = 0; i < 600 && !fs::exists(out / "slurm" / "job.json"); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const Result cancel = sh(kExe + " jobs cancel '" + out.string() + "' --task 3");
  run.join();
  ASSERT_EQ(cancel.status, 0) << cancel.output;
  EXPECT_EQ(first.status, 4) << first.output;  // one run failed
  const std::string csv1 = read_text(out / "results.csv");
  EXPECT_EQ(count(csv1, ",ok,"), 3) << csv1;
  EXPECT_EQ(count(csv1, ",failed,\"Slurm task "), 1) << csv1;
  const Result status = sh(kExe + " jobs status '" + out.string() + "'");
  EXPECT_EQ(status.status, 0) << status.output;
  EXPECT_NE(status.output.find("runs of this job finished: 3 of 4"), std::string::npos) << status.output;

  // Rerun: only the cancelled run goes to Slurm; then the results are the local engine's.
  const Result second = sh(sweep + " --engine slurm --poll-s 0.5 --out '" + out.string() + "'");
  EXPECT_EQ(second.status, 0) << second.output;
  EXPECT_NE(second.output.find("1 tasks for 1 runs"), std::string::npos) << second.output;
  EXPECT_NE(second.output.find("3 reused from before"), std::string::npos) << second.output;
  const fs::path local = dir / "local_out";
  const Result here = sh(sweep + " --engine local -j 2 --out '" + local.string() + "'");
  EXPECT_EQ(here.status, 0) << here.output;
  EXPECT_EQ(comparable(out / "results.csv"), comparable(local / "results.csv"));
  EXPECT_EQ(count(read_text(out / "results.csv"), ",ok,"), 4);
  EXPECT_EQ(read_text(out / "summary.md"), read_text(local / "summary.md"));

  const double sweep_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // compare through Slurm: the same results.csv (but wall_s), summaries (but wall_s) and report (but its wall time)
  const auto designs = stalklab::test::coarse_designs(dir, {"straight_push", "blunt_push"});
  const std::string compare = kExe + " compare '" + designs[0].string() + "' '" + designs[1].string() + "' --frames 0";
  const fs::path cmp_slurm = dir / "compare_slurm", cmp_local = dir / "compare_local";
  const Result cs = sh(compare + " --engine slurm --poll-s 0.5 --out '" + cmp_slurm.string() + "'");
  EXPECT_EQ(cs.status, 0) << cs.output;
  EXPECT_NE(cs.output.find("2 tasks for 2 runs"), std::string::npos) << cs.output;
  const Result cl = sh(compare + " -j 2 --out '" + cmp_local.string() + "'");
  EXPECT_EQ(cl.status, 0) << cl.output;
  EXPECT_EQ(without_wall(cmp_slurm / "results.csv"), without_wall(cmp_local / "results.csv"));
  for (const char* severed : {",straight_push,yes,", ",blunt_push,yes,"})  // both cut the stalk
    EXPECT_EQ(count(read_text(cmp_slurm / "results.csv"), severed), 1) << read_text(cmp_slurm / "results.csv");
  EXPECT_EQ(without_lines(read_text(cmp_slurm / "report.md"), "wall time"),
            without_lines(read_text(cmp_local / "report.md"), "wall time"));
  const auto fs_slurm = folders(cmp_slurm / "designs"), fs_local = folders(cmp_local / "designs");
  ASSERT_EQ(fs_slurm.size(), 2u);
  ASSERT_EQ(fs_local.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i)
    EXPECT_EQ(without_keys(fs_slurm[i] / "summary.json", {"wall_s"}), without_keys(fs_local[i] / "summary.json", {"wall_s"}))
        << fs_slurm[i];
  const double compare_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() - sweep_s;

  // A bend whose task is cancelled after its first checkpoint, as a time limit would end it: the rerun's task
  // continues the run from the checkpoint, and it ends as the uninterrupted local run.
  const fs::path one = dir / "one_bend.toml";
  std::ofstream(one) << "name = \"one bend\"\nprotocol = \"bend\"\naccept_non_quasi_static = true\nmetrics = [\"F_max_N\", \"steps\", \"state_hash\"]\n"
                        "[fixed]\nparticle_radius_mm = 0.3\nlength_mm = 12\nspan_mm = 9\nstroke_mm = 1.2\n"
                        "speed_mm_per_s = 1000\nbond_radius_mm = 0.27\nsigma_max = 4e6\ntau_max = 1e6\n";
  const std::string bend = kExe + " sweep '" + one.string() + "'";
  const fs::path cut = dir / "cancelled";
  Result killed;
  std::thread first_bend(
      [&] { killed = sh(bend + " --engine slurm --poll-s 0.5 --checkpoint-every-s 0.2 --out '" + cut.string() + "'"); });
  fs::path checkpoint;
  for (int i = 0; i < 1200 && checkpoint.empty(); ++i) {
    std::error_code ec;
    for (auto it = fs::recursive_directory_iterator(cut / "points", ec); !ec && it != fs::recursive_directory_iterator(); ++it)
      if (it->path().filename() == "checkpoint.bin") checkpoint = it->path();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_FALSE(checkpoint.empty()) << "no checkpoint within 60 s";
  const Result cancel_bend = sh(kExe + " jobs cancel '" + cut.string() + "'");
  first_bend.join();
  EXPECT_EQ(cancel_bend.status, 0) << cancel_bend.output;
  EXPECT_EQ(killed.status, 4) << killed.output;  // the cancelled run is a failed row ...
  EXPECT_NE(read_text(cut / "results.csv").find("a rerun continues it from its checkpoint"), std::string::npos)
      << read_text(cut / "results.csv");
  const fs::path run_dir = checkpoint.parent_path().parent_path();
  EXPECT_FALSE(fs::exists(run_dir / "summary.json"));
  const Result again = sh(bend + " --engine slurm --poll-s 0.5 --checkpoint-every-s 0.2 --out '" + cut.string() + "'");
  EXPECT_EQ(again.status, 0) << again.output;  // ... that the rerun continues
  EXPECT_NE(again.output.find("1 tasks for 1 runs"), std::string::npos) << again.output;
  const fs::path bend_local = dir / "bend_local";
  const Result plain = sh(bend + " --checkpoint-every-s 0 --out '" + bend_local.string() + "'");
  EXPECT_EQ(plain.status, 0) << plain.output;
  const nlohmann::json resumed = nlohmann::json::parse(read_text(run_dir / "summary.json"));
  const nlohmann::json uninterrupted =
      nlohmann::json::parse(read_text(bend_local / "points" / run_dir.filename() / "summary.json"));
  ASSERT_TRUE(resumed["resumed_from_step"].is_number_integer()) << resumed.dump(1);
  EXPECT_GT(resumed["resumed_from_step"].get<long long>(), 0);
  EXPECT_TRUE(uninterrupted["resumed_from_step"].is_null());
  EXPECT_EQ(resumed["state_hash"], uninterrupted["state_hash"]);
  EXPECT_EQ(resumed["steps"], uninterrupted["steps"]);
  EXPECT_EQ(comparable(cut / "results.csv"), comparable(bend_local / "results.csv"));
  EXPECT_NE(read_text(run_dir / "log.txt").find("--- continued from"), std::string::npos) << read_text(run_dir / "log.txt");
  const double cancel_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() - sweep_s - compare_s;

  // calibrate through Slurm: the verification and the rate check, one array each; the same calibration.json (but
  // wall_s) and report (but its wall time) as the local engine's. Both exit 3: a coarse stalk is not verified.
  const std::string calibrate = kExe + " calibrate shear --verify-only --verify-seeds 2 --no-write --accept-non-quasi-static --stalk '" +
                                (dir / "coarse_stalk.toml").string() + "'";
  const fs::path cal_slurm = dir / "calibrate_slurm", cal_local = dir / "calibrate_local";
  const Result cal_s = sh(calibrate + " --engine slurm --poll-s 0.5 --out '" + cal_slurm.string() + "'");
  EXPECT_EQ(cal_s.status, 3) << cal_s.output;
  EXPECT_EQ(count(cal_s.output, "slurm: submitted job"), 2) << cal_s.output;
  const Result cal_l = sh(calibrate + " -j 2 --out '" + cal_local.string() + "'");
  EXPECT_EQ(cal_l.status, 3) << cal_l.output;
  EXPECT_EQ(without_keys(cal_slurm / "calibration.json", {"wall_s"}), without_keys(cal_local / "calibration.json", {"wall_s"}));
  EXPECT_EQ(without_lines(read_text(cal_slurm / "report.md"), "wall time"),
            without_lines(read_text(cal_local / "report.md"), "wall time"));

  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("slurm cluster test: %.1f s (smoke sweep %.1f s, compare %.1f s, cancelled bend %.1f s, calibrate "
              "%.1f s)\n", wall, sweep_s, compare_s, cancel_s, wall - sweep_s - compare_s - cancel_s);
}

}  // namespace
