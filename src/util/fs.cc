#include "util/fs.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <random>

#include "util/error.h"

namespace vpr {

std::string ReadFile(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) ThrowInput("cannot open '{}': {}", path.string(), std::strerror(errno));
  // One buffer sized from the file, filled by read(2): large pickles and artefacts load at disk speed.
  // It grows in 64 KiB steps if the file is longer than it was when opened (or is a pipe or device, whose
  // size says nothing). lseek on a folder reports an absurd size, so a folder is refused first.
  struct stat st {};
  if (::fstat(fd, &st) != 0 || S_ISDIR(st.st_mode)) {
    const int e = S_ISDIR(st.st_mode) ? EISDIR : errno;
    ::close(fd);
    ThrowInput("cannot read '{}': {}", path.string(), std::strerror(e));
  }
  const off_t size = S_ISREG(st.st_mode) ? st.st_size : 0;
  std::string out(size > 0 ? static_cast<size_t>(size) : 0, '\0');
  size_t done = 0;
  for (;;) {
    if (done == out.size()) out.resize(out.size() + (1 << 16));
    const ssize_t r = ::read(fd, out.data() + done, out.size() - done);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) {
      const int e = errno;
      ::close(fd);
      ThrowInput("error reading '{}': {}", path.string(), std::strerror(e));
    }
    if (r == 0) break;
    done += static_cast<size_t>(r);
  }
  ::close(fd);
  out.resize(done);
  return out;
}

namespace {
fs::file_status CheckedStatus(const fs::path& path) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec && st.type() != fs::file_type::not_found) ThrowInput("cannot look up '{}': {}", path.string(), ec.message());
  return st;
}
}  // namespace

bool PathExists(const fs::path& path) { return fs::exists(CheckedStatus(path)); }
bool IsDirectory(const fs::path& path) { return fs::is_directory(CheckedStatus(path)); }

void EnsureDir(const fs::path& dir) {
  if (dir.empty()) return;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) Throw("cannot create directory '{}': {}", dir.string(), ec.message());
}

namespace {

// The crash-anywhere test's fault injection (docs/robustness.md): VPRBENCH_FAULT_WRITE=N kills the process with
// SIGKILL right after the N-th atomic write (counted from 1) is in place; N:torn kills it half-way through
// writing the N-th one's temporary file instead. Unset (the normal case): no effect.
struct FaultPlan {
  long long at = 0;
  bool torn = false;
};
const FaultPlan& Fault() {
  static const FaultPlan plan = [] {
    FaultPlan p;
    if (const char* v = std::getenv("VPRBENCH_FAULT_WRITE"); v && *v) {
      p.at = std::atoll(v);
      p.torn = std::string_view(v).find(":torn") != std::string_view::npos;
    }
    return p;
  }();
  return plan;
}
std::atomic<long long> g_writes{0};

// Out of space or over the file size limit: the message says what to do.
std::string WriteErrorHint(int e) {
  if (e == ENOSPC || e == EDQUOT || e == EFBIG)
    return "; the disk is full or a size limit applies (quota, ulimit -f): finished work is kept, free some space and "
           "run the same command again to resume";
  return "";
}

}  // namespace

void WriteFileAtomic(const fs::path& path, std::string_view bytes) {
  EnsureDir(path.parent_path());
  const bool fault = Fault().at > 0 && ++g_writes == Fault().at;
  if (fault && Fault().torn) bytes = bytes.substr(0, bytes.size() / 2);
  std::random_device rd;
  const fs::path tmp = path.string() + fmt::format(".tmp{:08x}", rd());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) Throw("cannot create '{}': {}", tmp.string(), std::strerror(errno));
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t w = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (w < 0) {
      if (errno == EINTR) continue;
      const int e = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      Throw("cannot write '{}' (at byte {} of {}, into its temporary '{}'): {}{}", path.string(), done, bytes.size(),
            tmp.filename().string(), std::strerror(e), WriteErrorHint(e));
    }
    done += static_cast<size_t>(w);
  }
  if (fault && Fault().torn) ::raise(SIGKILL);
  // fsync before rename: after a crash the file is either absent or complete.
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const int e = errno;
    ::unlink(tmp.c_str());
    Throw("cannot write '{}' (flushing its temporary '{}'): {}{}", path.string(), tmp.filename().string(),
          std::strerror(e), WriteErrorHint(e));
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    ::unlink(tmp.c_str());
    Throw("cannot rename '{}' to '{}': {}", tmp.string(), path.string(), ec.message());
  }
  if (fault) ::raise(SIGKILL);
}

uint64_t Fnv1a64(std::string_view s) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

std::string HexKey(std::string_view s) { return fmt::format("{:016x}", Fnv1a64(s)); }

}  // namespace vpr
