#include "experiment/seal.h"

#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <mutex>
#include <vector>

#include "util/error.h"
#include "util/log.h"

namespace vpr {
namespace {

constexpr char kSealMagic[8] = {'V', 'P', 'R', 'S', 'E', 'A', 'L', '1'};

// The fixed part of the header; kind and identity follow it, then the payload. The checksum covers everything
// after itself: kind, identity and payload.
struct SealHeader {
  char magic[8];
  uint32_t kind_bytes, identity_bytes;
  uint64_t payload_bytes, checksum;
};

constexpr uint32_t kMaxKind = 256, kMaxIdentity = 4096;
constexpr uint64_t kPrime = 0x9E3779B97F4A7C15ull;

uint64_t Mix(uint64_t h, uint64_t w) {
  h ^= w;
  h *= kPrime;
  return h ^ (h >> 29);  // both steps are bijections of h: a changed word always changes the lane
}

struct Hasher {
  uint64_t lane[4] = {1, 2, 3, 4};
  uint64_t length = 0;
  void Add(std::string_view s) {
    // Words are taken per call, so Add(a) + Add(b) differs from Add(a + b) only in alignment; callers always
    // split the same way.
    size_t i = 0;
    for (; i + 32 <= s.size(); i += 32)
      for (int l = 0; l < 4; ++l) {
        uint64_t w;
        std::memcpy(&w, s.data() + i + 8 * l, 8);
        lane[l] = Mix(lane[l], w);
      }
    for (int l = 0; i < s.size(); ++l) {
      uint64_t w = 0;
      const size_t n = std::min<size_t>(8, s.size() - i);
      std::memcpy(&w, s.data() + i, n);
      lane[l % 4] = Mix(lane[l % 4], w ^ (static_cast<uint64_t>(n) << 56));
      i += n;
    }
    length += s.size();
  }
  uint64_t Finish() const {
    uint64_t h = Mix(0, length);
    for (uint64_t l : lane) h = Mix(h, l);
    return h;
  }
};

uint64_t SealChecksum(std::string_view kind, std::string_view identity, std::string_view payload) {
  Hasher h;
  h.Add(kind);
  h.Add(identity);
  h.Add(payload);
  return h.Finish();
}

std::string Shorten(std::string_view s) {
  return s.size() <= 80 ? std::string(s) : std::string(s.substr(0, 60)) + "..." + std::string(s.substr(s.size() - 17));
}

bool FileSize(const fs::path& file, uint64_t* size) {
  std::error_code ec;
  *size = fs::file_size(file, ec);
  return !ec;
}

std::mutex g_reports_mutex;
std::vector<std::string> g_reports;

}  // namespace

void ReportUnusableArtefact(const fs::path& file, const std::string& problem, bool warning) {
  const std::string line = fmt::format("artefact '{}' is {}: not used, recomputing it", file.string(), problem);
  std::lock_guard<std::mutex> lock(g_reports_mutex);
  g_reports.push_back(line);
  if (GetLogLevel() >= (warning ? LogLevel::kWarn : LogLevel::kInfo))
    std::fprintf(stderr, "%s%s\n", warning ? "warning: " : "", line.c_str());
}

std::vector<std::string> TakeArtefactReports() {
  std::lock_guard<std::mutex> lock(g_reports_mutex);
  std::vector<std::string> out;
  out.swap(g_reports);
  return out;
}

uint64_t Checksum64(std::string_view bytes) {
  Hasher h;
  h.Add(bytes);
  return h.Finish();
}

std::string ArtefactIdentity(const fs::path& file) {
  return file.parent_path().filename().string() + "/" + file.filename().string();
}

void WriteSealedArtefact(const fs::path& file, std::string_view kind, std::string_view identity,
                         std::string_view payload) {
  VPR_CHECK(kind.size() <= kMaxKind && identity.size() <= kMaxIdentity, "artefact '{}': kind/identity too long", file.string());
  SealHeader h{};
  std::memcpy(h.magic, kSealMagic, sizeof(kSealMagic));
  h.kind_bytes = static_cast<uint32_t>(kind.size());
  h.identity_bytes = static_cast<uint32_t>(identity.size());
  h.payload_bytes = payload.size();
  h.checksum = SealChecksum(kind, identity, payload);
  std::string bytes;
  bytes.reserve(sizeof(h) + kind.size() + identity.size() + payload.size());
  bytes.append(reinterpret_cast<const char*>(&h), sizeof(h));
  bytes.append(kind);
  bytes.append(identity);
  bytes.append(payload);
  WriteFileAtomic(file, bytes);
}

std::string SealProblem(std::string_view bytes, std::string_view kind, std::string_view identity, uint64_t file_size,
                        bool check_payload) {
  SealHeader h{};
  if (bytes.size() < sizeof(h)) return fmt::format("truncated ({} bytes, shorter than a seal)", file_size);
  std::memcpy(&h, bytes.data(), sizeof(h));
  if (std::memcmp(h.magic, kSealMagic, sizeof(kSealMagic)) != 0) return "not a sealed vprbench artefact (no seal)";
  const uint64_t head = sizeof(h) + uint64_t{h.kind_bytes} + h.identity_bytes;
  if (h.kind_bytes > kMaxKind || h.identity_bytes > kMaxIdentity)
    return fmt::format("corrupt (its seal declares kind/identity lengths {}/{})", h.kind_bytes, h.identity_bytes);
  if (bytes.size() < head)
    return fmt::format("truncated or extended ({} bytes; its seal declares {})", file_size, head + h.payload_bytes);
  const std::string_view k = bytes.substr(sizeof(h), h.kind_bytes), id = bytes.substr(sizeof(h) + h.kind_bytes, h.identity_bytes);
  if (file_size != head + h.payload_bytes)
    return fmt::format("truncated or extended ({} bytes; its seal declares {})", file_size, head + h.payload_bytes);
  if (check_payload && SealChecksum(k, id, bytes.substr(head)) != h.checksum)
    return "corrupt (checksum mismatch)";
  if (k != kind) return fmt::format("foreign (a '{}' artefact where a '{}' was expected)", Shorten(k), kind);
  if (id != identity)
    return fmt::format("foreign (computed from other inputs: '{}', expected '{}')", Shorten(id), Shorten(identity));
  return "";
}

std::optional<std::string> ReadSealedArtefact(const fs::path& file, std::string_view kind, std::string_view identity) {
  uint64_t size = 0;
  if (!FileSize(file, &size)) return std::nullopt;
  std::string bytes = ReadFile(file);
  const std::string problem = SealProblem(bytes, kind, identity, bytes.size());
  if (!problem.empty()) {
    ReportUnusableArtefact(file, problem);
    return std::nullopt;
  }
  SealHeader h{};
  std::memcpy(&h, bytes.data(), sizeof(h));
  bytes.erase(0, sizeof(h) + h.kind_bytes + h.identity_bytes);
  return bytes;
}

std::optional<std::string> PeekSealedArtefact(const fs::path& file, std::string_view kind, std::string_view identity,
                                              size_t payload_bytes) {
  uint64_t size = 0;
  if (!FileSize(file, &size)) return std::nullopt;
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return std::nullopt;
  std::string head(static_cast<size_t>(std::min<uint64_t>(size, sizeof(SealHeader) + kMaxKind + kMaxIdentity + payload_bytes)), '\0');
  const ssize_t n = ::pread(fd, head.data(), head.size(), 0);
  ::close(fd);
  head.resize(n > 0 ? static_cast<size_t>(n) : 0);
  const std::string problem = SealProblem(head, kind, identity, size, false);
  if (!problem.empty()) {
    ReportUnusableArtefact(file, problem);
    return std::nullopt;
  }
  SealHeader h{};
  std::memcpy(&h, head.data(), sizeof(h));
  return head.substr(sizeof(h) + h.kind_bytes + h.identity_bytes, payload_bytes);
}

namespace {
std::string SideSealPayload(uint64_t size, uint64_t checksum) { return fmt::format("{} {:016x}", size, checksum); }
fs::path SealPath(const fs::path& file) { return file.string() + ".seal"; }
}  // namespace

void SealFile(const fs::path& file, std::string_view kind, std::string_view identity) {
  const std::string bytes = ReadFile(file);
  WriteSealedArtefact(SealPath(file), kind, identity, SideSealPayload(bytes.size(), Checksum64(bytes)));
}

bool UsableSealedFile(const fs::path& file, std::string_view kind, std::string_view identity) {
  uint64_t size = 0;
  if (!FileSize(file, &size)) return false;
  const std::optional<std::string> seal = ReadSealedArtefact(SealPath(file), kind, identity);
  if (!seal) {
    // No seal: its writer was stopped between the file and its seal (an expected state after a kill).
    if (!FileSize(SealPath(file), &size))
      ReportUnusableArtefact(file, fmt::format("without its seal '{}' (its writer was interrupted)", SealPath(file).string()), false);
    return false;
  }
  const std::string bytes = ReadFile(file);
  if (*seal != SideSealPayload(bytes.size(), Checksum64(bytes))) {
    ReportUnusableArtefact(file, bytes.size() != size ? std::string("changing while read")
                                 : fmt::format("truncated or corrupt (size and checksum differ from its seal '{}': {})",
                                               SealPath(file).string(), *seal));
    return false;
  }
  return true;
}

namespace {
constexpr std::string_view kResultSeal = ",\n \"seal\": \"vprbench-result-v1 ";
}

void WriteSealedResult(const fs::path& file, const nlohmann::ordered_json& result) {
  nlohmann::ordered_json j = result;
  j.erase("seal");
  std::string text = j.dump(1);  // "{\n ...\n}"
  VPR_CHECK(text.size() >= 2 && text.back() == '}', "unexpected JSON text for '{}'", file.string());
  text.resize(text.size() - 2);  // drop "\n}"
  text += fmt::format("{}{:016x}\"\n}}\n", kResultSeal, Checksum64(text));
  WriteFileAtomic(file, text);
}

std::optional<nlohmann::ordered_json> ReadSealedResult(const fs::path& file, const std::string& run_id) {
  uint64_t size = 0;
  if (!FileSize(file, &size)) return std::nullopt;
  const std::string text = ReadFile(file);
  std::string problem;
  const size_t at = text.rfind(kResultSeal);
  nlohmann::ordered_json j;
  if (at == std::string::npos) {
    problem = "not sealed (truncated, or written by another program)";
  } else {
    const std::string_view sum = std::string_view(text).substr(at + kResultSeal.size());
    if (sum.size() < 16 || sum.substr(0, 16) != fmt::format("{:016x}", Checksum64(std::string_view(text).substr(0, at))))
      problem = "corrupt (checksum mismatch)";
  }
  if (problem.empty()) {
    try {
      j = nlohmann::ordered_json::parse(text);
    } catch (const std::exception& e) {
      problem = fmt::format("not valid JSON ({})", e.what());
    }
  }
  if (!problem.empty()) {
    ReportUnusableArtefact(file, problem);
    return std::nullopt;
  }
  if (!run_id.empty() && j.value("run_id", "") != run_id) {
    ReportUnusableArtefact(file, fmt::format("a result of another configuration or other data (run_id {}, now {})",
                                             j.value("run_id", "none"), run_id), false);
    return std::nullopt;
  }
  return j;
}

}  // namespace vpr
