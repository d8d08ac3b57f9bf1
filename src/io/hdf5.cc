#include "io/hdf5.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <functional>
#include <numeric>
#include <unordered_set>

#include "util/error.h"
#include "util/strings.h"

namespace vpr::h5 {
namespace {

// HDF5 prints its error stack to stderr by default; we turn that off once and report errors ourselves.
void InitOnce() {
  static std::once_flag flag;
  std::call_once(flag, [] {
    H5open();
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  });
}

herr_t WalkCallback(unsigned n, const H5E_error2_t* err, void* data) {
  auto* out = static_cast<std::string*>(data);
  if (n == 0 && err && err->desc) *out = err->desc;  // innermost frame
  return 0;
}

// Splits "a/b/c" into cumulative prefixes "a", "a/b", "a/b/c" (leading '/' kept).
std::vector<std::string> Prefixes(const std::string& p) {
  std::vector<std::string> out;
  std::string cur;
  size_t i = 0;
  if (!p.empty() && p[0] == '/') {
    cur = "/";
    i = 1;
  }
  while (i < p.size()) {
    size_t j = p.find('/', i);
    if (j == std::string::npos) j = p.size();
    if (j > i) {
      if (!cur.empty() && cur.back() != '/') cur += '/';
      cur += p.substr(i, j - i);
      out.push_back(cur);
    }
    i = j + 1;
  }
  return out;
}

TypeClass ClassOf(hid_t type) {
  switch (H5Tget_class(type)) {
    case H5T_INTEGER: return TypeClass::kInteger;
    case H5T_FLOAT: return TypeClass::kFloat;
    case H5T_ENUM: return TypeClass::kEnum;
    case H5T_STRING: return TypeClass::kString;
    case H5T_BITFIELD: return TypeClass::kBitfield;
    case H5T_COMPOUND: return TypeClass::kCompound;
    default: return TypeClass::kOther;
  }
}

// Addresses libhdf5 reports are file offsets only without a user block (they are relative to it) and with the
// default sec2 driver (one plain file).
bool RawOffsetsArePreadOffsets(hid_t fid) {
  Id fcpl(H5Fget_create_plist(fid), H5Pclose), fapl(H5Fget_access_plist(fid), H5Pclose);
  hsize_t userblock = 1;
  const bool ok = fcpl.valid() && fapl.valid() && H5Pget_userblock(fcpl.get(), &userblock) >= 0 && userblock == 0 &&
                  H5Pget_driver(fapl.get()) == H5FD_SEC2;
  H5Eclear2(H5E_DEFAULT);
  return ok;
}

}  // namespace

RawFile::RawFile(const fs::path& path) {
  fd_ = open(path.c_str(), O_RDONLY | O_CLOEXEC);
  struct stat st {};
  if (fd_ >= 0 && fstat(fd_, &st) == 0) size_ = static_cast<uint64_t>(st.st_size);
}

RawFile& RawFile::operator=(RawFile&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) close(fd_);
    fd_ = o.fd_;
    size_ = o.size_;
    o.fd_ = -1;
  }
  return *this;
}

RawFile::~RawFile() {
  if (fd_ >= 0) close(fd_);
}

std::recursive_mutex& Lock() {
  static std::recursive_mutex m;
  return m;
}

std::string LastHdf5Error() {
  std::string msg;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, WalkCallback, &msg);
  H5Eclear2(H5E_DEFAULT);
  return msg;
}

Id& Id::operator=(Id&& o) noexcept {
  if (this != &o) {
    if (id_ >= 0 && closer_) {
      std::lock_guard<std::recursive_mutex> lock(Lock());
      closer_(id_);
    }
    id_ = o.id_;
    closer_ = o.closer_;
    o.id_ = -1;
  }
  return *this;
}

Id::~Id() {
  if (id_ >= 0 && closer_) {
    std::lock_guard<std::recursive_mutex> lock(Lock());
    closer_(id_);
  }
}

int64_t DatasetInfo::num_elements() const {
  return std::accumulate(dims.begin(), dims.end(), int64_t{1}, std::multiplies<int64_t>());
}

std::string DatasetInfo::Describe() const {
  std::string t;
  switch (type_class) {
    case TypeClass::kFloat: t = fmt::format("float{}", type_size * 8); break;
    case TypeClass::kInteger: t = fmt::format("{}int{}", is_signed ? "" : "u", type_size * 8); break;
    case TypeClass::kEnum: t = fmt::format("enum{} (h5py bool)", type_size * 8); break;
    case TypeClass::kString: t = "string"; break;
    case TypeClass::kBitfield: t = "bitfield"; break;
    case TypeClass::kCompound: t = "compound"; break;
    default: t = "unknown type"; break;
  }
  return fmt::format("{} [{}]", t, fmt::join(dims, ", "));
}

void File::Fail(const std::string& what, const std::string& obj_path) const {
  const std::string h5msg = LastHdf5Error();
  ThrowInput("{}: '{}' in '{}'{}", what, obj_path, path_.string(), h5msg.empty() ? "" : " (HDF5: " + h5msg + ")");
}

File File::OpenRead(const fs::path& path) {
  InitOnce();
  std::lock_guard<std::recursive_mutex> lock(Lock());
  std::error_code ec;
  if (!fs::exists(path, ec)) ThrowInput("file not found: '{}'", path.string());
  if (fs::is_directory(path, ec)) ThrowInput("'{}' is a directory, expected an HDF5 file", path.string());
  CheckFileIsolated(path);
  const auto size = fs::file_size(path, ec);
  const htri_t is_h5 = H5Fis_hdf5(path.c_str());
  if (is_h5 <= 0) {
    H5Eclear2(H5E_DEFAULT);
    ThrowInput("'{}' is not an HDF5 file ({} bytes, no HDF5 signature)", path.string(), size);
  }
  const hid_t fid = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (fid < 0) {
    const std::string msg = LastHdf5Error();
    ThrowInput("cannot open HDF5 file '{}' ({} bytes): truncated or corrupt{}", path.string(), size,
               msg.empty() ? "" : " (HDF5: " + msg + ")");
  }
  File f;
  f.path_ = path;
  f.file_ = Id(fid, H5Fclose);
  f.raw_ = RawFile(path);
  f.raw_ok_ = f.raw_.fd() >= 0 && RawOffsetsArePreadOffsets(fid);
  return f;
}

File File::Create(const fs::path& path) {
  InitOnce();
  std::lock_guard<std::recursive_mutex> lock(Lock());
  EnsureDir(path.parent_path());
  const hid_t fid = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (fid < 0) ThrowInput("cannot create HDF5 file '{}' (HDF5: {})", path.string(), LastHdf5Error());
  File f;
  f.path_ = path;
  f.file_ = Id(fid, H5Fclose);
  return f;
}

bool File::Exists(const std::string& obj_path) const {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  for (const std::string& p : Prefixes(obj_path)) {
    const htri_t e = H5Lexists(file_.get(), p.c_str(), H5P_DEFAULT);
    if (e <= 0) {
      H5Eclear2(H5E_DEFAULT);
      return false;
    }
  }
  return true;
}

bool File::IsGroup(const std::string& obj_path) const {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  if (obj_path != "/" && !Exists(obj_path)) return false;
  H5O_info_t info;
  if (H5Oget_info_by_name(file_.get(), obj_path.c_str(), &info, H5P_DEFAULT) < 0) {
    H5Eclear2(H5E_DEFAULT);
    return false;
  }
  return info.type == H5O_TYPE_GROUP;
}

bool File::IsDataset(const std::string& obj_path) const {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  if (!Exists(obj_path)) return false;
  H5O_info_t info;
  if (H5Oget_info_by_name(file_.get(), obj_path.c_str(), &info, H5P_DEFAULT) < 0) {
    H5Eclear2(H5E_DEFAULT);
    return false;
  }
  return info.type == H5O_TYPE_DATASET;
}

namespace {
herr_t ListCallback(hid_t, const char* name, const H5L_info_t*, void* data) {
  static_cast<std::vector<std::string>*>(data)->emplace_back(name);
  return 0;
}
}  // namespace

std::vector<std::string> File::List(const std::string& group_path) const {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  return List(OpenGroup(group_path), group_path);
}

std::vector<std::string> File::List(const Id& g, const std::string& group_path) const {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  std::vector<std::string> names;
  hsize_t idx = 0;
  if (H5Literate(g.get(), H5_INDEX_NAME, H5_ITER_NATIVE, &idx, ListCallback, &names) < 0)
    Fail("cannot list group", group_path);
  return names;
}

namespace {
struct WalkState {
  std::vector<std::string> datasets;
  std::unordered_set<haddr_t> seen;
};

herr_t VisitLink(hid_t group, const char* name, const H5L_info_t* link, void* data) {
  auto* state = static_cast<WalkState*>(data);
  if (link->type != H5L_TYPE_HARD) return 0;  // soft and external links point elsewhere
  H5O_info_t info;
  if (H5Oget_info_by_name2(group, name, &info, H5O_INFO_BASIC, H5P_DEFAULT) < 0) return -1;
  if (!state->seen.insert(info.addr).second) return 0;
  if (info.type == H5O_TYPE_DATASET) state->datasets.emplace_back(name);
  return 0;
}
}  // namespace

std::vector<std::string> File::AllDatasets() const {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  WalkState state;
  H5O_info_t root;
  if (H5Oget_info2(file_.get(), &root, H5O_INFO_BASIC) < 0) Fail("corrupt structure: cannot read the root group of", "/");
  state.seen.insert(root.addr);
  // H5Lvisit enters each group once (it guards against cycles); the callback keeps each dataset once.
  if (H5Lvisit(file_.get(), H5_INDEX_NAME, H5_ITER_NATIVE, VisitLink, &state) < 0)
    Fail("corrupt structure: cannot walk the groups and objects of", "/");
  return state.datasets;
}

void CheckDeclaredShape(const DatasetInfo& info, const std::string& dataset_path, const fs::path& file) {
  uint64_t n = 1, bytes = 0;
  bool overflow = false;
  for (int64_t d : info.dims) overflow |= d < 0 || __builtin_mul_overflow(n, static_cast<uint64_t>(d), &n);
  overflow |= __builtin_mul_overflow(n, static_cast<uint64_t>(info.type_size), &bytes);
  constexpr uint64_t kMax = uint64_t{1} << 62;
  if (overflow || bytes > kMax)
    ThrowInput("dataset '{}' in '{}' declares shape {} of {}-byte elements: the size overflows (corrupt header)",
               dataset_path, file.string(), info.Describe(), info.type_size);
  const bool must_store_all = !info.filtered;
  constexpr uint64_t kDeflateRatio = 1032, kSlack = uint64_t{1} << 20;
  if ((must_store_all && info.stored_bytes < bytes) ||
      (!must_store_all && bytes / kDeflateRatio > info.stored_bytes + kSlack))
    ThrowInput("dataset '{}' in '{}' declares shape {} ({} bytes) but the file stores {} bytes for it{}: truncated "
               "or corrupt", dataset_path, file.string(), info.Describe(), bytes, info.stored_bytes,
               must_store_all ? "" : " compressed");
}

Id File::OpenDataset(const std::string& dataset_path) const {
  if (!Exists(dataset_path)) Fail("dataset not found", dataset_path);
  Id d(H5Dopen2(file_.get(), dataset_path.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d.valid()) Fail("not a dataset", dataset_path);
  return d;
}

DatasetInfo File::Info(const std::string& dataset_path) const {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  return Info(OpenDataset(dataset_path), dataset_path);
}

DatasetInfo File::Info(const Id& d, const std::string& dataset_path) const {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  Id space(H5Dget_space(d.get()), H5Sclose);
  Id type(H5Dget_type(d.get()), H5Tclose);
  if (!space.valid() || !type.valid()) Fail("cannot read the shape/type of", dataset_path);
  DatasetInfo info;
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) Fail("cannot read the rank of", dataset_path);
  std::vector<hsize_t> dims(rank);
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  info.dims.assign(dims.begin(), dims.end());
  info.type_class = ClassOf(type.get());
  info.type_size = H5Tget_size(type.get());
  if (info.type_class == TypeClass::kInteger) info.is_signed = H5Tget_sign(type.get()) == H5T_SGN_2;
  Id plist(H5Dget_create_plist(d.get()), H5Pclose);
  const H5D_layout_t layout = plist.valid() ? H5Pget_layout(plist.get()) : H5D_LAYOUT_ERROR;
  info.chunked = layout == H5D_CHUNKED;
  info.filtered = info.chunked && H5Pget_nfilters(plist.get()) > 0;
  info.contiguous = layout == H5D_CONTIGUOUS && H5Pget_external_count(plist.get()) == 0;
  if (info.chunked) {
    std::vector<hsize_t> c(info.dims.size());
    if (H5Pget_chunk(plist.get(), static_cast<int>(c.size()), c.data()) == static_cast<int>(c.size()))
      info.chunk_dims.assign(c.begin(), c.end());
  }
  H5Eclear2(H5E_DEFAULT);
  info.stored_bytes = H5Dget_storage_size(d.get());
  CheckDeclaredShape(info, dataset_path, path_);
  return info;
}

Id File::OpenGroup(const std::string& group_path) const {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  if (group_path != "/" && !Exists(group_path)) Fail("group not found", group_path);
  Id g(H5Gopen2(file_.get(), group_path.c_str(), H5P_DEFAULT), H5Gclose);
  if (!g.valid()) Fail("not a group", group_path);
  return g;
}

Id File::OpenDatasetIn(const Id& location, const std::string& relative, const std::string& full_path) const {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  Id d(H5Dopen2(location.get(), relative.c_str(), H5P_DEFAULT), H5Dclose);
  if (d.valid()) return d;
  H5Eclear2(H5E_DEFAULT);
  return OpenDataset(full_path);  // the path-based open names what is missing
}

namespace {
// Chunk offsets in row-major order of the chunk grid; empty when a chunk is unallocated, filtered or not of
// the full chunk size (then H5Dread handles it).
std::vector<uint64_t> ChunkOffsets(hid_t d, const std::vector<int64_t>& dims, const std::vector<int64_t>& chunk,
                                   uint64_t chunk_bytes) {
  const size_t rank = dims.size();
  std::vector<hsize_t> at(rank, 0);
  std::vector<uint64_t> offsets;
  for (;;) {
    unsigned filter_mask = 0;
    haddr_t addr = HADDR_UNDEF;
    hsize_t size = 0;
    if (H5Dget_chunk_info_by_coord(d, at.data(), &filter_mask, &addr, &size) < 0 || addr == HADDR_UNDEF ||
        size != chunk_bytes || filter_mask != 0) {
      H5Eclear2(H5E_DEFAULT);
      return {};
    }
    offsets.push_back(addr);
    size_t k = rank;
    while (k > 0) {
      --k;
      at[k] += static_cast<hsize_t>(chunk[k]);
      if (at[k] < static_cast<hsize_t>(dims[k])) break;
      at[k] = 0;
      if (k == 0) return offsets;
    }
  }
}
}  // namespace

RawLayout File::Locate(const Id& d, const DatasetInfo& info) const {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  RawLayout raw;
  const int64_t n = info.num_elements();
  if (!raw_ok_ || info.filtered || n <= 0 || info.dims.empty()) return raw;
  if (info.contiguous) {
    const haddr_t addr = H5Dget_offset(d.get());
    H5Eclear2(H5E_DEFAULT);
    if (addr == HADDR_UNDEF) return raw;  // never written: H5Dread gives the fill value
    raw.piece_bytes = static_cast<uint64_t>(n) * info.type_size;
    raw.offsets.push_back(addr);
  } else if (info.chunked && info.chunk_dims.size() == info.dims.size()) {
    raw.chunk = info.chunk_dims;
    raw.piece_bytes = info.type_size;
    for (int64_t x : raw.chunk) raw.piece_bytes *= static_cast<uint64_t>(x);
    raw.offsets = ChunkOffsets(d.get(), info.dims, raw.chunk, raw.piece_bytes);
  }
  return raw;
}

bool File::StoredAs(const Id& d, hid_t mem_type) const {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  Id type(H5Dget_type(d.get()), H5Tclose);
  const bool same = type.valid() && H5Tequal(type.get(), mem_type) > 0;
  H5Eclear2(H5E_DEFAULT);
  return same;
}

void File::ReadRaw(uint64_t offset, uint64_t bytes, void* out, const std::string& dataset_path) const {
  uint64_t end = 0;
  if (__builtin_add_overflow(offset, bytes, &end) || end > raw_.size())
    ThrowInput("cannot read dataset '{}' in '{}': its {} bytes at offset {} lie beyond the end of the file ({} "
               "bytes): truncated or corrupt file", dataset_path, path_.string(), bytes, offset, raw_.size());
  auto* dst = static_cast<char*>(out);
  for (uint64_t done = 0; done < bytes;) {
    const ssize_t got = pread(raw_.fd(), dst + done, bytes - done, static_cast<off_t>(offset + done));
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0)
      ThrowInput("cannot read dataset '{}' in '{}': {} bytes at offset {}: {}", dataset_path, path_.string(), bytes,
                 offset, got < 0 ? std::strerror(errno) : "unexpected end of file");
    done += static_cast<uint64_t>(got);
  }
}

void BoolsFromRaw(uint8_t* v, size_t n, const DatasetInfo& info) {
  if (info.type_class == TypeClass::kInteger && info.is_signed)
    for (size_t i = 0; i < n; ++i) v[i] = static_cast<int8_t>(v[i]) > 0;
  else
    for (size_t i = 0; i < n; ++i) v[i] = v[i] != 0;
}

namespace {
template <typename T>
std::vector<T> ReadAs(const File& f, const std::string& p, hid_t mem_type, DatasetInfo* info_out,
                      const std::function<Id(const std::string&)>& open) {
  DatasetInfo info = f.Info(p);
  if (info.type_class != TypeClass::kInteger && info.type_class != TypeClass::kFloat)
    ThrowInput("dataset '{}' in '{}' is {}, expected a numeric dataset", p, f.path().string(), info.Describe());
  std::vector<T> out(static_cast<size_t>(info.num_elements()));
  Id d = open(p);
  if (!out.empty() && H5Dread(d.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    ThrowInput("cannot read dataset '{}' in '{}' ({}): truncated or corrupt file (HDF5: {})", p, f.path().string(),
               info.Describe(), LastHdf5Error());
  if (info_out) *info_out = info;
  return out;
}
}  // namespace

std::vector<double> File::ReadDoubles(const std::string& p, DatasetInfo* info) const {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  return ReadAs<double>(*this, p, H5T_NATIVE_DOUBLE, info, [this](const std::string& q) { return OpenDataset(q); });
}
std::vector<float> File::ReadFloats(const std::string& p, DatasetInfo* info) const {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  return ReadAs<float>(*this, p, H5T_NATIVE_FLOAT, info, [this](const std::string& q) { return OpenDataset(q); });
}
std::vector<int64_t> File::ReadInt64s(const std::string& p, DatasetInfo* info) const {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  return ReadAs<int64_t>(*this, p, H5T_NATIVE_INT64, info, [this](const std::string& q) { return OpenDataset(q); });
}

void File::ReadFloatsInto(const std::string& p, float* out) const {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  const Id d = OpenDataset(p);
  ReadFloatsInto(d, p, out, Info(d, p));
}

void File::ReadFloatsInto(const Id& d, const std::string& p, float* out, const DatasetInfo& info) const {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  if (info.type_class != TypeClass::kFloat && info.type_class != TypeClass::kInteger)
    ThrowInput("dataset '{}' in '{}' is {}, expected float32", p, path_.string(), info.Describe());
  if (H5Dread(d.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, out) < 0)
    ThrowInput("cannot read dataset '{}' in '{}' ({}): truncated or corrupt file (HDF5: {})", p, path_.string(),
               info.Describe(), LastHdf5Error());
}

void File::ReadBoolsInto(const std::string& p, uint8_t* out, const DatasetInfo& info) const {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  ReadBoolsInto(OpenDataset(p), p, out, info);
}

void File::ReadBoolsInto(const Id& d, const std::string& p, uint8_t* out, const DatasetInfo& info) const {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  Id mem;
  if (info.type_class == TypeClass::kEnum && info.type_size == 1) {
    // Enum-to-integer conversion does not exist in HDF5: read with the file's own (1-byte) enum type.
    Id ftype(H5Dget_type(d.get()), H5Tclose);
    mem = Id(H5Tget_native_type(ftype.get(), H5T_DIR_ASCEND), H5Tclose);
  } else if ((info.type_class == TypeClass::kInteger || info.type_class == TypeClass::kBitfield) &&
             info.type_size == 1) {
    mem = Id(H5Tcopy(H5T_NATIVE_UINT8), H5Tclose);
  } else {
    ThrowInput("dataset '{}' in '{}' is {}, expected a boolean mask (h5py bool enum or uint8)", p, path_.string(),
               info.Describe());
  }
  const int64_t n = info.num_elements();
  if (n > 0 && H5Dread(d.get(), mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out) < 0)
    ThrowInput("cannot read dataset '{}' in '{}' ({}): truncated or corrupt file (HDF5: {})", p, path_.string(),
               info.Describe(), LastHdf5Error());
  for (int64_t i = 0; i < n; ++i) out[i] = out[i] != 0;
}

std::vector<uint8_t> File::ReadBools(const std::string& p, DatasetInfo* info_out) const {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  const DatasetInfo info = Info(p);
  std::vector<uint8_t> out(static_cast<size_t>(info.num_elements()));
  ReadBoolsInto(p, out.data(), info);
  if (info_out) *info_out = info;
  return out;
}

std::vector<std::string> File::ReadStrings(const std::string& p) const {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  const DatasetInfo info = Info(p);
  if (info.type_class != TypeClass::kString)
    ThrowInput("dataset '{}' in '{}' is {}, expected strings", p, path_.string(), info.Describe());
  Id d = OpenDataset(p);
  Id ftype(H5Dget_type(d.get()), H5Tclose);
  const size_t n = static_cast<size_t>(info.num_elements());
  std::vector<std::string> out;
  out.reserve(n);
  if (H5Tis_variable_str(ftype.get()) > 0) {
    Id mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem.get(), H5T_VARIABLE);
    H5Tset_cset(mem.get(), H5Tget_cset(ftype.get()));
    std::vector<char*> buf(n, nullptr);
    if (n && H5Dread(d.get(), mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0)
      Fail("cannot read strings", p);
    for (char* s : buf) out.emplace_back(s ? s : "");
    Id space(H5Dget_space(d.get()), H5Sclose);
    H5Dvlen_reclaim(mem.get(), space.get(), H5P_DEFAULT, buf.data());
  } else {
    const size_t len = H5Tget_size(ftype.get());
    std::vector<char> buf(n * len);
    if (n && H5Dread(d.get(), ftype.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0)
      Fail("cannot read strings", p);
    for (size_t i = 0; i < n; ++i) {
      const char* s = buf.data() + i * len;
      out.emplace_back(s, strnlen(s, len));
    }
  }
  return out;
}

bool File::HasAttribute(const std::string& obj_path, const std::string& name) const {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  const htri_t e = H5Aexists_by_name(file_.get(), obj_path.c_str(), name.c_str(), H5P_DEFAULT);
  if (e < 0) H5Eclear2(H5E_DEFAULT);
  return e > 0;
}

std::string File::ReadStringAttribute(const std::string& obj_path, const std::string& name) const {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  Id a(H5Aopen_by_name(file_.get(), obj_path.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!a.valid()) Fail("attribute '" + name + "' not found on", obj_path);
  {
    Id space(H5Aget_space(a.get()), H5Sclose);
    if (H5Sget_simple_extent_npoints(space.get()) != 1) Fail("attribute '" + name + "' is not a scalar on", obj_path);
  }
  Id ftype(H5Aget_type(a.get()), H5Tclose);
  if (H5Tget_class(ftype.get()) != H5T_STRING) Fail("attribute '" + name + "' is not a string on", obj_path);
  if (H5Tis_variable_str(ftype.get()) > 0) {
    Id mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem.get(), H5T_VARIABLE);
    H5Tset_cset(mem.get(), H5Tget_cset(ftype.get()));  // UTF-8 (h5py's default) has no conversion to ASCII
    char* s = nullptr;
    if (H5Aread(a.get(), mem.get(), &s) < 0) Fail("cannot read attribute '" + name + "' of", obj_path);
    std::string out = s ? s : "";
    H5free_memory(s);
    return out;
  }
  const size_t len = H5Tget_size(ftype.get());
  std::string buf(len, '\0');
  if (H5Aread(a.get(), ftype.get(), buf.data()) < 0) Fail("cannot read attribute '" + name + "' of", obj_path);
  buf.resize(strnlen(buf.data(), len));
  return buf;
}

double File::ReadDoubleAttribute(const std::string& obj_path, const std::string& name) const {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  Id a(H5Aopen_by_name(file_.get(), obj_path.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!a.valid()) Fail("attribute '" + name + "' not found on", obj_path);
  {
    Id space(H5Aget_space(a.get()), H5Sclose);
    if (H5Sget_simple_extent_npoints(space.get()) != 1) Fail("attribute '" + name + "' is not a scalar on", obj_path);
  }
  double v = 0;
  if (H5Aread(a.get(), H5T_NATIVE_DOUBLE, &v) < 0) Fail("cannot read attribute '" + name + "' of", obj_path);
  return v;
}

int64_t File::ReadIntAttribute(const std::string& obj_path, const std::string& name) const {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  Id a(H5Aopen_by_name(file_.get(), obj_path.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!a.valid()) Fail("attribute '" + name + "' not found on", obj_path);
  {
    Id space(H5Aget_space(a.get()), H5Sclose);
    if (H5Sget_simple_extent_npoints(space.get()) != 1) Fail("attribute '" + name + "' is not a scalar on", obj_path);
  }
  int64_t v = 0;
  if (H5Aread(a.get(), H5T_NATIVE_INT64, &v) < 0) Fail("cannot read attribute '" + name + "' of", obj_path);
  return v;
}

// ---- writers ----

void File::CreateGroup(const std::string& group_path) {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  for (const std::string& p : Prefixes(group_path)) {
    if (H5Lexists(file_.get(), p.c_str(), H5P_DEFAULT) > 0) continue;
    H5Eclear2(H5E_DEFAULT);
    Id gcpl(H5Pcreate(H5P_GROUP_CREATE), H5Pclose);
    H5Pset_obj_track_times(gcpl.get(), false);
    Id g(H5Gcreate2(file_.get(), p.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT), H5Gclose);
    if (!g.valid()) Fail("cannot create group", p);
  }
}

namespace {
std::string Parent(const std::string& p) {
  const size_t k = p.rfind('/');
  return k == std::string::npos || k == 0 ? std::string() : p.substr(0, k);
}
}  // namespace

namespace {
void WriteRaw(File& f, hid_t file_id, const std::string& path, const std::vector<int64_t>& dims, hid_t file_type,
              hid_t mem_type, const void* data, const std::vector<int64_t>& chunks, int gzip) {
  const std::string parent = Parent(path);
  if (!parent.empty()) f.CreateGroup(parent);
  std::vector<hsize_t> hd(dims.begin(), dims.end());
  Id space(dims.empty() ? H5Screate(H5S_SCALAR) : H5Screate_simple(static_cast<int>(hd.size()), hd.data(), nullptr),
           H5Sclose);
  Id dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  // No modification times in the object headers: the same data always give the same file bytes.
  H5Pset_obj_track_times(dcpl.get(), false);
  if (!chunks.empty()) {
    std::vector<hsize_t> hc(chunks.begin(), chunks.end());
    H5Pset_chunk(dcpl.get(), static_cast<int>(hc.size()), hc.data());
    if (gzip > 0) {
      H5Pset_shuffle(dcpl.get());
      H5Pset_deflate(dcpl.get(), static_cast<unsigned>(gzip));
    }
  }
  Id d(H5Dcreate2(file_id, path.c_str(), file_type, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT), H5Dclose);
  if (!d.valid()) ThrowInput("cannot create dataset '{}' in '{}' (HDF5: {})", path, f.path().string(), LastHdf5Error());
  if (H5Dwrite(d.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    ThrowInput("cannot write dataset '{}' in '{}' (HDF5: {})", path, f.path().string(), LastHdf5Error());
}
}  // namespace

void File::WriteFloats(const std::string& path, const std::vector<int64_t>& dims, const float* data,
                       const std::vector<int64_t>& chunks, int gzip_level) {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  WriteRaw(*this, file_.get(), path, dims, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, data, chunks, gzip_level);
}
void File::WriteDoubles(const std::string& path, const std::vector<int64_t>& dims, const double* data) {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  WriteRaw(*this, file_.get(), path, dims, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, data, {}, 0);
}
void File::WriteInt64s(const std::string& path, const std::vector<int64_t>& dims, const int64_t* data) {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  WriteRaw(*this, file_.get(), path, dims, H5T_STD_I64LE, H5T_NATIVE_INT64, data, {}, 0);
}

void File::WriteBoolEnum(const std::string& path, const std::vector<int64_t>& dims, const uint8_t* data) {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  // Exactly what h5py writes for numpy bool: an enum over int8 with FALSE=0, TRUE=1.
  Id type(H5Tenum_create(H5T_STD_I8LE), H5Tclose);
  int8_t v = 0;
  H5Tenum_insert(type.get(), "FALSE", &v);
  v = 1;
  H5Tenum_insert(type.get(), "TRUE", &v);
  WriteRaw(*this, file_.get(), path, dims, type.get(), type.get(), data, {}, 0);
}

void File::WriteStrings(const std::string& path, const std::vector<std::string>& values) {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  Id type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  std::vector<const char*> ptrs;
  for (const auto& s : values) ptrs.push_back(s.c_str());
  WriteRaw(*this, file_.get(), path, {static_cast<int64_t>(values.size())}, type.get(), type.get(), ptrs.data(), {}, 0);
}

namespace {
void WriteAttr(const File& f, hid_t fid, const std::string& obj, const std::string& name, hid_t type,
               const void* data) {
  Id space(H5Screate(H5S_SCALAR), H5Sclose);
  if (H5Aexists_by_name(fid, obj.c_str(), name.c_str(), H5P_DEFAULT) > 0)
    H5Adelete_by_name(fid, obj.c_str(), name.c_str(), H5P_DEFAULT);
  H5Eclear2(H5E_DEFAULT);
  Id a(H5Acreate_by_name(fid, obj.c_str(), name.c_str(), type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
       H5Aclose);
  if (!a.valid() || H5Awrite(a.get(), type, data) < 0)
    ThrowInput("cannot write attribute '{}' on '{}' in '{}' (HDF5: {})", name, obj, f.path().string(), LastHdf5Error());
}
}  // namespace

void File::WriteStringAttribute(const std::string& obj, const std::string& name, const std::string& value) {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  Id type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  const char* p = value.c_str();
  WriteAttr(*this, file_.get(), obj, name, type.get(), &p);
}
void File::WriteIntAttribute(const std::string& obj, const std::string& name, int64_t value) {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  WriteAttr(*this, file_.get(), obj, name, H5T_NATIVE_INT64, &value);
}
void File::WriteDoubleAttribute(const std::string& obj, const std::string& name, double value) {
  std::lock_guard<std::recursive_mutex> lock(Lock());
  WriteAttr(*this, file_.get(), obj, name, H5T_NATIVE_DOUBLE, &value);
}

std::vector<int64_t> GuessChunks(const std::vector<int64_t>& dims, size_t type_size) {
  // h5py.filters.guess_chunk: halve dimensions round-robin until the chunk is near a size target that grows
  // with the dataset size (8 KiB .. 1 MiB).
  constexpr double kBase = 16 * 1024, kMin = 8 * 1024, kMax = 1024 * 1024;
  std::vector<double> chunks;
  for (int64_t d : dims) chunks.push_back(d == 0 ? 1024.0 : static_cast<double>(d));
  if (chunks.empty()) return {};
  auto prod = [&] {
    double p = 1;
    for (double c : chunks) p *= c;
    return p;
  };
  const double dset_size = prod() * static_cast<double>(type_size);
  double target = kBase * std::pow(2.0, std::log10(dset_size / (1024.0 * 1024.0)));
  target = std::clamp(target, kMin, kMax);
  for (size_t idx = 0;; ++idx) {
    const double bytes = prod() * static_cast<double>(type_size);
    if ((bytes < target || std::abs(bytes - target) / target < 0.5) && bytes < kMax) break;
    if (prod() == 1) break;
    double& c = chunks[idx % chunks.size()];
    c = std::ceil(c / 2.0);
  }
  return std::vector<int64_t>(chunks.begin(), chunks.end());
}

}  // namespace vpr::h5
