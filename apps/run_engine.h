// Where the runs of `stalklab sweep`, `compare` and `calibrate` execute (`--engine local|slurm`), and how a run that
// was killed part-way continues. One interface for the three commands: each builds its runs (command line, folder,
// done file) and hands them to a RunExecutor, which runs the unfinished ones and reports each as it ends.
//
//   local   -j processes at a time on this machine (apps/process_pool.h)
//   slurm   one sbatch job array per batch (apps/slurm.h): a sweep or a compare is one batch, a calibration one per
//           stage (design points, verification, rate check) and one small array per direct-search iteration
//
// Continuation. A run of a command that writes checkpoints (`--checkpoint-every-s`, `--resume RUN_DIR`, lab/checkpoint.h;
// EngineOptions::resumable names those commands) gets `--checkpoint-every-s S` added, and its job the resume command
// `CMD --resume FOLDER --threads 1 --checkpoint-every-s S`. Whichever engine starts the run decides when it starts:
// a folder with a checkpoint (FOLDER/checkpoint/checkpoint.bin) and no done file continues from it, anything else
// starts afresh. So a killed sweep's rerun, a Slurm task killed by its time limit or cancelled and then resubmitted,
// and a task that Slurm requeues all continue where the run stopped. Commands without the options (and runs whose
// arguments exclude checkpoints: frames, --check-rate, --check-mass-scaling) simply restart. The option is not part
// of a run's folder key: changing it reuses every finished run.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "apps/process_pool.h"
#include "apps/slurm.h"

namespace stalklab::app {

// [s] of wall time between checkpoints of every run, on both engines (0 turns them off). A checkpoint of the default
// stalk (7 990 particles, three mesh tools) is about 9 MB written in a small fraction of a second, and a run killed
// at any moment (a lost node, a Slurm time limit, kill -9 of the sweep) loses at most this much of its work.
inline constexpr double kDefaultCheckpointEveryS = 60.0;

// The checkpoint a run of lab/checkpoint.h leaves in its folder while it runs (removed once its outputs exist).
std::filesystem::path checkpoint_file_of(const std::filesystem::path& run_folder);

struct EngineOptions {
  std::string engine = "local";            // local | slurm
  int jobs = 2;                            // local: runs at a time (>= 1)
  bool dry_run = false;                    // print what would run (slurm: the job script and its lines); run nothing
  double checkpoint_every_s = kDefaultCheckpointEveryS;  // every run's --checkpoint-every-s; 0: no checkpoints
  // Run commands (the first argument of a job) that take --checkpoint-every-s and --resume; main.cpp fills it
  // from the subcommands' options. Runs of other commands restart from scratch.
  std::set<std::string> resumable;
  std::filesystem::path executable;        // empty: this program
  bool quiet = false;                      // no per-run progress lines
  SlurmOptions slurm;
  // Not an option: called about every kPollInterval while the runs are waited for (PoolOptions::poll; the Python
  // module's Ctrl-C, apps/commands.h RunPoll). Empty: never called.
  std::function<void()> poll;
};

// Whether a run's arguments exclude checkpoints (they cover the run itself, not its reruns or frames, and the
// protocol refuses them together): --frames N or --frame-every-mm X with N, X > 0, --check-rate,
// --check-mass-scaling (unless given false).
bool excludes_checkpoints(const std::vector<std::string>& args);

// Adds the checkpoint option and the resume command to a job whose command is in `resumable` (and whose arguments
// allow checkpoints); returns whether it did. `args` must hold `--out FOLDER` as the sweep, compare and calibrate
// write it; the job's folder is the run folder.
bool make_resumable(PoolJob& job, double every_s, const std::set<std::string>& resumable);

// dry_run: run() printed the batch that would run next and ran nothing; the caller stops there (a calibration's
// later stages depend on that batch's results).
class DryRunStop : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class RunExecutor {
 public:
  using OnDone = std::function<void(std::size_t, const PoolOutcome&)>;
  explicit RunExecutor(EngineOptions options) : options_(std::move(options)) {}
  virtual ~RunExecutor() = default;

  // Runs the jobs that are not done yet (continuing those with a checkpoint), calls `on_done` as each job ends
  // (finished ones first, as cached), and returns one outcome per job. With dry_run: when every job is done, the
  // cached outcomes; otherwise prints plan(jobs) to stdout and throws DryRunStop.
  std::vector<PoolOutcome> run(std::vector<PoolJob> jobs, const OnDone& on_done = {});
  // What run would execute now: the command lines (local; a continuing run's is its resume command) or the job
  // script with its task lines (slurm).
  std::string plan(std::vector<PoolJob> jobs);
  // "2 at a time" | "as Slurm job arrays"
  virtual std::string describe() const = 0;
  const EngineOptions& options() const { return options_; }
  bool slurm() const { return options_.engine == "slurm"; }

 protected:
  virtual std::vector<PoolOutcome> execute(const std::vector<PoolJob>& jobs, const PoolOptions& pool) = 0;
  virtual std::string dry(const std::vector<PoolJob>& jobs, const PoolOptions& pool) = 0;
  PoolOptions pool_options(const OnDone& on_done) const;
  void decorate(std::vector<PoolJob>& jobs) const;

  EngineOptions options_;
};

// The engine of options.engine ("local" | "slurm"; anything else is refused naming the valid ones). Slurm's
// files (tasks.txt, sbatch.sh, job.json, the program's copy, the tasks' output) go to `slurm_dir`, and its jobs
// are named `job_name` (stalklab-sweep, stalklab-compare, stalklab-calibrate).
std::shared_ptr<RunExecutor> make_run_executor(const EngineOptions& options, const std::filesystem::path& slurm_dir,
                                               const std::string& job_name);

}  // namespace stalklab::app
