#include "experiment/iou_tables.h"

#include <cstring>

#include "experiment/seal.h"
#include "util/error.h"

namespace vpr {
namespace {

// Payload (sealed: experiment/seal.h): magic, first image, images, then per image: n, pairs, n areas (int64),
// pairs (int32 a, int32 b, int64 inter).
constexpr char kMagic[8] = {'V', 'P', 'R', 'I', 'O', 'U', 'T', '2'};
constexpr const char* kIouKind = "iou-tables";

template <typename T>
void Put(std::string& out, T v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof(T));
}

// Reads little pieces of a part, failing (false) at its end.
struct Reader {
  const std::string& bytes;
  size_t pos = 0;
  size_t end;
  template <typename T>
  bool Get(T* v) {
    if (end - pos < sizeof(T)) return false;
    std::memcpy(v, bytes.data() + pos, sizeof(T));
    pos += sizeof(T);
    return true;
  }
};

// The tables of one part, or false when the part is damaged or is not the part of `first`.
bool ParsePart(const std::string& bytes, int64_t first, int64_t max_images, std::vector<IouTable>* tables) {
  if (bytes.size() < sizeof(kMagic) + 2 * sizeof(int64_t) || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0)
    return false;
  Reader r{bytes, sizeof(kMagic), bytes.size()};
  int64_t start = 0, images = 0;
  if (!r.Get(&start) || !r.Get(&images) || start != first || images <= 0 || first + images > max_images) return false;
  for (int64_t i = 0; i < images; ++i) {
    int64_t n = 0, m = 0;
    if (!r.Get(&n) || !r.Get(&m) || n < 0 || m < 0) return false;
    // Sizes are checked against the bytes left before anything is allocated.
    const size_t left = r.end - r.pos;
    if (static_cast<uint64_t>(n) > left / sizeof(int64_t) || static_cast<uint64_t>(m) > left / 16) return false;
    IouTable t;
    t.area.resize(static_cast<size_t>(n));
    for (auto& a : t.area)
      if (!r.Get(&a)) return false;
    t.pairs.resize(static_cast<size_t>(m));
    for (auto& p : t.pairs)
      if (!r.Get(&p.a) || !r.Get(&p.b) || !r.Get(&p.inter) || p.a < 0 || p.b <= p.a || p.b >= n) return false;
    tables->push_back(std::move(t));
  }
  return r.pos == r.end;
}

}  // namespace

std::string IouTablePartName(const std::string& prefix, int64_t first_image) {
  return fmt::format("{}-extra-{:09d}.bin", prefix, first_image);
}

void SaveIouTablePart(const fs::path& dir, const std::string& prefix, int64_t first_image,
                      const std::vector<IouTable>& tables) {
  std::string bytes(kMagic, sizeof(kMagic));
  Put<int64_t>(bytes, first_image);
  Put<int64_t>(bytes, static_cast<int64_t>(tables.size()));
  for (const IouTable& t : tables) {
    Put<int64_t>(bytes, t.size());
    Put<int64_t>(bytes, static_cast<int64_t>(t.pairs.size()));
    for (int64_t a : t.area) Put(bytes, a);
    for (const IouPair& p : t.pairs) {
      Put(bytes, p.a);
      Put(bytes, p.b);
      Put(bytes, p.inter);
    }
  }
  const fs::path file = dir / IouTablePartName(prefix, first_image);
  WriteSealedArtefact(file, kIouKind, ArtefactIdentity(file), bytes);
}

int64_t LoadIouTablesFrom(const fs::path& dir, const std::string& prefix, int64_t first, int64_t stop,
                          int64_t max_images, std::vector<IouTable>* out) {
  int64_t next = first;
  while (next < stop) {
    const fs::path p = dir / IouTablePartName(prefix, next);
    // Absent: nullopt silently; unusable: ReadSealedArtefact has reported why.
    const std::optional<std::string> payload = ReadSealedArtefact(p, kIouKind, ArtefactIdentity(p));
    if (!payload) break;
    std::vector<IouTable> part;
    if (!ParsePart(*payload, next, max_images, &part)) {
      ReportUnusableArtefact(p, "intact but not the IoU tables of its images");
      break;
    }
    next += static_cast<int64_t>(part.size());
    for (auto& t : part) out->push_back(std::move(t));
  }
  return next;
}

SplitDescriptors SelectIouKept(const SplitDescriptors& db, const std::vector<IouTable>& tables, double psi) {
  if (static_cast<int64_t>(tables.size()) != db.images())
    ThrowInput("IoU filter: {} IoU tables for {} database images (artefacts out of step; rerun with --force)",
               tables.size(), db.images());
  SplitDescriptors out;
  out.dim = db.dim;
  std::vector<float> rows;
  for (int64_t i = 0; i < db.images(); ++i) {
    const int64_t begin = db.offsets[i], n = db.offsets[i + 1] - begin;
    if (tables[i].size() != n)
      ThrowInput("IoU filter: database image {} has {} descriptor rows but its IoU table has {} regions (artefacts "
                 "out of step; rerun with --force)", i, n, tables[i].size());
    const std::vector<int> kept = IouFilterKept(tables[i], psi);
    rows.resize(kept.size() * static_cast<size_t>(db.dim));
    for (size_t k = 0; k < kept.size(); ++k)
      std::memcpy(rows.data() + k * db.dim, db.data.data() + (begin + kept[k]) * db.dim, db.dim * sizeof(float));
    out.Append(rows.data(), static_cast<int64_t>(kept.size()));
  }
  return out;
}

void TruncateImages(SplitDescriptors* d, int64_t images) {
  if (images >= d->images()) return;
  d->offsets.resize(static_cast<size_t>(images) + 1);
  d->data.resize(static_cast<size_t>(d->offsets.back()) * d->dim);
}

}  // namespace vpr
