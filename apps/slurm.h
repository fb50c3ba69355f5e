// The Slurm engine of `stalklab sweep|compare|calibrate --engine slurm` (apps/run_engine.h), and
// `stalklab jobs status|cancel DIR`.
//
// The runs are the process pool's jobs (apps/process_pool.h), with the same command lines and folders; only the
// execution differs. The jobs that are not done yet (no done file) become one sbatch job array, one task per run
// or per chunk of `runs_per_task` short runs:
//
//   DIR/slurm/tasks.txt    one line per run, shell-quoted: its folder, its done file, its checkpoint file ('' when
//                          it writes none), the length of its resume command, the resume command, then its command
//                          line; task i runs lines i * runs_per_task + 1 ... (a run finished meanwhile is skipped,
//                          one whose checkpoint exists runs the resume command: it continues where it stopped)
//   DIR/slurm/sbatch.sh    the array script (`#SBATCH --array=0-N`, the pass-through options); a task writes its
//                          run's output to FOLDER/log.txt, as a local run does, and its own lines to
//                          DIR/slurm/task_<job>_<index>.out
//   DIR/slurm/stalklab     a copy of this program, made at submission: the tasks run it (the folder must be on a
//                          filesystem the nodes share), so a rebuild while the job is queued changes no run
//   DIR/slurm/job.json     the job id, the submission time and each task's runs, for `stalklab jobs`
//
// After submitting (`sbatch --parsable`), the engine polls `squeue` every `poll_s` (`sacct` for tasks squeue no
// longer lists, where accounting is on) and prints a line when the counts change. A task that ends leaves its
// runs finished (done file present) or failed (absent: cancelled, failed, timed out, out of memory, or a node
// lost; the task's state and the end of the run's log are the error). Cancelled and failed tasks leave no record
// of their own, so a rerun of the command finds them from the outputs and resubmits only those runs (after waiting
// for the earlier job if it is still queued or running, e.g. because the command that submitted it was stopped).
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "apps/process_pool.h"

namespace stalklab::app {

struct SlurmOptions {
  std::string partition, time, mem, account;  // sbatch's --partition, --time, --mem, --account ("" = not given)
  std::vector<std::string> sbatch_args;       // more sbatch options, each one `#SBATCH` line (e.g. --qos=low)
  int runs_per_task = 1;                      // runs one array task runs one after the other (>= 1)
  double poll_s = 5.0;                        // seconds between squeue polls (> 0)
  std::string job_name = "stalklab-sweep";
  // Exported to every task as STALKLAB_STALK ("" = where STALKLAB_STALK is unset here, the default stalk file
  // when it exists, so that every node reads the stalk this machine would).
  std::filesystem::path stalk_file;
};

// The text of a job array script for `tasks` array tasks whose run lines are in `tasks_file`; task output files
// go to `slurm_dir`, and tasks start in `work_dir` (relative run folders are relative to it).
std::string slurm_array_script(const SlurmOptions& options, int tasks, const std::filesystem::path& tasks_file,
                               const std::filesystem::path& slurm_dir, const std::filesystem::path& work_dir);

// One tasks.txt line: folder, done file, checkpoint file, resume command length (a number), resume command
// (executable, resume_args), then executable and arguments, each shell-quoted.
std::string slurm_task_line(const PoolJob& job, const std::filesystem::path& executable);

// `s` quoted for a POSIX shell (single quotes).
std::string shell_quote(const std::string& s);

// Per-task states of job `job_id` from `squeue -h -r -t all -o '%i|%T'` or `sacct -n -P --format=JobID,State`
// output: array index -> state ("RUNNING", "CANCELLED", ...). Lines of other jobs and of job steps
// (`12_3.batch`) are ignored; a pending range (`12_[4-7,9]`) gives each of its indices.
std::map<int, std::string> parse_task_states(const std::string& text, const std::string& job_id);

// Whether a task in this state may still run (pending, running, suspended, requeued, ...).
bool slurm_state_active(const std::string& state);

// The pool's contract on Slurm: runs the jobs that are not done yet as one job array, waits for it, calls
// `pool.on_done` as each run ends (quiet, on_done are used; jobs and executable as in run_pool), and returns
// one outcome per job. `slurm_dir` receives tasks.txt, sbatch.sh, job.json and the tasks' output. While an
// earlier job recorded there is still queued or running (its poller was stopped), waits for it first.
std::vector<PoolOutcome> run_pool_slurm(const std::vector<PoolJob>& jobs, const PoolOptions& pool,
                                        const SlurmOptions& options, const std::filesystem::path& slurm_dir);

// What run_pool_slurm would submit, without submitting: the script, then the task lines (as comments).
std::string slurm_dry_run(const std::vector<PoolJob>& jobs, const PoolOptions& pool, const SlurmOptions& options,
                          const std::filesystem::path& slurm_dir);

// `stalklab jobs status DIR`: the recorded job's tasks with their Slurm state and whether each run is finished
// (from the outputs). `stalklab jobs cancel DIR [--task N ...]`: scancel the job, or some of its tasks.
struct JobsOptions {
  std::string dir;                            // a sweep's, compare's or calibration's output folder (slurm/job.json)
  std::vector<int> tasks;                     // cancel: these array indices only (empty: the whole job)
};
int run_jobs_status(const JobsOptions& options);
int run_jobs_cancel(const JobsOptions& options);

}  // namespace stalklab::app
