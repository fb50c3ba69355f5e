// `stalklab sweep --engine slurm` against a real one-node Slurm on this machine (scripts/slurm-local.sh, Debian's
// slurmctld, slurmd, slurm-client and munge): the smoke sweep as a job array with one task cancelled, the rerun that
// resubmits only that run, `stalklab jobs status`, and results equal to the local engine's. About 30 s; one test,
// so that ctest never runs two clusters at once. Fails (does not skip) where Slurm is not installed.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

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

int count(const std::string& text, const std::string& what) {
  int n = 0;
  for (auto p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

// Brings the cluster down however the test ends.
struct Cluster {
  ~Cluster() { sh("bash '" + (kSource / "scripts/slurm-local.sh").string() + "' down"); }
};

TEST(SlurmCluster, SmokeSweepWithACancelledTaskResubmitsItAndMatchesTheLocalEngine) {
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

  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("slurm cluster test: %.1f s (first pass, rerun, local engine)\n", wall);
  EXPECT_LT(wall, 120.0);
}

}  // namespace
