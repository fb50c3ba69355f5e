#include "apps/run_engine.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>

#include "apps/output.h"
#include "lab/checkpoint.h"

namespace stalklab::app {
namespace fs = std::filesystem;

namespace {

bool file_exists(const fs::path& p) {
  std::error_code ec;
  return fs::exists(p, ec);
}

// "--name=value" or "--name value": the value of option `name` at args[i], or nullptr when args[i] is not it.
// `flag`: the option may stand alone (then "" is returned when no value follows).
const std::string* option_value(const std::vector<std::string>& args, std::size_t i, const std::string& name,
                                bool flag, std::string& scratch) {
  const std::string& a = args[i];
  if (a.rfind(name + "=", 0) == 0) {
    scratch = a.substr(name.size() + 1);
    return &scratch;
  }
  if (a != name) return nullptr;
  if (i + 1 < args.size() && (!flag || args[i + 1].rfind("--", 0) != 0)) return &args[i + 1];
  scratch.clear();
  return &scratch;
}

bool positive_number(const std::string& s) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  return end != s.c_str() && v > 0.0;
}

bool false_text(const std::string& s) { return s == "false" || s == "0" || s == "off" || s == "no"; }

class LocalExecutor final : public RunExecutor {
 public:
  using RunExecutor::RunExecutor;
  std::string describe() const override { return std::to_string(options_.jobs) + " at a time"; }

 protected:
  std::vector<PoolOutcome> execute(const std::vector<PoolJob>& jobs, const PoolOptions& pool) override {
    return run_pool(jobs, pool);
  }
  std::string dry(const std::vector<PoolJob>& jobs, const PoolOptions&) override {
    std::string out;
    std::size_t todo = 0;
    for (const PoolJob& j : jobs) {
      if (file_exists(j.done_file)) continue;
      ++todo;
      const bool resume = continues_from_checkpoint(j);
      std::string line = "stalklab";
      for (const std::string& a : resume ? j.resume_args : j.args) {
        line += ' ';
        line += shell_quote(a);
      }
      if (resume) line += "   # continues from its checkpoint";
      out += line;
      out += '\n';
    }
    if (todo == 0) out = "# every run is finished: nothing to run\n";
    return out;
  }
};

class SlurmExecutor final : public RunExecutor {
 public:
  SlurmExecutor(EngineOptions o, fs::path dir) : RunExecutor(std::move(o)), dir_(std::move(dir)) {}
  std::string describe() const override { return "as Slurm job arrays (" + dir_.string() + ")"; }

 protected:
  std::vector<PoolOutcome> execute(const std::vector<PoolJob>& jobs, const PoolOptions& pool) override {
    return run_pool_slurm(jobs, pool, options_.slurm, dir_);
  }
  std::string dry(const std::vector<PoolJob>& jobs, const PoolOptions& pool) override {
    return slurm_dry_run(jobs, pool, options_.slurm, dir_);
  }

 private:
  fs::path dir_;
};

}  // namespace

fs::path checkpoint_file_of(const fs::path& run_folder) { return run_folder / "checkpoint" / lab::kCheckpointFile; }

bool excludes_checkpoints(const std::vector<std::string>& args) {
  std::string scratch;
  for (std::size_t i = 0; i < args.size(); ++i) {
    for (const char* o : {"--frames", "--frame-every-mm"})
      if (const std::string* v = option_value(args, i, o, false, scratch); v && positive_number(*v)) return true;
    for (const char* o : {"--check-rate", "--check-mass-scaling"})
      if (const std::string* v = option_value(args, i, o, true, scratch); v && !false_text(*v)) return true;
  }
  return false;
}

bool make_resumable(PoolJob& job, double every_s, const std::set<std::string>& resumable) {
  if (job.args.empty() || !resumable.count(job.args[0]) || excludes_checkpoints(job.args)) return false;
  const std::string every = format_number(std::max(0.0, every_s));
  if (every_s > 0.0) job.args.insert(job.args.end(), {"--checkpoint-every-s", every});
  job.checkpoint_file = checkpoint_file_of(job.folder);
  // The run's own options come from FOLDER/options.json; only what changes no result is given again.
  job.resume_args = {job.args[0], "--resume", job.folder.string(), "--checkpoint-every-s", every};
  return true;
}

PoolOptions RunExecutor::pool_options(const OnDone& on_done) const {
  PoolOptions po;
  po.jobs = options_.jobs;
  po.executable = options_.executable;
  po.quiet = options_.quiet;
  po.poll = options_.poll;
  po.on_done = on_done;
  return po;
}

void RunExecutor::decorate(std::vector<PoolJob>& jobs) const {
  for (PoolJob& j : jobs) make_resumable(j, options_.checkpoint_every_s, options_.resumable);
}

std::vector<PoolOutcome> RunExecutor::run(std::vector<PoolJob> jobs, const OnDone& on_done) {
  if (!(options_.checkpoint_every_s >= 0.0))
    throw std::invalid_argument("checkpoint interval: " + format_number(options_.checkpoint_every_s) +
                                " s (valid: >= 0; 0 turns checkpoints off)");
  decorate(jobs);
  if (options_.dry_run &&
      !std::all_of(jobs.begin(), jobs.end(), [](const PoolJob& j) { return file_exists(j.done_file); })) {
    std::fputs(dry(jobs, pool_options(on_done)).c_str(), stdout);
    std::fflush(stdout);
    throw DryRunStop("dry run: printed the runs that would run next; nothing was run");
  }
  return execute(jobs, pool_options(on_done));
}

std::string RunExecutor::plan(std::vector<PoolJob> jobs) {
  decorate(jobs);
  return dry(jobs, pool_options({}));
}

std::shared_ptr<RunExecutor> make_run_executor(const EngineOptions& options, const fs::path& slurm_dir,
                                               const std::string& job_name) {
  if (options.jobs < 1) throw std::invalid_argument("jobs: " + std::to_string(options.jobs) + " (valid: >= 1)");
  if (options.engine == "local") return std::make_shared<LocalExecutor>(options);
  if (options.engine == "slurm") {
    EngineOptions o = options;
    o.slurm.job_name = job_name;
    return std::make_shared<SlurmExecutor>(o, slurm_dir);
  }
  throw std::invalid_argument("engine '" + options.engine + "' (valid: local, slurm)");
}

}  // namespace stalklab::app
