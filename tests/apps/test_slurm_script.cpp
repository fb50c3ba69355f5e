// The Slurm engine's parts that need no cluster: the task states parsed from squeue and sacct output, and the job
// array script, run here by bash as Slurm would run one task (SLURM_ARRAY_TASK_ID set; #SBATCH lines are comments).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "apps/slurm.h"
#include "tests/apps/test_files.h"

namespace stalklab::app {
namespace {
namespace fs = std::filesystem;

using test::fresh_dir;
using test::read_text;

TEST(SlurmStates, SqueueAndSacctLinesGiveOneStatePerArrayTask) {
  // squeue -h -r -t all -o '%i|%T'
  const auto q = parse_task_states("12_3|CANCELLED\n12_0|COMPLETED\n 12_1|RUNNING \n7_1|RUNNING\n", "12");
  ASSERT_EQ(q.size(), 3u);
  EXPECT_EQ(q.at(0), "COMPLETED");
  EXPECT_EQ(q.at(1), "RUNNING");
  EXPECT_EQ(q.at(3), "CANCELLED");
  // sacct -n -P -X -j 12 --format=JobID,State: steps are not tasks, "CANCELLED by 0" is CANCELLED, a pending
  // range (with a %N throttle) is each of its tasks; job 120 is another job
  const auto a = parse_task_states("12_0|COMPLETED\n12_0.batch|COMPLETED\n12_2|CANCELLED by 0\n"
                                   "12_[4-6,9%2]|PENDING\n120_1|FAILED\n12|PENDING\n", "12");
  ASSERT_EQ(a.size(), 6u);
  EXPECT_EQ(a.at(0), "COMPLETED");
  EXPECT_EQ(a.at(2), "CANCELLED");
  for (int t : {4, 5, 6, 9}) EXPECT_EQ(a.at(t), "PENDING") << t;
  EXPECT_TRUE(parse_task_states("slurm_load_jobs error: Invalid job id specified\n", "12").empty());
}

TEST(SlurmStates, ActiveStatesAreThoseATaskCanStillRunFrom) {
  for (const char* s : {"PENDING", "RUNNING", "COMPLETING", "SUSPENDED", "REQUEUED", "CONFIGURING"})
    EXPECT_TRUE(slurm_state_active(s)) << s;
  for (const char* s : {"COMPLETED", "CANCELLED", "FAILED", "TIMEOUT", "OUT_OF_MEMORY", "NODE_FAIL", "PREEMPTED"})
    EXPECT_FALSE(slurm_state_active(s)) << s;
}

// A run like the sweep's: /bin/sh writes the done file (and fails where the script says so).
PoolJob sh_job(const fs::path& root, const std::string& name, const std::string& body) {
  PoolJob j;
  j.label = name;
  j.folder = root / "points" / name;
  j.done_file = j.folder / "summary.json";
  j.args = {"-c", body + " && echo '{}' > '" + j.done_file.string() + "'"};
  return j;
}

// Runs task `index` of the script as Slurm would; returns bash's exit status.
int run_task(const fs::path& script, int index) {
  const std::string cmd = "SLURM_ARRAY_TASK_ID=" + std::to_string(index) + " bash '" + script.string() +
                          "' > '" + script.string() + "." + std::to_string(index) + ".out' 2>&1";
  const int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

TEST(SlurmScript, ArrayScriptCarriesThePassThroughOptionsAndATaskRunsItsLine) {
  const fs::path root = fresh_dir("slurm_script");
  SlurmOptions o;
  o.partition = "short";
  o.time = "10:00";
  o.mem = "2G";
  o.account = "lab";
  o.sbatch_args = {"--qos=low", "--constraint=avx2"};
  const std::vector<PoolJob> jobs = {sh_job(root, "a", "echo \"it's $HOME\" > /dev/null"), sh_job(root, "b", "echo b"),
                                     sh_job(root, "c", "exit 3")};
  std::string lines;
  for (const PoolJob& j : jobs) lines += slurm_task_line(j, "/bin/sh") + "\n";
  std::ofstream(root / "tasks.txt") << lines;
  const std::string text = slurm_array_script(o, 3, root / "tasks.txt", root, root);
  for (const char* want : {"#SBATCH --array=0-2\n", "#SBATCH --partition=short\n", "#SBATCH --time=10:00\n",
                           "#SBATCH --mem=2G\n", "#SBATCH --account=lab\n", "#SBATCH --qos=low\n",
                           "#SBATCH --constraint=avx2\n", "#SBATCH --cpus-per-task=1\n"})
    EXPECT_NE(text.find(want), std::string::npos) << want << " missing from:\n" << text;
  EXPECT_NE(text.find("#SBATCH --output=" + (root / "task_%A_%a.out").string()), std::string::npos);
  std::ofstream(root / "sbatch.sh") << text;

  // task 0: the first line, a quote in an argument survives; its output goes to the run's log.txt
  fs::create_directories(jobs[0].folder);
  EXPECT_EQ(run_task(root / "sbatch.sh", 0), 0);
  EXPECT_TRUE(fs::exists(jobs[0].done_file));
  EXPECT_FALSE(fs::exists(jobs[1].done_file));
  EXPECT_TRUE(fs::exists(jobs[0].folder / "log.txt"));
  // task 2 fails with its run's status and leaves no done file
  EXPECT_EQ(run_task(root / "sbatch.sh", 2), 3);
  EXPECT_FALSE(fs::exists(jobs[2].done_file));
}

TEST(SlurmScript, ChunksOfShortRunsSkipFinishedRunsAndCarryOnAfterAFailure) {
  const fs::path root = fresh_dir("slurm_chunks");
  SlurmOptions o;
  o.runs_per_task = 2;
  const fs::path count = root / "count.txt";
  std::vector<PoolJob> jobs;
  for (const char* n : {"a", "b", "c"}) jobs.push_back(sh_job(root, n, "echo " + std::string(n) + " >> '" + count.string() + "'"));
  jobs[0].args[1] = "exit 1";  // the first run of the chunk fails
  std::string lines;
  for (const PoolJob& j : jobs) lines += slurm_task_line(j, "/bin/sh") + "\n";
  std::ofstream(root / "tasks.txt") << lines;
  std::ofstream(root / "sbatch.sh") << slurm_array_script(o, 2, root / "tasks.txt", root, root);
  EXPECT_EQ(run_task(root / "sbatch.sh", 0), 1);  // the chunk failed, but its second run ran
  EXPECT_TRUE(fs::exists(jobs[1].done_file));
  EXPECT_EQ(run_task(root / "sbatch.sh", 1), 0);  // the last chunk holds one run
  EXPECT_EQ(read_text(count), "b\nc\n");
  EXPECT_EQ(run_task(root / "sbatch.sh", 1), 0);  // run again: finished before, not repeated
  EXPECT_EQ(read_text(count), "b\nc\n");
  EXPECT_NE(read_text(root / "sbatch.sh.1.out").find("finished before"), std::string::npos);
}

// A run whose folder holds a checkpoint when its task starts runs its resume command, its log appended to; the
// same line without the checkpoint runs the command itself.
TEST(SlurmScript, ATaskContinuesARunWhoseFolderHoldsACheckpoint) {
  const fs::path root = fresh_dir("slurm_resume");
  std::vector<PoolJob> jobs = {sh_job(root, "a", "echo fresh"), sh_job(root, "b", "echo fresh")};
  for (PoolJob& j : jobs) {
    j.checkpoint_file = j.folder / "checkpoint" / "checkpoint.bin";
    j.resume_args = {"-c", "echo \"resumed it's\" && echo '{}' > '" + j.done_file.string() + "'"};
  }
  std::string lines;
  for (const PoolJob& j : jobs) lines += slurm_task_line(j, "/bin/sh") + "\n";
  std::ofstream(root / "tasks.txt") << lines;
  std::ofstream(root / "sbatch.sh") << slurm_array_script(SlurmOptions{}, 2, root / "tasks.txt", root, root);
  fs::create_directories(jobs[1].folder / "checkpoint");
  std::ofstream(jobs[1].checkpoint_file) << "state";
  std::ofstream(jobs[1].folder / "log.txt") << "killed run\n";
  EXPECT_EQ(run_task(root / "sbatch.sh", 0), 0);
  EXPECT_EQ(run_task(root / "sbatch.sh", 1), 0);
  EXPECT_TRUE(fs::exists(jobs[0].done_file));
  EXPECT_TRUE(fs::exists(jobs[1].done_file));
  EXPECT_EQ(read_text(jobs[0].folder / "log.txt"), "fresh\n");
  const std::string log = read_text(jobs[1].folder / "log.txt");
  EXPECT_EQ(log.rfind("killed run\n--- continued from " + jobs[1].checkpoint_file.string(), 0), 0u) << log;
  EXPECT_NE(log.find("resumed it's\n"), std::string::npos) << log;
  EXPECT_NE(read_text(root / "sbatch.sh.1.out").find("continuing from"), std::string::npos);
}

TEST(SlurmScript, DryRunListsOnlyTheUnfinishedRuns) {
  const fs::path root = fresh_dir("slurm_dry");
  std::vector<PoolJob> jobs = {sh_job(root, "a", "true"), sh_job(root, "b", "true")};
  fs::create_directories(jobs[0].folder);
  std::ofstream(jobs[0].done_file) << "{}";
  PoolOptions p;
  p.executable = "/bin/sh";
  const std::string text = slurm_dry_run(jobs, p, SlurmOptions{}, root / "slurm");
  EXPECT_NE(text.find("#SBATCH --array=0-0\n"), std::string::npos) << text;
  EXPECT_NE(text.find("1 runs of 2"), std::string::npos) << text;
  EXPECT_EQ(text.find(jobs[0].folder.string()), std::string::npos) << text;
  EXPECT_NE(text.find(jobs[1].folder.string()), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(root / "slurm" / "job.json"));  // nothing submitted
  EXPECT_EQ(shell_quote("it's"), "'it'\\''s'");
}

}  // namespace
}  // namespace stalklab::app
