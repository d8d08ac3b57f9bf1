#include "experiment/artifacts.h"

#include <cstring>
#include <regex>

#include "experiment/seal.h"
#include "util/error.h"
#include "util/log.h"

namespace vpr {

void SplitDescriptors::Append(const float* rows, int64_t n) {
  data.insert(data.end(), rows, rows + n * dim);
  offsets.push_back(offsets.back() + n);
}

std::vector<int64_t> SplitDescriptors::ImageOfSegment() const {
  std::vector<int64_t> out(static_cast<size_t>(segments()));
  for (int64_t i = 0; i < images(); ++i)
    for (int64_t s = offsets[i]; s < offsets[i + 1]; ++s) out[s] = i;
  return out;
}

namespace {

constexpr char kMagic[8] = {'V', 'P', 'R', 'D', 'E', 'S', 'C', '1'};
constexpr const char* kPartKind = "descriptor-part";

struct PartHeader {
  char magic[8];
  int64_t first_image, num_images, num_rows, dim;
};

std::string PartName(const std::string& prefix, int64_t first_image) {
  return fmt::format("{}-{:09d}.bin", prefix, first_image);
}

}  // namespace

DescriptorPartWriter::DescriptorPartWriter(fs::path dir, std::string prefix, int dim, int64_t first_image,
                                           int64_t part_bytes)
    : dir_(std::move(dir)), prefix_(std::move(prefix)), dim_(dim), next_image_(first_image), part_bytes_(part_bytes) {
  pending_.dim = dim;
}

void DescriptorPartWriter::Add(const float* rows, int64_t n) { pending_.Append(rows, n); }

bool DescriptorPartWriter::Full() const {
  return static_cast<int64_t>(pending_.data.size() * sizeof(float)) >= part_bytes_;
}

void DescriptorPartWriter::FlushIfFull() {
  if (Full()) Flush();
}

void DescriptorPartWriter::Flush() {
  if (pending_.images() == 0) return;
  PartHeader h{};
  std::memcpy(h.magic, kMagic, sizeof(kMagic));
  h.first_image = next_image_;
  h.num_images = pending_.images();
  h.num_rows = pending_.segments();
  h.dim = dim_;
  std::string bytes(sizeof(h), '\0');
  std::memcpy(bytes.data(), &h, sizeof(h));
  bytes.append(reinterpret_cast<const char*>(pending_.offsets.data()), pending_.offsets.size() * sizeof(int64_t));
  bytes.append(reinterpret_cast<const char*>(pending_.data.data()), pending_.data.size() * sizeof(float));
  const fs::path file = dir_ / PartName(prefix_, next_image_);
  WriteSealedArtefact(file, kPartKind, ArtefactIdentity(file), bytes);
  next_image_ += h.num_images;
  pending_ = SplitDescriptors();
  pending_.dim = dim_;
}

namespace {

// Reads and checks the header of the part starting at `first`; false (with a warning when the file exists but is
// unusable) if there is no complete part there.
bool ReadPartHeader(const fs::path& p, int64_t first, int64_t max_images, int dim, PartHeader* h, uint64_t* file_size) {
  std::error_code ec;
  const uint64_t size = fs::file_size(p, ec);
  if (ec) return false;
  const std::optional<std::string> head = PeekSealedArtefact(p, kPartKind, ArtefactIdentity(p), sizeof(PartHeader));
  if (!head) return false;  // reported by the seal check
  bool ok = head->size() == sizeof(PartHeader);
  if (ok) std::memcpy(h, head->data(), sizeof(PartHeader));
  ok = ok && std::memcmp(h->magic, kMagic, sizeof(kMagic)) == 0 && h->first_image == first && h->num_images > 0 &&
       (dim <= 0 || h->dim == dim) && h->dim > 0 && h->num_rows >= 0 && first + h->num_images <= max_images;
  if (!ok) ReportUnusableArtefact(p, "a descriptor part whose header does not fit");
  *file_size = size;
  return ok;
}

}  // namespace

int64_t LoadDescriptorParts(const fs::path& dir, const std::string& prefix, int dim, int64_t max_images,
                            SplitDescriptors* out) {
  out->dim = dim;
  return LoadDescriptorPartsFrom(dir, prefix, dim, 0, max_images, max_images, out);
}

int64_t LoadDescriptorPartsFrom(const fs::path& dir, const std::string& prefix, int dim, int64_t first, int64_t stop,
                                int64_t max_images, SplitDescriptors* out) {
  int64_t next = first;
  while (next < stop) {
    const fs::path p = dir / PartName(prefix, next);
    std::error_code ec;
    if (!fs::exists(p, ec)) break;
    const std::optional<std::string> sealed = ReadSealedArtefact(p, kPartKind, ArtefactIdentity(p));
    if (!sealed) break;  // reported by the seal check
    const std::string& bytes = *sealed;
    PartHeader h{};
    bool ok = bytes.size() >= sizeof(h);
    if (ok) {
      std::memcpy(&h, bytes.data(), sizeof(h));
      ok = std::memcmp(h.magic, kMagic, sizeof(kMagic)) == 0 && h.first_image == next && h.dim == dim &&
           h.num_images > 0 && next + h.num_images <= max_images &&
           bytes.size() == sizeof(h) + (h.num_images + 1) * sizeof(int64_t) + h.num_rows * dim * sizeof(float);
    }
    if (!ok) {
      ReportUnusableArtefact(p, fmt::format("a descriptor part whose header does not fit (image {}, dim {})", next, dim));
      break;
    }
    std::vector<int64_t> offs(h.num_images + 1);
    std::memcpy(offs.data(), bytes.data() + sizeof(h), offs.size() * sizeof(int64_t));
    bool offsets_ok = offs.front() == 0 && offs.back() == h.num_rows;
    for (size_t i = 1; i < offs.size() && offsets_ok; ++i) offsets_ok = offs[i] >= offs[i - 1];
    if (!offsets_ok) {
      ReportUnusableArtefact(p, "a descriptor part with bad offsets");
      break;
    }
    const float* rows = reinterpret_cast<const float*>(bytes.data() + sizeof(h) + offs.size() * sizeof(int64_t));
    for (int64_t i = 0; i < h.num_images; ++i) out->Append(rows + offs[i] * dim, offs[i + 1] - offs[i]);
    next += h.num_images;
  }
  return next;
}

int64_t NextPartStart(const fs::path& dir, const std::string& prefix, int64_t after, int64_t limit) {
  int64_t best = limit;
  std::error_code ec;
  const std::regex name(prefix + "-([0-9]{9})\\.bin");
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    std::smatch m;
    const std::string f = e.path().filename().string();
    if (!std::regex_match(f, m, name)) continue;
    const int64_t s = std::stoll(m[1].str());
    if (s > after && s < best) best = s;
  }
  return best;
}

bool DescriptorPartsCover(const fs::path& dir, const std::string& prefix, int64_t begin, int64_t end,
                          int64_t max_images) {
  int64_t next = begin;
  while (next < end) {
    PartHeader h{};
    uint64_t size = 0;
    const fs::path p = dir / PartName(prefix, next);
    std::error_code ec;
    if (!fs::exists(p, ec) || !ReadPartHeader(p, next, max_images, 0, &h, &size)) return false;
    next += h.num_images;
  }
  return true;
}

namespace {
constexpr char kMatchMagic[8] = {'V', 'P', 'R', 'M', 'A', 'T', 'C', '1'};
constexpr const char* kMatchKind = "matches";
}

void SaveMatches(const fs::path& path, int64_t rows, int k, const std::vector<int64_t>& labels,
                 const std::vector<float>& distances) {
  std::string bytes(kMatchMagic, sizeof(kMatchMagic));
  const int64_t hdr[2] = {rows, k};
  bytes.append(reinterpret_cast<const char*>(hdr), sizeof(hdr));
  bytes.append(reinterpret_cast<const char*>(labels.data()), labels.size() * sizeof(int64_t));
  bytes.append(reinterpret_cast<const char*>(distances.data()), distances.size() * sizeof(float));
  WriteSealedArtefact(path, kMatchKind, ArtefactIdentity(path), bytes);
}

bool LoadMatches(const fs::path& path, int64_t rows, int k, std::vector<int64_t>* labels, std::vector<float>* distances) {
  const std::optional<std::string> sealed = ReadSealedArtefact(path, kMatchKind, ArtefactIdentity(path));
  if (!sealed) return false;  // absent, or reported by the seal check
  const std::string& bytes = *sealed;
  const size_t n = static_cast<size_t>(rows) * k;
  int64_t hdr[2] = {-1, -1};
  if (bytes.size() >= 24) std::memcpy(hdr, bytes.data() + 8, sizeof(hdr));
  if (bytes.size() != 8 + 16 + n * (sizeof(int64_t) + sizeof(float)) || std::memcmp(bytes.data(), kMatchMagic, 8) != 0 ||
      hdr[0] != rows || hdr[1] != k) {
    ReportUnusableArtefact(path, fmt::format("matches of {} x {}, expected {} x {}", hdr[0], hdr[1], rows, k));
    return false;
  }
  labels->resize(n);
  distances->resize(n);
  std::memcpy(labels->data(), bytes.data() + 24, n * sizeof(int64_t));
  std::memcpy(distances->data(), bytes.data() + 24 + n * sizeof(int64_t), n * sizeof(float));
  return true;
}

}  // namespace vpr
