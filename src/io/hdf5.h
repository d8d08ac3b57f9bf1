// Thin RAII layer over the HDF5 C API. Debian's HDF5 is built without thread safety, so every call made
// through this layer holds one process-wide lock; callers may use File objects from any thread.
// Errors name the file and the path inside it, plus HDF5's own innermost message.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include "util/fs.h"

namespace vpr::h5 {

std::recursive_mutex& Lock();

// Owns an hid_t and closes it with the right H5*close.
class Id {
 public:
  Id() = default;
  Id(hid_t id, herr_t (*closer)(hid_t)) : id_(id), closer_(closer) {}
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  Id(Id&& o) noexcept : id_(o.id_), closer_(o.closer_) { o.id_ = -1; }
  Id& operator=(Id&& o) noexcept;
  ~Id();
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }

 private:
  hid_t id_ = -1;
  herr_t (*closer_)(hid_t) = nullptr;
};

enum class TypeClass { kInteger, kFloat, kEnum, kString, kBitfield, kCompound, kOther };

struct DatasetInfo {
  std::vector<int64_t> dims;  // empty for scalars
  TypeClass type_class = TypeClass::kOther;
  size_t type_size = 0;
  bool is_signed = true;
  bool chunked = false;
  bool filtered = false;     // chunks pass through filters (deflate, shuffle, ...)
  bool contiguous = false;   // H5D_CONTIGUOUS storage in this file (not external)
  std::vector<int64_t> chunk_dims;  // chunk shape when chunked
  uint64_t stored_bytes = 0;  // bytes the file holds for the data (H5Dget_storage_size)
  int64_t num_elements() const;
  std::string Describe() const;  // e.g. "float32 [1, 1536, 34, 45]"
};

// Where a dataset's values lie in the file when its bytes are its values and can be copied without libhdf5
// (File::ReadRaw, outside the lock): contiguous or chunked storage without filters, not compact, external or
// virtual, every chunk allocated, in a file without a user block. Otherwise `offsets` is empty and the values
// are read through H5Dread.
struct RawLayout {
  std::vector<int64_t> chunk;     // chunk shape in elements; empty: contiguous (one piece)
  uint64_t piece_bytes = 0;       // bytes of each piece (of the whole dataset when contiguous)
  std::vector<uint64_t> offsets;  // file offset of each piece; chunks in row-major order of the chunk grid
  bool usable() const { return !offsets.empty(); }
};

// A descriptor of the file opened next to libhdf5's, for pread(2) of raw extents (thread-safe, no lock).
class RawFile {
 public:
  RawFile() = default;
  explicit RawFile(const fs::path& path);
  RawFile(const RawFile&) = delete;
  RawFile& operator=(const RawFile&) = delete;
  RawFile(RawFile&& o) noexcept : fd_(o.fd_), size_(o.size_) { o.fd_ = -1; }
  RawFile& operator=(RawFile&& o) noexcept;
  ~RawFile();
  int fd() const { return fd_; }
  uint64_t size() const { return size_; }

 private:
  int fd_ = -1;
  uint64_t size_ = 0;
};

class File {
 public:
  static File OpenRead(const fs::path& path);
  static File Create(const fs::path& path);  // truncates

  File() = default;
  File(File&&) noexcept = default;
  File& operator=(File&&) noexcept = default;

  const fs::path& path() const { return path_; }
  bool Exists(const std::string& obj_path) const;     // every component along the path exists
  bool IsGroup(const std::string& obj_path) const;
  bool IsDataset(const std::string& obj_path) const;
  std::vector<std::string> List(const std::string& group_path) const;  // link names, HDF5 order
  // Every dataset under the root, each object visited once (hard links may form cycles), depth first.
  std::vector<std::string> AllDatasets() const;
  // Shape and type. Throws InputError when the declared shape overflows or needs more bytes than the file
  // stores for it (see CheckDeclaredShape), so no caller allocates what a corrupt header claims.
  DatasetInfo Info(const std::string& dataset_path) const;

  // Readers convert to the requested native type (HDF5 conversion); shapes are checked by callers.
  std::vector<double> ReadDoubles(const std::string& dataset_path, DatasetInfo* info = nullptr) const;
  std::vector<float> ReadFloats(const std::string& dataset_path, DatasetInfo* info = nullptr) const;
  std::vector<int64_t> ReadInt64s(const std::string& dataset_path, DatasetInfo* info = nullptr) const;
  // Boolean masks: h5py's bool enum (int8 FALSE=0/TRUE=1), or 1-byte integers / bitfields; values 0/1.
  std::vector<uint8_t> ReadBools(const std::string& dataset_path, DatasetInfo* info = nullptr) const;
  std::vector<std::string> ReadStrings(const std::string& dataset_path) const;  // fixed or variable length
  // Reads into caller memory (must hold info.num_elements() floats).
  void ReadFloatsInto(const std::string& dataset_path, float* out) const;
  void ReadBoolsInto(const std::string& dataset_path, uint8_t* out, const DatasetInfo& info) const;

  // For readers of many datasets: open a group or dataset once and work on the open id, so that no call walks
  // the path from the root again. Errors are those of the path-based calls (they name the full path).
  Id OpenGroup(const std::string& group_path) const;
  std::vector<std::string> List(const Id& group, const std::string& group_path) const;
  // Opens `relative` under `location` (an open group); `full_path` names it in errors.
  Id OpenDatasetIn(const Id& location, const std::string& relative, const std::string& full_path) const;
  DatasetInfo Info(const Id& dataset, const std::string& dataset_path) const;
  // The raw layout of an open dataset (RawLayout::usable() false when it must go through H5Dread).
  RawLayout Locate(const Id& dataset, const DatasetInfo& info) const;
  // The file's element type equals `mem_type` (then the raw bytes are the values, no conversion).
  bool StoredAs(const Id& dataset, hid_t mem_type) const;
  void ReadFloatsInto(const Id& dataset, const std::string& dataset_path, float* out, const DatasetInfo& info) const;
  void ReadBoolsInto(const Id& dataset, const std::string& dataset_path, uint8_t* out, const DatasetInfo& info) const;
  // Copies `bytes` at file offset `offset` (from Locate) with pread(2); needs no lock. Throws InputError naming
  // the dataset when the extent lies beyond the end of the file or the read fails.
  void ReadRaw(uint64_t offset, uint64_t bytes, void* out, const std::string& dataset_path) const;

  bool HasAttribute(const std::string& obj_path, const std::string& name) const;
  std::string ReadStringAttribute(const std::string& obj_path, const std::string& name) const;
  double ReadDoubleAttribute(const std::string& obj_path, const std::string& name) const;
  int64_t ReadIntAttribute(const std::string& obj_path, const std::string& name) const;

  // Writers (the layouts h5py produces): groups are created along the path as needed.
  void CreateGroup(const std::string& group_path);
  // chunks empty = contiguous; gzip_level > 0 adds shuffle + deflate (requires chunks).
  void WriteFloats(const std::string& path, const std::vector<int64_t>& dims, const float* data,
                   const std::vector<int64_t>& chunks = {}, int gzip_level = 0);
  void WriteDoubles(const std::string& path, const std::vector<int64_t>& dims, const double* data);
  void WriteInt64s(const std::string& path, const std::vector<int64_t>& dims, const int64_t* data);
  void WriteBoolEnum(const std::string& path, const std::vector<int64_t>& dims, const uint8_t* data);
  void WriteStrings(const std::string& path, const std::vector<std::string>& values);  // vlen UTF-8
  void WriteStringAttribute(const std::string& obj_path, const std::string& name, const std::string& value);
  void WriteIntAttribute(const std::string& obj_path, const std::string& name, int64_t value);
  void WriteDoubleAttribute(const std::string& obj_path, const std::string& name, double value);

  Id OpenDataset(const std::string& dataset_path) const;  // throws naming a missing path or a non-dataset

 private:
  [[noreturn]] void Fail(const std::string& what, const std::string& obj_path) const;
  fs::path path_;
  Id file_;
  RawFile raw_;          // for ReadRaw
  bool raw_ok_ = false;  // file offsets from libhdf5 are pread offsets (no user block, the sec2 driver)
};

// Raw 1-byte mask values (File::ReadRaw) to 0/1 exactly as ReadBoolsInto's H5Dread path gives them: a signed
// integer type converts negative values to 0 (HDF5's clipping to uint8), everything else is nonzero -> 1.
void BoolsFromRaw(uint8_t* values, size_t n, const DatasetInfo& info);

// Throws InputError naming the file and the dataset when `info`'s element count or byte size overflows, or
// when its data needs more bytes than are stored: contiguous and unfiltered data at least the declared size,
// filtered (compressed) chunks at most deflate's best ratio (1032:1) plus 1 MiB.
void CheckDeclaredShape(const DatasetInfo& info, const std::string& dataset_path, const fs::path& file);

// Before this process first opens an HDF5 file (keyed by path, size, modification time and inode), a forked
// child opens it and walks its structure: every group and dataset header, and every dataset's values for files
// under 16 MiB. libhdf5 crashes on some corrupt files; a crash, a hang (VPRBENCH_H5_CHECK_TIMEOUT seconds,
// default 120 plus 30 per GiB) or a structural error in the child becomes an InputError naming the file, and
// this process never touches the file. Files of 16 MiB or more pass once per machine: a marker under
// $XDG_CACHE_HOME/vprbench (else ~/.cache/vprbench) keeps the stamp. File::OpenRead calls it.
void CheckFileIsolated(const fs::path& path);
// What the child runs: opens the file and walks it in this process (throws InputError).
void WalkFile(const fs::path& path, bool read_values);

// h5py's chunk-shape heuristic (chunks=True), so files we write look like the ones the Python code wrote.
std::vector<int64_t> GuessChunks(const std::vector<int64_t>& dims, size_t type_size);

// The innermost message of HDF5's current error stack (empty when none).
std::string LastHdf5Error();

}  // namespace vpr::h5
