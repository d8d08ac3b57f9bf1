// Advisory locks on files of the work directory, so that concurrent pieces of a sharded run (experiment/shard.h)
// never compute or write the same artefact at once. They are open-file-description fcntl locks: released by the
// kernel when the holder exits or is killed (no stale locks after a crash), and forwarded to the server on NFS,
// the usual shared file system of a cluster.
#pragma once

#include <optional>
#include <string>

#include "util/error.h"
#include "util/fs.h"

namespace vpr {

class FileLock {
 public:
  enum class Mode { kShared, kExclusive };
  // Non-blocking: the lock, or nullopt when another process holds a conflicting one. Creates the file (and its
  // folder); an exclusive holder writes "host pid" into it for messages about who holds it.
  static std::optional<FileLock> TryAcquire(const fs::path& file, Mode mode = Mode::kExclusive);
  // Blocking: waits as long as needed.
  static FileLock Acquire(const fs::path& file, Mode mode = Mode::kExclusive);
  // Whether some process holds a lock on `file` that conflicts with an exclusive one (a probe, immediately stale).
  static bool IsLocked(const fs::path& file);
  // "host pid" of the last exclusive holder, or "" (for messages).
  static std::string Holder(const fs::path& file);

  FileLock(FileLock&& o) noexcept;
  FileLock& operator=(FileLock&& o) noexcept;
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;
  ~FileLock();
  void Release();
  const fs::path& path() const { return path_; }

 private:
  FileLock(fs::path path, int fd) : path_(std::move(path)), fd_(fd) {}
  fs::path path_;
  int fd_ = -1;
};

// The output folder's run lock: flock(2) on <out>/.vprbench-run.lock. A plain `vprbench run` (run file or
// experiment) holds it exclusively and notes its pid, host, start time and command in the file; the pieces of a
// sharded run (--shard) share the folder by design and hold it shared (their units have their own FileLocks).
// The kernel releases it when the holder exits or is killed, so a crashed run leaves no stale lock.
class RunLockedError : public Error {
 public:
  explicit RunLockedError(const std::string& what) : Error(what) {}
};
inline constexpr int kRunLockedExitCode = 75;  // EX_TEMPFAIL: try again when the other run has finished

class RunLock {
 public:
  enum class Mode { kShared, kExclusive };
  // Non-blocking: throws RunLockedError naming the folder, the holder and the lock file when another run holds
  // a conflicting lock. `command` is noted for the messages of others (exclusive holders only).
  static RunLock Acquire(const fs::path& out_dir, Mode mode, const std::string& command);
  static fs::path File(const fs::path& out_dir) { return out_dir / ".vprbench-run.lock"; }
  // "pid P on host H since T (command)" of the exclusive holder, as noted in the lock file.
  static std::string Holder(const fs::path& out_dir);

  RunLock(RunLock&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
  RunLock(const RunLock&) = delete;
  RunLock& operator=(const RunLock&) = delete;
  RunLock& operator=(RunLock&&) = delete;
  ~RunLock();

 private:
  explicit RunLock(int fd) : fd_(fd) {}
  int fd_ = -1;
};

}  // namespace vpr
