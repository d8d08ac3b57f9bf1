// torch.save zip archives (SPEC section 1.3): ARCHIVE/data.pkl is a protocol-2 pickle whose tensors are
// torch._utils._rebuild_tensor_v2(storage, offset, size, stride, ...) and whose storages are persistent ids
// ('storage', torch.FloatStorage, key, location, numel) naming the member ARCHIVE/data/KEY.
#include "io/torch_pt.h"

#include <algorithm>
#include <bit>
#include <cstring>
#include <map>

#include "io/pickle.h"
#include "io/zip.h"
#include "util/error.h"

namespace vpr {
namespace {

static_assert(std::endian::native == std::endian::little, "torch storages are read and written little-endian");

struct StorageType {
  const char* name;   // torch class name
  const char* dtype;  // TorchTensor::dtype
  int elsize;
};

constexpr StorageType kStorageTypes[] = {
    {"FloatStorage", "float32", 4}, {"DoubleStorage", "float64", 8},   {"HalfStorage", "float16", 2},
    {"BFloat16Storage", "bfloat16", 2}, {"LongStorage", "int64", 8},   {"IntStorage", "int32", 4},
    {"ShortStorage", "int16", 2},   {"CharStorage", "int8", 1},        {"ByteStorage", "uint8", 1},
    {"BoolStorage", "bool", 1},
};

const StorageType* FindStorageType(std::string_view name) {
  for (const StorageType& t : kStorageTypes)
    if (name == t.name) return &t;
  return nullptr;
}

template <typename T>
T Load(const char* p, bool swap) {
  char tmp[sizeof(T)];
  for (size_t k = 0; k < sizeof(T); ++k) tmp[k] = swap ? p[sizeof(T) - 1 - k] : p[k];
  T v;
  std::memcpy(&v, tmp, sizeof(T));
  return v;
}

float ElementToFloat(const char* p, const StorageType& t, bool swap) {
  const std::string_view d = t.dtype;
  if (d == "float32") return Load<float>(p, swap);
  if (d == "float64") return static_cast<float>(Load<double>(p, swap));
  if (d == "float16") return py::HalfToFloat(Load<uint16_t>(p, swap));
  if (d == "bfloat16") {
    const uint32_t bits = static_cast<uint32_t>(Load<uint16_t>(p, swap)) << 16;
    float f;
    std::memcpy(&f, &bits, 4);
    return f;
  }
  if (d == "int64") return static_cast<float>(Load<int64_t>(p, swap));
  if (d == "int32") return static_cast<float>(Load<int32_t>(p, swap));
  if (d == "int16") return static_cast<float>(Load<int16_t>(p, swap));
  if (d == "int8") return static_cast<float>(static_cast<int8_t>(*p));
  if (d == "uint8") return static_cast<float>(static_cast<uint8_t>(*p));
  return *p != 0 ? 1.0f : 0.0f;  // bool
}

std::vector<int64_t> IntTuple(const py::ValuePtr& v, const std::string& what) {
  std::vector<int64_t> out;
  for (size_t i = 0; i < v->AsSeq(what).size(); ++i) out.push_back(v->items[i]->AsInt(fmt::format("{}[{}]", what, i)));
  return out;
}

}  // namespace

TorchTensor LoadTorchTensor(const fs::path& path) {
  const std::string file = path.string();
  std::string bytes = ReadFile(path);
  if (!zip::LooksLikeZip(bytes)) {
    if (!bytes.empty() && static_cast<uint8_t>(bytes[0]) == 0x80)
      ThrowInput("{}: legacy torch serialization (a bare pickle stream, torch < 1.6 or "
                 "_use_new_zipfile_serialization=False) is not supported; re-save it with torch.save from torch >= 1.6",
                 file);
    ThrowInput("{}: not a torch.save archive (no zip signature)", file);
  }
  const zip::Reader zr(std::move(bytes), file);

  // The archive folder name is free (torch uses the file stem): find the single ARCHIVE/data.pkl.
  std::vector<const zip::Entry*> pkls;
  for (const zip::Entry& e : zr.entries()) {
    const std::string_view n = e.name;
    if (n.size() > 9 && n.substr(n.size() - 9) == "/data.pkl" && n.find('/') == n.size() - 9) pkls.push_back(&e);
  }
  if (pkls.size() != 1) {
    std::vector<std::string> names;
    for (const zip::Entry& e : zr.entries()) names.push_back(e.name);
    ThrowInput("{}: expected exactly one ARCHIVE/data.pkl member, found {} (members: {})", file, pkls.size(),
               fmt::join(names, ", "));
  }
  const std::string prefix = pkls[0]->name.substr(0, pkls[0]->name.size() - 8);  // "ARCHIVE/"

  bool big_endian = false;
  if (const zip::Entry* bo = zr.Find(prefix + "byteorder")) {
    std::string s = zr.Read(*bo);
    while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
    if (s == "big") big_endian = true;
    else if (s != "little") ThrowInput("{}: member '{}' says '{}', expected 'little' or 'big'", file, bo->name, s);
  }

  std::map<std::string, std::string> storages;
  py::UnpickleOptions opt;
  opt.source = file + ":" + pkls[0]->name;
  opt.persistent_load = [&](const py::ValuePtr& pid) -> py::ValuePtr {
    const std::string what = fmt::format("{}: persistent id", opt.source);
    const auto& t = pid->AsSeq(what);
    if (t.size() < 5 || t[0]->kind != py::Kind::kStr || t[0]->s != "storage")
      ThrowInput("{}: expected ('storage', type, key, location, numel), got a {} of {} items", what,
                 py::KindName(pid->kind), t.size());
    if (t[1]->kind != py::Kind::kGlobal || t[1]->object.module != "torch" || !FindStorageType(t[1]->object.name))
      ThrowInput("{}: unsupported storage type {}", what, t[1]->kind == py::Kind::kGlobal ? t[1]->s : py::KindName(t[1]->kind));
    const std::string& key = t[2]->AsStr(what + " key");
    const int64_t numel = t[4]->AsInt(what + " numel");
    if (!storages.count(key)) storages[key] = zr.Read(prefix + "data/" + key);
    py::Object o;
    o.module = "torch";
    o.name = t[1]->object.name;
    o.args = py::Value::Tuple({py::Value::Str(key), py::Value::Int(numel)});
    return py::Value::MakeObject(std::move(o));
  };
  const py::ValuePtr v = py::Unpickle(zr.Read(*pkls[0]), opt);
  if (v->kind != py::Kind::kObject || v->object.module != "torch" || v->object.name != "Tensor")
    ThrowInput("{}: holds a {} (expected a single tensor as saved by torch.save(tensor, ...))", opt.source,
               v->kind == py::Kind::kObject ? v->object.module + "." + v->object.name : py::KindName(v->kind));

  if (!v->object.args || v->object.args->items.size() < 4)
    ThrowInput("{}: the tensor has {} rebuild arguments, expected (storage, storage_offset, size, stride, ...)",
               opt.source, v->object.args ? v->object.args->items.size() : 0);
  const auto& args = v->object.args->items;  // storage, storage_offset, size, stride, ...
  const py::Value& storage = *args[0];
  const auto* sargs = storage.object.args ? &storage.object.args->items : nullptr;
  if (storage.kind != py::Kind::kObject || storage.object.module != "torch" || !FindStorageType(storage.object.name) ||
      !sargs || sargs->size() != 2 || (*sargs)[0]->kind != py::Kind::kStr || (*sargs)[1]->kind != py::Kind::kInt ||
      !storages.count((*sargs)[0]->s))
    ThrowInput("{}: tensor storage is not a persistent storage reference", opt.source);
  const StorageType& st = *FindStorageType(storage.object.name);
  const std::string& key = (*sargs)[0]->s;
  const int64_t numel = (*sargs)[1]->i;
  const std::string& raw = storages.at(key);
  // numel is compared by division: a product could wrap around and match a short storage.
  if (numel < 0 || raw.size() % st.elsize != 0 || static_cast<uint64_t>(numel) != raw.size() / st.elsize)
    ThrowInput("{}: storage '{}data/{}' has {} bytes, expected {} x {} ({}) = {}", file, prefix, key, raw.size(), numel,
               st.elsize, st.dtype, numel * st.elsize);
  const int64_t offset = args[1]->AsInt(opt.source + ": storage_offset");
  TorchTensor t;
  t.shape = IntTuple(args[2], opt.source + ": size");
  const std::vector<int64_t> stride = IntTuple(args[3], opt.source + ": stride");
  if (stride.size() != t.shape.size())
    ThrowInput("{}: size {} and stride {} differ in length", opt.source, t.shape, stride);
  t.dtype = st.dtype;
  int64_t n = 1, max_index = offset;
  for (size_t k = 0; k < t.shape.size(); ++k) {
    if (t.shape[k] < 0 || stride[k] < 0)
      ThrowInput("{}: negative size or stride (size {}, stride {})", opt.source, t.shape, stride);
    if (t.shape[k] != 0 && n > (int64_t{1} << 40) / t.shape[k])
      ThrowInput("{}: size {} is too large", opt.source, t.shape);
    n *= t.shape[k];
    if (t.shape[k] > 0) max_index += (t.shape[k] - 1) * stride[k];
  }
  // Stride-0 views (expand) may have more elements than their storage, but not gigabytes of them.
  constexpr int64_t kMaxBroadcast = int64_t{1} << 28;
  if (n > numel && n > kMaxBroadcast)
    ThrowInput("{}: size {} has {} elements, more than its storage of {} and more than {}", opt.source, t.shape, n,
               numel, kMaxBroadcast);
  if (n > 0 && (offset < 0 || max_index >= numel))
    ThrowInput("{}: size {}, stride {} and offset {} reach element {} of a storage of {}", opt.source, t.shape, stride,
               offset, max_index, numel);
  // Walk the tensor in C order through its strides (non-contiguous views are materialised).
  t.data.resize(static_cast<size_t>(n));
  const size_t nd = t.shape.size();
  std::vector<int64_t> idx(nd, 0);
  int64_t at = offset;
  for (int64_t i = 0; i < n; ++i) {
    t.data[i] = ElementToFloat(raw.data() + at * st.elsize, st, big_endian && st.elsize > 1);
    for (size_t k = nd; k-- > 0;) {
      if (++idx[k] < t.shape[k]) {
        at += stride[k];
        break;
      }
      at -= stride[k] * (t.shape[k] - 1);
      idx[k] = 0;
    }
  }
  return t;
}

void SaveTorchTensor(const fs::path& path, const std::vector<int64_t>& shape, const std::vector<float>& data,
                     const std::string& archive_name) {
  if (archive_name.empty() || archive_name.find('/') != std::string::npos)
    ThrowConfig("SaveTorchTensor: archive_name '{}' must be a non-empty name without '/'", archive_name);
  int64_t n = 1;
  for (int64_t d : shape) {
    if (d < 0) Throw("SaveTorchTensor {}: negative dimension in shape {}", path.string(), shape);
    n *= d;
  }
  if (n != static_cast<int64_t>(data.size()))
    Throw("SaveTorchTensor {}: shape {} holds {} values, got {}", path.string(), shape, n, data.size());
  // Contiguous strides as torch computes them (size-0 dimensions count as 1).
  std::vector<int64_t> stride(shape.size(), 1);
  for (size_t k = shape.size(); k-- > 1;) stride[k - 1] = stride[k] * std::max<int64_t>(shape[k], 1);

  using py::Value;
  std::vector<py::ValuePtr> size_items, stride_items;
  for (int64_t d : shape) size_items.push_back(Value::Int(d));
  for (int64_t s : stride) stride_items.push_back(Value::Int(s));
  // The opcode sequence torch's pickler (protocol 2) writes for a plain tensor.
  py::PickleWriter w(2);
  w.SaveGlobal("torch._utils", "_rebuild_tensor_v2");
  w.Op('(');
  w.Save(Value::Tuple({Value::Str("storage"), Value::Global("torch", "FloatStorage"), Value::Str("0"),
                       Value::Str("cpu"), Value::Int(n)}));
  w.Op('Q');  // BINPERSID
  w.Save(Value::Int(0));
  w.Save(Value::Tuple(size_items));
  w.Save(Value::Tuple(stride_items));
  w.Save(Value::Bool(false));  // requires_grad
  w.SaveGlobal("collections", "OrderedDict");
  w.Save(Value::Tuple({}));
  w.Op('R');
  w.Memoize();
  w.Op('t');
  w.Memoize();
  w.Op('R');
  w.Memoize();
  const std::string pkl = w.Finish();

  std::string raw(data.size() * sizeof(float), '\0');
  if (!raw.empty()) std::memcpy(raw.data(), data.data(), raw.size());  // little-endian host, as torch writes
  zip::Writer zw(zip::Style::kTorch);
  zw.Add(archive_name + "/data.pkl", pkl);
  zw.Add(archive_name + "/data/0", raw);
  zw.Add(archive_name + "/version", "3\n");
  WriteFileAtomic(path, zw.Finish());
}

}  // namespace vpr
