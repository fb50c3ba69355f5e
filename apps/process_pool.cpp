#include "apps/process_pool.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "apps/output.h"

namespace stalklab::app {
namespace fs = std::filesystem;

fs::path self_executable() {
  // The running image itself, even when the file it was started from has since been rebuilt or deleted (then
  // readlink says "... (deleted)"): runs of one calibration or sweep all use the same program.
  std::error_code ec;
  if (!fs::exists("/proc/self/exe", ec)) throw std::runtime_error("cannot locate this executable: no /proc/self/exe");
  return "/proc/self/exe";
}

std::string job_key(const std::vector<std::string>& args) {
  std::uint64_t h = 1469598103934665603ULL;
  for (const std::string& a : args) {
    for (unsigned char c : a) h = (h ^ c) * 1099511628211ULL;
    h = (h ^ 0x1f) * 1099511628211ULL;  // argument separator
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::string log_tail(const fs::path& log, int lines) {
  std::ifstream in(log);
  std::vector<std::string> all;
  for (std::string l; std::getline(in, l);) {
    // progress bars rewrite one line with \r: keep the last state
    const auto cr = l.find_last_of('\r', l.size() >= 2 ? l.size() - 2 : 0);
    all.push_back(cr == std::string::npos ? l : l.substr(cr + 1));
  }
  std::string out;
  for (std::size_t i = all.size() > static_cast<std::size_t>(lines) ? all.size() - lines : 0; i < all.size(); ++i)
    out += "    | " + all[i] + "\n";
  return out;
}

void sleep_polling(double seconds, const std::function<void()>& poll) {
  if (!poll) {
    std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
    return;
  }
  using clock = std::chrono::steady_clock;
  const clock::time_point end = clock::now() + std::chrono::duration_cast<clock::duration>(
                                                   std::chrono::duration<double>(seconds));
  const auto slice = std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(kPollInterval));
  for (;;) {
    const clock::time_point now = clock::now();
    if (now >= end) return;
    const clock::duration left = end - now;
    std::this_thread::sleep_for(std::min(left, slice));
    poll();
  }
}

bool continues_from_checkpoint(const PoolJob& job) {
  std::error_code ec;
  return !job.checkpoint_file.empty() && !job.resume_args.empty() && fs::exists(job.checkpoint_file, ec);
}

bool job_finished(const PoolJob& job) {
  std::error_code ec;
  if (!fs::exists(job.done_file, ec)) return false;
  if (!job.checkpoint_file.empty() && fs::exists(job.checkpoint_file, ec)) fs::remove_all(job.checkpoint_file.parent_path(), ec);
  return true;
}

namespace {

// Starts the job's child; `resume`: with its resume_args, its log appended to.
pid_t spawn(const fs::path& exe, const PoolJob& job, bool resume) {
  ensure_directory(job.folder);
  const fs::path log = job.folder / "log.txt";
  std::vector<std::string> argv_s;
  // argv[0]: the program's name as ps and the child's messages show it; the image is `exe`
  argv_s.push_back(exe == "/proc/self/exe" ? std::string("stalklab") : exe.string());
  for (const std::string& a : resume ? job.resume_args : job.args) argv_s.push_back(a);
  std::vector<char*> argv;
  for (std::string& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::string banner;
  if (resume) {
    banner = "\n--- continued from " + job.checkpoint_file.string() + ":";
    for (std::size_t k = 1; k < argv_s.size(); ++k) banner += " " + argv_s[k];
    banner += " ---\n";
  }
  std::fflush(stdout);
  std::fflush(stderr);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    // The run dies with the pool: a sweep killed outright must not leave runs writing into folders that its rerun
    // starts again (the rerun continues them from their checkpoints instead).
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(137);  // the pool died before the line above
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | (resume ? O_APPEND : O_TRUNC), 0644);
    if (fd >= 0) {
      if (!banner.empty() && write(fd, banner.data(), banner.size()) < 0) {
      }
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
      close(fd);
    }
    const int null_in = open("/dev/null", O_RDONLY);
    if (null_in >= 0) dup2(null_in, STDIN_FILENO);
    execv(exe.c_str(), argv.data());
    std::fprintf(stderr, "exec %s failed: %s\n", exe.c_str(), std::strerror(errno));
    _exit(127);
  }
  return pid;
}

}  // namespace

std::vector<PoolOutcome> run_pool(const std::vector<PoolJob>& jobs, const PoolOptions& options) {
  if (options.jobs < 1) throw std::invalid_argument("jobs: " + std::to_string(options.jobs) + " (valid: >= 1)");
  std::vector<PoolOutcome> out(jobs.size());
  std::vector<std::size_t> todo;
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    if (job_finished(jobs[i])) {
      out[i].ok = out[i].cached = true;
      if (options.on_done) options.on_done(i, out[i]);
    } else {
      todo.push_back(i);
    }
  }
  if (todo.empty()) return out;
  const fs::path exe = options.executable.empty() ? self_executable() : options.executable;
  using clock = std::chrono::steady_clock;
  struct Running {
    std::size_t index;
    clock::time_point start;
    bool resumed;
  };
  std::map<pid_t, Running> running;
  std::size_t next = 0, finished = 0;
  const auto t0 = clock::now();
  // With a poll hook: each running child looked at in turn (no waitpid(-1): a program embedding the pool may have
  // children of its own), the hook called about every kPollInterval; when it throws, the children are stopped.
  auto wait_polling = [&running](int& status, const std::function<void()>& poll) -> pid_t {
    auto last_poll = clock::now();
    for (;;) {
      for (const auto& [pid, r] : running) {
        const pid_t got = waitpid(pid, &status, WNOHANG);
        if (got == pid) return got;
        if (got < 0 && errno != EINTR) return got;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      if (std::chrono::duration<double>(clock::now() - last_poll).count() < kPollInterval) continue;
      last_poll = clock::now();
      try {
        poll();
      } catch (...) {
        for (const auto& [pid, r] : running) kill(pid, SIGTERM);
        for (const auto& [pid, r] : running) waitpid(pid, nullptr, 0);
        throw;
      }
    }
  };
  while (finished < todo.size()) {
    while (next < todo.size() && static_cast<int>(running.size()) < options.jobs) {
      const std::size_t i = todo[next++];
      const bool resume = continues_from_checkpoint(jobs[i]);
      running[spawn(exe, jobs[i], resume)] = {i, clock::now(), resume};
    }
    int status = 0;
    const pid_t pid = options.poll ? wait_polling(status, options.poll) : waitpid(-1, &status, 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(std::string("waitpid failed: ") + std::strerror(errno));
    }
    auto it = running.find(pid);
    if (it == running.end()) continue;
    const Running r = it->second;
    running.erase(it);
    ++finished;
    PoolOutcome& o = out[r.index];
    o.wall_s = std::chrono::duration<double>(clock::now() - r.start).count();
    o.resumed = r.resumed;
    o.exit_status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
    std::error_code ec;
    const bool done = fs::exists(jobs[r.index].done_file, ec);
    o.ok = o.exit_status == 0 && done;
    if (!o.ok) {
      std::ostringstream os;
      os << (WIFSIGNALED(status) ? "killed by signal " + std::to_string(WTERMSIG(status))
                                 : "exit status " + std::to_string(o.exit_status))
         << (done ? "" : ", no " + jobs[r.index].done_file.filename().string())
         << (!done && continues_from_checkpoint(jobs[r.index]) ? "; a rerun continues it from its checkpoint" : "")
         << "; log "
         << (jobs[r.index].folder / "log.txt").string() << " ends:\n"
         << log_tail(jobs[r.index].folder / "log.txt", 6);
      o.error = os.str();
    }
    if (!options.quiet) {
      const double el = std::chrono::duration<double>(clock::now() - t0).count();
      const double left = el / static_cast<double>(finished) * static_cast<double>(todo.size() - finished);
      std::fprintf(stderr, "  [%zu/%zu] %s %s%s in %s   (%s elapsed, about %s left)\n", finished, todo.size(),
                  jobs[r.index].label.c_str(), o.ok ? "done" : "FAILED",
                  r.resumed ? " (continued from its checkpoint)" : "", format_duration(o.wall_s).c_str(),
                  format_duration(el).c_str(), format_duration(left).c_str());
      std::fflush(stderr);
    }
    if (options.on_done) options.on_done(r.index, o);
  }
  return out;
}

}  // namespace stalklab::app
