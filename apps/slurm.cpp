#include "apps/slurm.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <nlohmann/json.hpp>

#include "apps/output.h"
#include "lab/stalk_params.h"

namespace stalklab::app {
namespace fs = std::filesystem;

namespace {

constexpr double kSqueueGiveUpS = 600.0;  // squeue failing this long in a row ends the wait with an error [s]

struct CommandResult {
  int status = 0;                         // exit code, or -1 when the command could not be started
  std::string output;                     // stdout and stderr together
};

// Runs a Slurm client command and captures what it prints.
CommandResult run_command(const std::vector<std::string>& argv) {
  std::string line;
  for (const std::string& a : argv) {
    line += shell_quote(a);
    line += ' ';
  }
  line += "2>&1";
  CommandResult r;
  std::FILE* p = ::popen(line.c_str(), "r");
  if (!p) return {-1, "cannot run " + argv[0]};
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) r.output.append(buf, n);
  const int st = ::pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  if (r.status == 127) r.output = argv[0] + ": command not found (is the Slurm client installed and on PATH?)";
  return r;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n"), e = s.find_last_not_of(" \t\r\n");
  return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

bool file_exists(const fs::path& p) {
  std::error_code ec;
  return fs::exists(p, ec);
}

// The recorded submission (DIR/slurm/job.json): each task's runs as (folder, done file).
struct JobRecord {
  std::string job_id, submitted, script;
  std::vector<std::vector<std::pair<std::string, std::string>>> tasks;
};

fs::path record_path(const fs::path& slurm_dir) { return slurm_dir / "job.json"; }

void write_record(const fs::path& slurm_dir, const JobRecord& r) {
  nlohmann::json j;
  j["job_id"] = r.job_id;
  j["submitted"] = r.submitted;
  j["script"] = r.script;
  j["tasks"] = nlohmann::json::array();
  for (const auto& t : r.tasks) {
    nlohmann::json runs = nlohmann::json::array();
    for (const auto& [folder, done] : t) runs.push_back({{"folder", folder}, {"done_file", done}});
    j["tasks"].push_back(runs);
  }
  write_file_atomic(record_path(slurm_dir), j.dump(2) + "\n");
}

JobRecord read_record(const fs::path& slurm_dir) {
  const fs::path p = record_path(slurm_dir);
  std::ifstream in(p);
  if (!in) throw std::runtime_error(p.string() + ": no Slurm job recorded here (was the sweep, compare or calibration run with --engine slurm?)");
  JobRecord r;
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    r.job_id = j.at("job_id").get<std::string>();
    r.submitted = j.value("submitted", "");
    r.script = j.value("script", "");
    for (const auto& t : j.at("tasks")) {
      r.tasks.emplace_back();
      for (const auto& run : t) r.tasks.back().emplace_back(run.at("folder"), run.at("done_file"));
    }
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(p.string() + ": not a job record (" + e.what() + ")");
  }
  return r;
}

// The job's task states now. squeue lists a finished task for MinJobAge (300 s by default), then forgets it;
// sacct (where accounting is on) gives the state of the forgotten ones. `ok` is false when squeue failed.
std::map<int, std::string> task_states(const std::string& job_id, std::size_t tasks, bool& ok) {
  const CommandResult q = run_command({"squeue", "-h", "-r", "-t", "all", "-j", job_id, "-o", "%i|%T"});
  ok = q.status == 0 || q.output.find("Invalid job id") != std::string::npos;
  std::map<int, std::string> states = q.status == 0 ? parse_task_states(q.output, job_id) : std::map<int, std::string>{};
  if (ok && states.size() < tasks) {
    const CommandResult a = run_command({"sacct", "-n", "-P", "-X", "-j", job_id, "--format=JobID,State"});
    if (a.status == 0)
      for (const auto& [t, s] : parse_task_states(a.output, job_id)) states.emplace(t, s);
  }
  return states;
}

// A job's task states for the reader: "2 pending, 1 running, 3 completed".
std::string count_states(const std::map<int, std::string>& states, std::size_t tasks) {
  std::map<std::string, int> n;
  for (std::size_t t = 0; t < tasks; ++t) {
    const auto it = states.find(static_cast<int>(t));
    std::string s = it == states.end() ? "ended (no longer listed)" : it->second;
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
    ++n[s];
  }
  std::string out;
  for (const auto& [s, k] : n) out += (out.empty() ? "" : ", ") + std::to_string(k) + " " + s;
  return out;
}

// Waits until no task of an earlier submission into this folder may still run (the poller of that submission was
// stopped; its job ran on). Returns at once when none is queued or running.
void wait_for_earlier_job(const fs::path& slurm_dir, const SlurmOptions& opt, bool quiet,
                          const std::function<void()>& poll) {
  if (!file_exists(record_path(slurm_dir))) return;
  const JobRecord before = read_record(slurm_dir);
  std::string last;
  for (bool first = true;; first = false) {
    if (!first) sleep_polling(opt.poll_s, poll);
    bool ok = false;
    const auto states = task_states(before.job_id, before.tasks.size(), ok);
    if (!ok) {
      if (first) throw std::runtime_error("squeue failed: cannot tell whether the earlier job " + before.job_id +
                                          " recorded in " + record_path(slurm_dir).string() + " still runs");
      continue;
    }
    if (std::none_of(states.begin(), states.end(), [](const auto& st) { return slurm_state_active(st.second); }))
      return;
    const std::string counts = count_states(states, before.tasks.size());
    if (!quiet && counts != last) {
      std::fprintf(stderr, "  slurm: the earlier job %s in this folder is still queued or running (%s): waiting for "
                           "it before submitting the runs it leaves unfinished\n", before.job_id.c_str(),
                   counts.c_str());
      std::fflush(stderr);
      last = counts;
    }
  }
}

// What one submission holds: the runs to do, grouped into tasks, and the files that describe them.
struct Submission {
  std::vector<std::vector<std::size_t>> tasks;  // job indices of each array task
  std::string script, lines;
};

// The program the tasks run. This one is copied into the output folder (which the nodes share) when the job is
// submitted, as the local engine runs /proc/self/exe: a rebuild while the job waits in the queue changes no run.
fs::path task_executable(const PoolOptions& pool, const fs::path& slurm_dir, bool copy) {
  if (!pool.executable.empty()) return fs::absolute(pool.executable);
  const fs::path dest = fs::absolute(slurm_dir / "stalklab");
  if (copy) {
    const fs::path tmp = dest.string() + ".tmp";
    fs::copy_file(self_executable(), tmp, fs::copy_options::overwrite_existing);
    fs::permissions(tmp, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                             fs::perms::others_read | fs::perms::others_exec);
    fs::rename(tmp, dest);
  }
  return dest;
}

Submission prepare(const std::vector<PoolJob>& jobs, const std::vector<std::size_t>& todo, const fs::path& exe,
                   SlurmOptions opt, const fs::path& slurm_dir) {
  if (opt.runs_per_task < 1)
    throw std::invalid_argument("runs per task: " + std::to_string(opt.runs_per_task) + " (valid: >= 1)");
  // Every task reads the stalk parameter file this program reads by default, named, so that a node without it
  // fails loudly instead of running the built-in stalk.
  if (opt.stalk_file.empty() && !std::getenv("STALKLAB_STALK")) {
    const fs::path f = lab::default_stalk_file();
    if (file_exists(f)) opt.stalk_file = fs::absolute(f);
  }
  Submission s;
  for (std::size_t k = 0; k < todo.size(); ++k) {
    if (k % static_cast<std::size_t>(opt.runs_per_task) == 0) s.tasks.emplace_back();
    s.tasks.back().push_back(todo[k]);
    s.lines += slurm_task_line(jobs[todo[k]], exe) + "\n";
  }
  const fs::path abs_dir = fs::absolute(slurm_dir);
  s.script = slurm_array_script(opt, static_cast<int>(s.tasks.size()), abs_dir / "tasks.txt", abs_dir,
                                fs::current_path());
  return s;
}

std::vector<std::size_t> not_done(const std::vector<PoolJob>& jobs, std::vector<PoolOutcome>* out,
                                  const PoolOptions& pool) {
  std::vector<std::size_t> todo;
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    if (!job_finished(jobs[i])) {
      todo.push_back(i);
    } else if (out) {
      (*out)[i].ok = (*out)[i].cached = true;
      if (pool.on_done) pool.on_done(i, (*out)[i]);
    }
  }
  return todo;
}

}  // namespace

std::string shell_quote(const std::string& s) {
  std::string o = "'";
  for (char c : s) o += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return o + "'";
}

std::string slurm_task_line(const PoolJob& job, const fs::path& executable) {
  const bool resumable = !job.checkpoint_file.empty() && !job.resume_args.empty();
  std::string line = shell_quote(job.folder.string());
  auto add = [&line](const std::string& a) {
    line += ' ';
    line += shell_quote(a);
  };
  add(job.done_file.string());
  add(resumable ? job.checkpoint_file.string() : std::string());
  line += ' ' + std::to_string(resumable ? job.resume_args.size() + 1 : 0);
  if (resumable) {
    add(executable.string());
    for (const std::string& a : job.resume_args) add(a);
  }
  add(executable.string());
  for (const std::string& a : job.args) add(a);
  return line;
}

std::string slurm_array_script(const SlurmOptions& o, int tasks, const fs::path& tasks_file, const fs::path& slurm_dir,
                               const fs::path& work_dir) {
  if (tasks < 1) throw std::invalid_argument("a job array needs at least one task");
  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "# " << tasks << " tasks of " << o.runs_per_task << " run(s) each, written by stalklab " STALKLAB_VERSION
    << " (--engine slurm)\n"
    << "#SBATCH --job-name=" << o.job_name << "\n"
    << "#SBATCH --array=0-" << tasks - 1 << "\n"
    << "#SBATCH --output=" << (slurm_dir / "task_%A_%a.out").string() << "\n"
    << "#SBATCH --chdir=" << work_dir.string() << "\n"
    << "#SBATCH --ntasks=1\n"
    << "#SBATCH --cpus-per-task=1\n";  // every run is `--threads 1`
  if (!o.partition.empty()) s << "#SBATCH --partition=" << o.partition << "\n";
  if (!o.time.empty()) s << "#SBATCH --time=" << o.time << "\n";
  if (!o.mem.empty()) s << "#SBATCH --mem=" << o.mem << "\n";
  if (!o.account.empty()) s << "#SBATCH --account=" << o.account << "\n";
  for (const std::string& a : o.sbatch_args) s << "#SBATCH " << a << "\n";
  if (!o.stalk_file.empty()) s << "export STALKLAB_STALK=" << shell_quote(o.stalk_file.string()) << "\n";
  // Each line of the tasks file: folder, done file, checkpoint file ('' for a run without checkpoints), the number
  // of words of the resume command, the resume command, the command. A run whose done file exists (finished by an
  // earlier task) is skipped; one whose checkpoint exists continues from it (its log appended to); one run's
  // failure does not stop the next of the chunk; the task fails if any did.
  s << "set -u\n"
    << "tasks=" << shell_quote(tasks_file.string()) << "\n"
    << "per_task=" << o.runs_per_task << "\n"
    << "first=$(( SLURM_ARRAY_TASK_ID * per_task + 1 ))\n"
    << "status=0\n"
    << "for n in $(seq \"$first\" $(( first + per_task - 1 ))); do\n"
    << "  line=$(sed -n \"${n}p\" \"$tasks\")\n"
    << "  [ -n \"$line\" ] || continue\n"
    << "  eval \"set -- $line\"\n"
    << "  folder=$1; done_file=$2; checkpoint=$3; resume_words=$4; shift 4\n"
    << "  if [ -e \"$done_file\" ]; then echo \"run $n: finished before\"; continue; fi\n"
    << "  mkdir -p \"$folder\"\n"
    << "  if [ -n \"$checkpoint\" ] && [ -e \"$checkpoint\" ] && [ \"$resume_words\" -gt 0 ]; then\n"
    << "    set -- \"${@:1:$resume_words}\"\n"
    << "    echo \"run $n on $(hostname): continuing from $checkpoint: $*\"\n"
    << "    echo \"--- continued from $checkpoint: $* ---\" >> \"$folder/log.txt\"\n"
    << "    \"$@\" >> \"$folder/log.txt\" 2>&1 < /dev/null\n"
    << "  else\n"
    << "    shift \"$resume_words\"\n"
    << "    echo \"run $n on $(hostname): $*\"\n"
    << "    \"$@\" > \"$folder/log.txt\" 2>&1 < /dev/null\n"
    << "  fi\n"
    << "  code=$?\n"
    << "  echo \"run $n: exit status $code\"\n"
    << "  [ \"$code\" -eq 0 ] || status=$code\n"
    << "done\n"
    << "exit $status\n";
  return s.str();
}

std::map<int, std::string> parse_task_states(const std::string& text, const std::string& job_id) {
  std::map<int, std::string> out;
  std::istringstream in(text);
  const std::string prefix = job_id + "_";
  for (std::string line; std::getline(in, line);) {
    line = trim(line);
    const auto bar = line.find('|');
    if (bar == std::string::npos) continue;
    const std::string id = trim(line.substr(0, bar));
    std::string state = trim(line.substr(bar + 1));
    state = state.substr(0, state.find_first_of(" |"));  // "CANCELLED by 0" -> "CANCELLED"
    if (id.rfind(prefix, 0) != 0 || id.find('.') != std::string::npos || state.empty()) continue;
    std::string idx = id.substr(prefix.size());
    if (!idx.empty() && idx.front() == '[') {
      // a pending range: [4-7,9] or [4-7%2] (the %N throttle ends the list)
      idx = idx.substr(1, idx.find_first_of("]%") - 1);
      std::istringstream parts(idx);
      for (std::string part; std::getline(parts, part, ',');) {
        try {
          const auto dash = part.find('-');
          const int lo = std::stoi(part.substr(0, dash));
          const int hi = dash == std::string::npos ? lo : std::stoi(part.substr(dash + 1));
          for (int t = lo; t <= hi; ++t) out[t] = state;
        } catch (const std::exception&) {
        }
      }
      continue;
    }
    try {
      std::size_t used = 0;
      const int t = std::stoi(idx, &used);
      if (used == idx.size()) out[t] = state;
    } catch (const std::exception&) {
    }
  }
  return out;
}

bool slurm_state_active(const std::string& state) {
  // squeue's and sacct's states that end a task (a preempted or failed task that Slurm requeues shows REQUEUED)
  static const std::set<std::string> ended = {"COMPLETED", "CANCELLED", "FAILED", "TIMEOUT", "OUT_OF_MEMORY",
                                              "NODE_FAIL", "PREEMPTED", "BOOT_FAIL", "DEADLINE", "REVOKED",
                                              "SPECIAL_EXIT"};
  return !ended.count(state);
}

std::string slurm_dry_run(const std::vector<PoolJob>& jobs, const PoolOptions& pool, const SlurmOptions& options,
                          const fs::path& slurm_dir) {
  const std::vector<std::size_t> todo = not_done(jobs, nullptr, pool);
  if (todo.empty()) return "# every run is finished: nothing to submit\n";
  const Submission s = prepare(jobs, todo, task_executable(pool, slurm_dir, false), options, slurm_dir);
  std::string out = s.script + "\n# " + (fs::absolute(slurm_dir) / "tasks.txt").string() + " (" +
                    std::to_string(todo.size()) + " runs of " + std::to_string(jobs.size()) + "; the others are finished):\n";
  std::istringstream in(s.lines);
  for (std::string l; std::getline(in, l);) out += "#   " + l + "\n";
  return out;
}

std::vector<PoolOutcome> run_pool_slurm(const std::vector<PoolJob>& jobs, const PoolOptions& pool,
                                        const SlurmOptions& opt, const fs::path& slurm_dir) {
  if (!(opt.poll_s > 0.0)) throw std::invalid_argument("poll interval: must be > 0 s");
  std::vector<PoolOutcome> out(jobs.size());
  // the earlier job's runs then count as finished before, or still to do
  wait_for_earlier_job(slurm_dir, opt, pool.quiet, pool.poll);
  const std::vector<std::size_t> todo = not_done(jobs, &out, pool);
  if (todo.empty()) return out;
  ensure_directory(slurm_dir);
  const Submission sub = prepare(jobs, todo, task_executable(pool, slurm_dir, true), opt, slurm_dir);
  // The output folders exist before submission: Slurm does not create the --output folder, and tasks on other
  // nodes see the same tree.
  for (std::size_t i : todo) ensure_directory(jobs[i].folder);
  const fs::path script = slurm_dir / "sbatch.sh";
  write_file_atomic(slurm_dir / "tasks.txt", sub.lines);
  write_file_atomic(script, sub.script);
  const CommandResult r = run_command({"sbatch", "--parsable", script.string()});
  const std::string job_id = trim(r.output.substr(0, r.output.find(';')));  // "12" or "12;cluster"
  if (r.status != 0 || job_id.empty() || job_id.find_first_not_of("0123456789") != std::string::npos)
    throw std::runtime_error("sbatch " + script.string() + " failed (exit status " + std::to_string(r.status) +
                             "): " + trim(r.output));
  JobRecord rec;
  rec.job_id = job_id;
  rec.submitted = utc_now();
  rec.script = script.string();
  for (const auto& t : sub.tasks) {
    rec.tasks.emplace_back();
    for (std::size_t i : t) rec.tasks.back().emplace_back(jobs[i].folder.string(), jobs[i].done_file.string());
  }
  write_record(slurm_dir, rec);
  const std::size_t n_tasks = sub.tasks.size();
  if (!pool.quiet) {
    std::fprintf(stderr, "  slurm: submitted job %s, %zu tasks for %zu runs (%s); it runs on if this command "
                         "stops: `stalklab jobs status|cancel %s`\n", job_id.c_str(), n_tasks, todo.size(),
                 script.string().c_str(), slurm_dir.parent_path().string().c_str());
    std::fflush(stderr);
  }

  // Poll until every task has ended. A task that ended without its runs' done files gets one more poll before
  // they count as failed: on a shared filesystem a file written on another node may show up here a moment later.
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  std::vector<int> phase(n_tasks, 0);  // 0 active, 1 ended without every done file (one more look), 2 reported
  std::size_t reported = 0, runs_ended = 0;
  std::string last_counts;
  auto last_ok = clock::now();
  double wait_s = std::min(opt.poll_s, 0.5);  // the first look comes soon: short runs end within a second
  while (reported < n_tasks) {
    sleep_polling(wait_s, pool.poll);
    wait_s = opt.poll_s;
    bool ok = false;
    const std::map<int, std::string> states = task_states(job_id, n_tasks, ok);
    const double elapsed = std::chrono::duration<double>(clock::now() - t0).count();
    if (!ok) {
      if (std::chrono::duration<double>(clock::now() - last_ok).count() > kSqueueGiveUpS)
        throw std::runtime_error("squeue has failed for " + format_duration(kSqueueGiveUpS) + "; job " + job_id +
                                 " may still run (stalklab jobs status " + slurm_dir.parent_path().string() + ")");
      continue;
    }
    last_ok = clock::now();
    for (std::size_t t = 0; t < n_tasks; ++t) {
      if (phase[t] == 2) continue;
      const auto it = states.find(static_cast<int>(t));
      const std::string state = it == states.end() ? "" : it->second;  // "": no longer listed, so ended
      if (!state.empty() && slurm_state_active(state)) continue;
      const auto& runs = sub.tasks[t];
      const bool all_done = std::all_of(runs.begin(), runs.end(), [&](std::size_t i) { return file_exists(jobs[i].done_file); });
      if (!all_done && phase[t] == 0) {
        phase[t] = 1;
        continue;
      }
      phase[t] = 2;
      ++reported;
      const std::string task = job_id + "_" + std::to_string(t);
      for (std::size_t i : runs) {
        PoolOutcome& o = out[i];
        o.ok = file_exists(jobs[i].done_file);
        if (!o.ok) {
          o.exit_status = 1;  // the run's own status, if it ran, is at the end of its log
          const fs::path log = jobs[i].folder / "log.txt";
          o.error = "Slurm task " + task + " " +
                    (state.empty() ? "ended, no longer listed by squeue (cancelled while pending, or purged)" : state) +
                    ", no " +
                    jobs[i].done_file.filename().string() + "; task output " +
                    (slurm_dir / ("task_" + task + ".out")).string() +
                    (continues_from_checkpoint(jobs[i]) ? "; a rerun continues it from its checkpoint" : "") +
                    (file_exists(log) ? "; log " + log.string() + " ends:\n" + log_tail(log, 6) : " (the run did not start)");
        }
        ++runs_ended;
        if (!pool.quiet) {
          std::fprintf(stderr, "  [%zu/%zu] %s %s (task %s, %s elapsed)\n", runs_ended, todo.size(),
                       jobs[i].label.c_str(), o.ok ? "done" : "FAILED", task.c_str(), format_duration(elapsed).c_str());
        }
        if (pool.on_done) pool.on_done(i, o);
      }
    }
    const std::string counts = count_states(states, n_tasks);
    if (!pool.quiet && counts != last_counts) {
      std::fprintf(stderr, "  slurm job %s: %s   (%s elapsed)\n", job_id.c_str(), counts.c_str(),
                   format_duration(elapsed).c_str());
      last_counts = counts;
    }
    std::fflush(stderr);
  }
  return out;
}

int run_jobs_status(const JobsOptions& o) {
  const fs::path slurm_dir = fs::path(o.dir) / "slurm";
  const JobRecord rec = read_record(slurm_dir);
  bool ok = false;
  const auto states = task_states(rec.job_id, rec.tasks.size(), ok);
  std::size_t runs = 0, finished = 0;
  std::printf("job %s, submitted %s: %zu tasks (%s)%s\n", rec.job_id.c_str(), rec.submitted.c_str(), rec.tasks.size(),
              rec.script.c_str(), ok ? "" : "  [squeue failed: states unknown]");
  std::printf("%-6s %-14s %-9s %s\n", "task", "state", "finished", "run folder");
  for (std::size_t t = 0; t < rec.tasks.size(); ++t) {
    const auto it = states.find(static_cast<int>(t));
    const std::string state = it == states.end() ? "(not listed)" : it->second;
    for (const auto& [folder, done] : rec.tasks[t]) {
      const bool f = file_exists(done);
      ++runs;
      finished += f ? 1 : 0;
      std::printf("%-6zu %-14s %-9s %s\n", t, state.c_str(), f ? "yes" : "no", folder.c_str());
    }
  }
  std::printf("tasks: %s; runs of this job finished: %zu of %zu\n", count_states(states, rec.tasks.size()).c_str(),
              finished, runs);
  return 0;
}

int run_jobs_cancel(const JobsOptions& o) {
  const JobRecord rec = read_record(fs::path(o.dir) / "slurm");
  std::vector<std::string> argv = {"scancel"};
  if (o.tasks.empty()) argv.push_back(rec.job_id);
  for (int t : o.tasks) {
    if (t < 0 || static_cast<std::size_t>(t) >= rec.tasks.size())
      throw std::runtime_error("--task " + std::to_string(t) + ": job " + rec.job_id + " has tasks 0 to " +
                               std::to_string(rec.tasks.size() - 1));
    argv.push_back(rec.job_id + "_" + std::to_string(t));
  }
  const CommandResult r = run_command(argv);
  if (r.status != 0) {
    std::fprintf(stderr, "stalklab: error: scancel failed (exit status %d): %s\n", r.status, trim(r.output).c_str());
    return 2;
  }
  std::string what;
  for (std::size_t k = 1; k < argv.size(); ++k) what += " " + argv[k];
  std::printf("cancelled%s; a rerun of the same command resubmits the runs left unfinished (those with a checkpoint "
              "continue from it)\n", what.c_str());
  return 0;
}

}  // namespace stalklab::app
