// Runs many `stalklab` invocations as separate processes, N at a time (calibration designs, validation, sweeps).
//
// Each job is a command line of this executable and a folder. A job is done when its `done_file` exists (the
// child writes it atomically as its last output, e.g. a protocol's summary.json), so a pool that is
// interrupted (Ctrl-C, a killed machine) and started again skips the finished jobs and reruns only the others.
// A job that writes checkpoints (`checkpoint_file`, apps/run_engine.h) and finds one there when it starts runs
// `resume_args` instead of `args`: it continues where the killed run stopped. A child's stdout and stderr go to
// FOLDER/log.txt (appended to when it continues); a child that fails (non-zero exit, a signal, no done file) is
// reported with its exit status and the end of its log, and does not stop the other jobs. Children die with the
// pool (PR_SET_PDEATHSIG): a pool killed with SIGKILL leaves no run behind that a rerun would meet in its folder.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace stalklab::app {

struct PoolJob {
  std::string label;                  // for progress lines
  std::vector<std::string> args;      // arguments after the executable name
  std::filesystem::path folder;       // created; holds log.txt
  std::filesystem::path done_file;    // exists once the job has finished
  // A run that writes checkpoints: when this file exists as the job starts (and done_file does not), the job runs
  // `resume_args` (e.g. `bend --resume FOLDER --threads 1`) instead of `args`. Empty: the job always starts afresh.
  std::filesystem::path checkpoint_file;
  std::vector<std::string> resume_args;
};

// Whether `job` starts now as a continuation: it has a checkpoint file and it exists.
bool continues_from_checkpoint(const PoolJob& job);

// Whether `job` has finished: its done_file exists. A run writes that file last and removes its checkpoint after it,
// so one killed in between leaves both; the finished run's checkpoint folder is removed here (both engines ask this
// before reusing a run), and no stale state stays beside a result.
bool job_finished(const PoolJob& job);

struct PoolOutcome {
  bool ok = false;
  bool cached = false;                // done before this pool started
  bool resumed = false;               // started from its checkpoint (local engine; Slurm tasks decide themselves)
  int exit_status = 0;                // exit code, or 128 + signal
  double wall_s = 0.0;
  std::string error;                  // when !ok: what happened and the log's last lines
};

struct PoolOptions {
  int jobs = 2;                       // processes at a time (>= 1)
  std::filesystem::path executable;   // empty: this program (/proc/self/exe)
  bool quiet = false;                 // no progress lines (they go to stderr)
  // Called in the parent as each job ends (index into the job list).
  std::function<void(std::size_t, const PoolOutcome&)> on_done;
  // Called in the parent about every kPollInterval while jobs run (apps/commands.h RunPoll); when it throws, the
  // running children are sent SIGTERM and reaped, and the exception leaves run_pool. The Slurm engine calls it
  // while it waits (the submitted job then runs on, as when the command is stopped). Empty: never called.
  std::function<void()> poll;
};

inline constexpr double kPollInterval = 0.2;  // [s]

// Sleeps `seconds`, calling `poll` (when set) about every kPollInterval meanwhile.
void sleep_polling(double seconds, const std::function<void()>& poll);

// The running executable: /proc/self/exe (the same program even if its file has been rebuilt meanwhile).
std::filesystem::path self_executable();

// Runs the jobs that are not done yet; returns one outcome per job (in job order).
std::vector<PoolOutcome> run_pool(const std::vector<PoolJob>& jobs, const PoolOptions& options = {});

// The last `lines` lines of a child's log, each indented as "    | ...", a progress bar's rewrites (\r) reduced to
// their last state: the end of an error message.
std::string log_tail(const std::filesystem::path& log, int lines);

// A stable 16-hex-digit key of a job's arguments (FNV-1a), for folder names that make reruns find their results.
std::string job_key(const std::vector<std::string>& args);

}  // namespace stalklab::app
