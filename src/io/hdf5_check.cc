// The isolated structure check of HDF5 files (hdf5.h, CheckFileIsolated).
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <new>
#include <set>

#include "io/hdf5.h"
#include "util/error.h"
#include "util/log.h"
#include "util/strings.h"

// Under a sanitizer, a report in the child would run the fuzzer's or the sanitizer's death callback; the child
// replaces it so that a libhdf5 crash it isolates ends only the child. Absent (null) in normal builds.
extern "C" void __sanitizer_set_death_callback(void (*callback)(void)) __attribute__((weak));

namespace vpr::h5 {
namespace {

constexpr uint64_t kSmallFile = uint64_t{16} << 20;  // below: values are read too, and no marker is kept
constexpr int kChildError = 2, kChildCrashed = 3;
bool in_check_child = false;

struct Stamp {
  std::string key;  // canonical path, size, mtime, inode
  uint64_t size = 0;
};

Stamp StampOf(const fs::path& path) {
  struct stat st {};
  if (stat(path.c_str(), &st) != 0) ThrowInput("cannot stat '{}': {}", path.string(), std::strerror(errno));
  std::error_code ec;
  const fs::path canon = fs::weakly_canonical(path, ec);
  Stamp s;
  s.size = static_cast<uint64_t>(st.st_size);
  s.key = fmt::format("{}|{}|{}.{:09}|{}:{}", ec ? path.string() : canon.string(), s.size, st.st_mtim.tv_sec,
                      st.st_mtim.tv_nsec, st.st_dev, st.st_ino);
  return s;
}

fs::path MarkerDir() {
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return fs::path(x) / "vprbench" / "h5-checked";
  if (const char* h = std::getenv("HOME"); h && *h) return fs::path(h) / ".cache" / "vprbench" / "h5-checked";
  return {};
}

bool HasMarker(const Stamp& s) {
  const fs::path dir = MarkerDir();
  std::error_code ec;
  return !dir.empty() && fs::exists(dir / HexKey(s.key), ec);
}

void WriteMarker(const Stamp& s) {
  const fs::path dir = MarkerDir();
  if (dir.empty()) return;
  try {
    EnsureDir(dir);
    WriteFileAtomic(dir / HexKey(s.key), s.key + "\n");
  } catch (const std::exception& e) {
    LogDebug("cannot keep the HDF5 check marker in {}: {}", dir.string(), e.what());
  }
}

double TimeoutSeconds(uint64_t size) {
  if (const char* t = std::getenv("VPRBENCH_H5_CHECK_TIMEOUT"); t && *t) return ParseDouble(t, "VPRBENCH_H5_CHECK_TIMEOUT");
  return 120.0 + 30.0 * static_cast<double>(size) / double(uint64_t{1} << 30);
}

void ChildDied() { _exit(kChildCrashed); }

[[noreturn]] void RunChild(const fs::path& path, bool read_values, int fd) {
  in_check_child = true;
  // The parent forked holding Lock() (so that libhdf5 was idle); in the child the mutex still names the parent's
  // thread as its owner and would never unlock. A fresh one takes its place (the child never unwinds).
  new (&Lock()) std::recursive_mutex();
  if (__sanitizer_set_death_callback) __sanitizer_set_death_callback(ChildDied);
  for (int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT}) signal(sig, SIG_DFL);
  int code = 0;
  std::string msg;
  try {
    WalkFile(path, read_values);
  } catch (const std::exception& e) {
    msg = e.what();
    code = kChildError;
  } catch (...) {
    msg = "unknown error";
    code = kChildError;
  }
  for (size_t done = 0; done < msg.size();) {
    const ssize_t n = write(fd, msg.data() + done, msg.size() - done);
    if (n <= 0) break;
    done += static_cast<size_t>(n);
  }
  _exit(code);  // no atexit handlers: HDF5 must not flush or close what the parent has open
}

// Reads the child's message until it closes the pipe or the deadline passes; false on timeout.
bool ReadUntilClosed(int fd, double seconds, std::string& msg) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  char buf[4096];
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return false;
    pollfd p{fd, POLLIN, 0};
    const int r = poll(&p, 1, static_cast<int>(std::min<int64_t>(left.count(), 1000)));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) continue;
    const ssize_t n = read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return true;
    msg.append(buf, static_cast<size_t>(n));
  }
}

void RunCheck(const fs::path& path, const Stamp& stamp) {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) Throw("cannot check '{}': pipe: {}", path.string(), std::strerror(errno));
  const bool read_values = stamp.size < kSmallFile;
  const pid_t pid = fork();
  if (pid < 0) {
    close(fds[0]);
    close(fds[1]);
    Throw("cannot check '{}': fork: {}", path.string(), std::strerror(errno));
  }
  if (pid == 0) {
    close(fds[0]);
    RunChild(path, read_values, fds[1]);
  }
  close(fds[1]);
  std::string msg;
  const double timeout = TimeoutSeconds(stamp.size);
  const bool finished = ReadUntilClosed(fds[0], timeout, msg);
  close(fds[0]);
  if (!finished) kill(pid, SIGKILL);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  const std::string what = fmt::format("HDF5 file '{}' ({})", path.string(), FormatBytes(double(stamp.size)));
  if (!finished)
    ThrowInput("{} is corrupt: libhdf5 did not finish reading its structure within {:.0f} s (a hang) in the "
               "check process; vprbench did not use it (VPRBENCH_H5_CHECK_TIMEOUT sets the limit)", what, timeout);
  if (WIFSIGNALED(status))
    ThrowInput("{} is corrupt: libhdf5 crashed ({}) reading its structure in the check process; vprbench did not "
               "use it", what, strsignal(WTERMSIG(status)));
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (code == kChildError) throw InputError(msg);
  if (code != 0)
    ThrowInput("{} is corrupt: reading its structure ended the check process (exit code {}, e.g. a sanitizer report "
               "inside libhdf5); vprbench did not use it", what, code);
}

}  // namespace

void WalkFile(const fs::path& path, bool read_values) {
  const File f = File::OpenRead(path);
  for (const std::string& d : f.AllDatasets()) {
    const DatasetInfo info = f.Info(d);  // checks the declared shape against the stored bytes
    if (!read_values || info.num_elements() == 0) continue;
    switch (info.type_class) {
      case TypeClass::kInteger:
      case TypeClass::kFloat: (void)f.ReadDoubles(d); break;
      case TypeClass::kEnum:
      case TypeClass::kBitfield:
        if (info.type_size == 1) (void)f.ReadBools(d);
        break;
      case TypeClass::kString: (void)f.ReadStrings(d); break;
      default: break;
    }
  }
}

void CheckFileIsolated(const fs::path& path) {
  if (in_check_child) return;
  std::lock_guard<std::recursive_mutex> lock(Lock());
  static std::set<std::string> passed;  // stamps checked by this process
  const Stamp stamp = StampOf(path);
  if (passed.count(stamp.key)) return;
  const bool big = stamp.size >= kSmallFile;
  if (big && HasMarker(stamp)) {
    passed.insert(stamp.key);
    return;
  }
  if (big)
    LogInfo("checking the structure of {} ({}) in a separate process (once per machine)", path.string(),
            FormatBytes(double(stamp.size)));
  RunCheck(path, stamp);
  passed.insert(stamp.key);
  if (big) WriteMarker(stamp);
}

}  // namespace vpr::h5
