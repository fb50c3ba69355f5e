// The stalklab program as a child process, for the tests that kill and resume it (test_checkpoint_cli.cpp,
// test_kill_resume.cpp). The including target defines STALKLAB_EXE, the program's path.
#pragma once

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

namespace stalklab::test {

// Starts `stalklab ARGS` with its output in `log`; returns its process id.
inline pid_t spawn(const std::vector<std::string>& args, const std::filesystem::path& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      ::dup2(fd, 1);
      ::dup2(fd, 2);
    }
    std::vector<char*> argv = {const_cast<char*>(STALKLAB_EXE)};
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(STALKLAB_EXE, argv.data());
    ::_exit(127);
  }
  return pid;
}

// Waits for `pid`; its exit code, or -1 for a signal.
inline int wait_for(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Runs `stalklab ARGS` to its end with its output in `log`; its exit code, or -1 for a signal.
inline int run(const std::vector<std::string>& args, const std::filesystem::path& log) {
  return wait_for(spawn(args, log));
}

}  // namespace stalklab::test
