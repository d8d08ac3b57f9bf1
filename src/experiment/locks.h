// Advisory locks on files of the work directory, so that concurrent pieces of a sharded run (experiment/shard.h)
// never compute or write the same artefact at once. They are open-file-description fcntl locks: released by the
// kernel when the holder exits or is killed (no stale locks after a crash), and forwarded to the server on NFS,
// the usual shared file system of a cluster.
#pragma once

#include <optional>
#include <string>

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

}  // namespace vpr
