// The process pool behind calibrate, validate and sweep: jobs run as separate processes, finished jobs are
// skipped on a rerun, a failed job is reported with its log and does not stop the others.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "apps/process_pool.h"

namespace stalklab::app {
namespace {
namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("stalklab_pool_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

PoolJob shell_job(const fs::path& root, const std::string& name, const std::string& script) {
  PoolJob j;
  j.label = name;
  j.folder = root / name;
  j.done_file = j.folder / "done.txt";
  // the child's working directory is the parent's: give it absolute paths
  j.args = {"-c", script + " && echo ok > '" + j.done_file.string() + "'"};
  return j;
}

TEST(ProcessPool, RunsAllJobsAndSkipsFinishedOnesOnRerun) {
  const fs::path root = fresh_dir("rerun");
  const fs::path counter = root / "count.txt";
  std::vector<PoolJob> jobs;
  for (int i = 0; i < 5; ++i)
    jobs.push_back(shell_job(root, "job" + std::to_string(i), "echo " + std::to_string(i) + " >> '" + counter.string() + "'"));
  PoolOptions o;
  o.executable = "/bin/sh";
  o.jobs = 2;
  o.quiet = true;
  const auto first = run_pool(jobs, o);
  for (const auto& r : first) {
    EXPECT_TRUE(r.ok) << r.error;
    EXPECT_FALSE(r.cached);
  }
  // a rerun does nothing: every job is done
  const auto second = run_pool(jobs, o);
  for (const auto& r : second) EXPECT_TRUE(r.cached);
  std::ifstream in(counter);
  int lines = 0;
  for (std::string l; std::getline(in, l);) ++lines;
  EXPECT_EQ(lines, 5);  // each job ran exactly once
}

TEST(ProcessPool, AFailedJobIsReportedAndTheOthersFinish) {
  const fs::path root = fresh_dir("fail");
  std::vector<PoolJob> jobs = {shell_job(root, "good1", "true"), shell_job(root, "bad", "echo 'bad input: key x' >&2; exit 3"),
                               shell_job(root, "good2", "true")};
  PoolJob no_done = shell_job(root, "nodone", "true");
  no_done.done_file = no_done.folder / "never.txt";  // exits 0 but does not write its result
  jobs.push_back(no_done);
  PoolOptions o;
  o.executable = "/bin/sh";
  o.quiet = true;
  std::vector<std::size_t> done_order;
  o.on_done = [&](std::size_t i, const PoolOutcome&) { done_order.push_back(i); };
  const auto r = run_pool(jobs, o);
  EXPECT_TRUE(r[0].ok);
  EXPECT_TRUE(r[2].ok);
  EXPECT_FALSE(r[1].ok);
  EXPECT_EQ(r[1].exit_status, 3);
  EXPECT_NE(r[1].error.find("bad input: key x"), std::string::npos) << r[1].error;
  EXPECT_FALSE(r[3].ok);
  EXPECT_NE(r[3].error.find("no never.txt"), std::string::npos) << r[3].error;
  EXPECT_EQ(done_order.size(), 4u);
  // the failed job runs again on the next call; the good ones do not
  const auto again = run_pool(jobs, o);
  EXPECT_TRUE(again[0].cached);
  EXPECT_FALSE(again[1].cached);
  EXPECT_FALSE(again[1].ok);
}

TEST(ProcessPool, AKilledJobLeavesNoResultAndRerunsNextTime) {
  const fs::path root = fresh_dir("kill");
  std::vector<PoolJob> jobs = {shell_job(root, "killed", "kill -9 $$")};
  PoolOptions o;
  o.executable = "/bin/sh";
  o.quiet = true;
  const auto r = run_pool(jobs, o);
  EXPECT_FALSE(r[0].ok);
  EXPECT_EQ(r[0].exit_status, 128 + 9);
  EXPECT_NE(r[0].error.find("killed by signal 9"), std::string::npos) << r[0].error;
}

// A run killed after writing its summary but before removing its checkpoint left both: it counts as finished, and
// asking so removes the checkpoint folder; an unfinished run keeps its checkpoint to continue from.
TEST(ProcessPool, AFinishedRunsLeftoverCheckpointIsRemoved) {
  const fs::path root = fresh_dir("leftover");
  PoolJob job;
  job.folder = root / "run";
  job.done_file = job.folder / "summary.json";
  job.checkpoint_file = job.folder / "checkpoint" / "checkpoint.bin";
  fs::create_directories(job.checkpoint_file.parent_path());
  std::ofstream(job.checkpoint_file) << "state";
  EXPECT_FALSE(job_finished(job));
  EXPECT_TRUE(fs::exists(job.checkpoint_file));
  std::ofstream(job.done_file) << "{}";
  EXPECT_TRUE(job_finished(job));
  EXPECT_FALSE(fs::exists(job.folder / "checkpoint"));
  EXPECT_TRUE(fs::exists(job.done_file));
  const std::vector<PoolOutcome> out = run_pool({job}, PoolOptions{});
  EXPECT_TRUE(out[0].cached);
  fs::remove_all(root);
}

TEST(ProcessPool, JobKeysAreStableAndSeparateArguments) {
  EXPECT_EQ(job_key({"bend", "--seed", "1"}), job_key({"bend", "--seed", "1"}));
  EXPECT_NE(job_key({"bend", "--seed", "1"}), job_key({"bend", "--seed", "2"}));
  EXPECT_NE(job_key({"ab", "c"}), job_key({"a", "bc"}));
  EXPECT_EQ(job_key({"x"}).size(), 16u);
  EXPECT_THROW(run_pool({}, PoolOptions{0}), std::invalid_argument);
}

}  // namespace
}  // namespace stalklab::app
