#include "experiment/locks.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>

#include "util/error.h"

namespace vpr {
namespace {

int OpenLockFile(const fs::path& file) {
  EnsureDir(file.parent_path());
  const int fd = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) Throw("cannot open the lock file '{}': {}", file.string(), std::strerror(errno));
  return fd;
}

// F_OFD_SETLK(W) on the whole file. Returns false when another holder conflicts (non-blocking case).
bool Lock(int fd, FileLock::Mode mode, bool wait, const fs::path& file) {
  struct flock fl {};
  fl.l_type = mode == FileLock::Mode::kShared ? F_RDLCK : F_WRLCK;
  fl.l_whence = SEEK_SET;
  fl.l_start = 0;
  fl.l_len = 0;
  for (;;) {
    if (::fcntl(fd, wait ? F_OFD_SETLKW : F_OFD_SETLK, &fl) == 0) return true;
    if (errno == EINTR) continue;
    if (!wait && (errno == EAGAIN || errno == EACCES)) return false;
    Throw("cannot lock '{}': {}", file.string(), std::strerror(errno));
  }
}

void WriteHolder(int fd) {
  char host[256] = {};
  ::gethostname(host, sizeof(host) - 1);
  const std::string s = fmt::format("{} {}\n", host, ::getpid());
  if (::ftruncate(fd, 0) == 0) {
    [[maybe_unused]] const ssize_t w = ::pwrite(fd, s.data(), s.size(), 0);  // informational only
  }
}

}  // namespace

std::optional<FileLock> FileLock::TryAcquire(const fs::path& file, Mode mode) {
  const int fd = OpenLockFile(file);
  if (!Lock(fd, mode, false, file)) {
    ::close(fd);
    return std::nullopt;
  }
  if (mode == Mode::kExclusive) WriteHolder(fd);
  return FileLock(file, fd);
}

FileLock FileLock::Acquire(const fs::path& file, Mode mode) {
  const int fd = OpenLockFile(file);
  Lock(fd, mode, true, file);
  if (mode == Mode::kExclusive) WriteHolder(fd);
  return FileLock(file, fd);
}

bool FileLock::IsLocked(const fs::path& file) {
  std::error_code ec;
  if (!fs::exists(file, ec)) return false;
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  struct flock fl {};
  fl.l_type = F_WRLCK;
  fl.l_whence = SEEK_SET;
  const bool locked = ::fcntl(fd, F_OFD_GETLK, &fl) == 0 && fl.l_type != F_UNLCK;
  ::close(fd);
  return locked;
}

std::string FileLock::Holder(const fs::path& file) {
  try {
    std::string s = ReadFile(file);
    while (!s.empty() && (s.back() == '\n' || s.back() == '\0')) s.pop_back();
    return s;
  } catch (const std::exception&) {
    return "";
  }
}

namespace {

bool TryFlock(int fd, int op) {
  for (;;) {
    if (::flock(fd, op | LOCK_NB) == 0) return true;
    if (errno == EINTR) continue;
    return false;
  }
}

std::string HolderNote(const std::string& command) {
  char host[256] = {};
  ::gethostname(host, sizeof(host) - 1);
  const std::time_t now = std::time(nullptr);
  char when[32];
  std::strftime(when, sizeof(when), "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  return fmt::format("pid {} on host {} since {} ({})\n", ::getpid(), host, when, command);
}

}  // namespace

RunLock RunLock::Acquire(const fs::path& out_dir, Mode mode, const std::string& command) {
  const fs::path file = File(out_dir);
  const int fd = OpenLockFile(file);
  if (TryFlock(fd, mode == Mode::kShared ? LOCK_SH : LOCK_EX)) {
    if (mode == Mode::kExclusive && ::ftruncate(fd, 0) == 0) {
      const std::string note = HolderNote(command);
      [[maybe_unused]] const ssize_t w = ::pwrite(fd, note.data(), note.size(), 0);  // informational only
    }
    return RunLock(fd);
  }
  const int e = errno;
  if (e != EWOULDBLOCK) {
    ::close(fd);
    Throw("cannot lock '{}': {}", file.string(), std::strerror(e));
  }
  // Who holds it: shared holders are the pieces of a sharded run, an exclusive one noted itself.
  const bool pieces = mode == Mode::kExclusive && TryFlock(fd, LOCK_SH);
  ::close(fd);
  const std::string note = Holder(out_dir);
  const std::string holder = pieces                      ? std::string("the --shard pieces of a sharded run")
                             : note.rfind("pid ", 0) == 0 ? "another vprbench run: " + note
                                                          : note;
  throw RunLockedError(fmt::format(
      "the output folder '{}' is in use by {}; wait for it to finish or give another --out (lock file '{}')",
      out_dir.string(), holder, file.string()));
}

std::string RunLock::Holder(const fs::path& out_dir) {
  const std::string s = FileLock::Holder(File(out_dir));
  // A note left by a finished run on this host while something else (not a vprbench run) holds the lock.
  int pid = 0;
  char host[256] = {}, noted[256] = {};
  ::gethostname(host, sizeof(host) - 1);
  if (std::sscanf(s.c_str(), "pid %d on host %255s", &pid, noted) == 2 && std::string(noted) == host && pid > 0 &&
      ::kill(pid, 0) != 0 && errno == ESRCH)
    return fmt::format("a process that left no note (the last note, '{}', is from a process that has ended)", s);
  return s.empty() ? std::string("a process that left no note") : s;
}

RunLock::~RunLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the flock
}

FileLock::FileLock(FileLock&& o) noexcept : path_(std::move(o.path_)), fd_(o.fd_) { o.fd_ = -1; }

FileLock& FileLock::operator=(FileLock&& o) noexcept {
  if (this != &o) {
    Release();
    path_ = std::move(o.path_);
    fd_ = o.fd_;
    o.fd_ = -1;
  }
  return *this;
}

FileLock::~FileLock() { Release(); }

void FileLock::Release() {
  if (fd_ >= 0) ::close(fd_);  // closing the description releases its OFD lock
  fd_ = -1;
}

}  // namespace vpr
