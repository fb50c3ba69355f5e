// Durable atomic file writes, for every output a run leaves behind (summary.json, curves, checkpoints): the content
// goes to a temporary file beside the target, which is flushed to the disk (fsync) and renamed over the target,
// and then the folder is flushed so that the rename itself survives a crash. A reader sees the old file or the
// new one, never a part of one, and a run that says it is done has its outputs on the disk.
#pragma once

#include <fcntl.h>
#include <sys/types.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <string_view>

namespace stalklab::files {

// Flushes a folder's entries (a rename in it) to the disk. File systems that cannot sync a folder (EINVAL) are
// left alone: there the rename is as durable as the system makes it.
inline void sync_directory(const std::filesystem::path& dir) {
  const std::string d = dir.empty() ? std::string(".") : dir.string();
  const int fd = ::open(d.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0 && err != EINVAL && err != EROFS)
    throw std::runtime_error("cannot flush the folder '" + d + "' to the disk: " + std::strerror(err));
}

// Writes `content` to `path` through `path.tmp.PID`: written, fsync'ed, renamed, the folder fsync'ed. Throws
// std::runtime_error naming the file and the system's reason; the temporary file is removed on failure.
inline void write_file_atomic(const std::filesystem::path& path, std::string_view content) {
  const std::string tmp = path.string() + ".tmp." + std::to_string(::getpid());
  auto fail = [&](const std::string& what, int err) {
    ::unlink(tmp.c_str());
    throw std::runtime_error(what + ": " + std::strerror(err));
  };
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail("cannot write '" + tmp + "'", errno);
  std::size_t done = 0;
  while (done < content.size()) {
    const ssize_t n = ::write(fd, content.data() + done, content.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = n < 0 ? errno : EIO;
      ::close(fd);
      fail("write failed for '" + tmp + "' (disk full?)", err);
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    fail("cannot flush '" + tmp + "' to the disk", err);
  }
  if (::close(fd) != 0) fail("write failed for '" + tmp + "'", errno);
  if (::rename(tmp.c_str(), path.c_str()) != 0)
    fail("cannot move '" + tmp + "' to '" + path.string() + "'", errno);
  sync_directory(path.parent_path());
}

// The whole file as bytes; throws std::runtime_error naming it when it cannot be read.
inline std::string read_file_bytes(const std::filesystem::path& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("cannot read '" + path.string() + "'");
  std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (f.bad()) throw std::runtime_error("read failed for '" + path.string() + "'");
  return bytes;
}

}  // namespace stalklab::files
