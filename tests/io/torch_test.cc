// torch.save archives and the zip layer: the parity fixture's c_centers.pt, byte-exact re-saving, strided
// and non-float storages, newer-format wrappers, and malformed archives.
#include <gtest/gtest.h>

#include <cstring>

#include "io/hdf5.h"
#include "io/pickle.h"
#include "io/torch_pt.h"
#include "io/zip.h"
#include "test_support.h"
#include "util/error.h"

namespace vpr {
namespace {

fs::path FixtureCenters() {
  return test::SegvladDevDir() / "inputs/cache/vocabulary/dinov2_vitg14/l31_value_c32/synthdev/c_centers.pt";
}

TEST(TorchPt, ParityFixtureMatchesReferenceOutputs) {
  const TorchTensor t = LoadTorchTensor(FixtureCenters());
  EXPECT_EQ(t.shape, (std::vector<int64_t>{32, 64}));
  EXPECT_EQ(t.dtype, "float32");
  h5::DatasetInfo info;
  const std::vector<float> ref =
      h5::File::OpenRead(test::SegvladDevDir() / "reference_outputs.h5").ReadFloats("/inputs/c_centers", &info);
  EXPECT_EQ(info.dims, (std::vector<int64_t>{32, 64}));
  EXPECT_EQ(t.data, ref);  // bit-identical: both are the same float32 values
}

TEST(TorchPt, SaveReproducesTorchSaveBytes) {
  // Re-saving the fixture's tensor under its archive name gives the very bytes torch.save wrote.
  const TorchTensor t = LoadTorchTensor(FixtureCenters());
  const fs::path out = test::TempDir() / "c_centers.pt";
  SaveTorchTensor(out, t.shape, t.data, "c_centers");
  EXPECT_EQ(ReadFile(out), ReadFile(FixtureCenters()));
}

TEST(TorchPt, RoundTripShapes) {
  const fs::path dir = test::TempDir();
  for (const std::vector<int64_t>& shape :
       {std::vector<int64_t>{5}, std::vector<int64_t>{2, 3, 4}, std::vector<int64_t>{}, std::vector<int64_t>{0, 3},
        std::vector<int64_t>{1, 300}}) {
    int64_t n = 1;
    for (int64_t d : shape) n *= d;
    std::vector<float> v(n);
    for (int64_t i = 0; i < n; ++i) v[i] = 0.25f * static_cast<float>(i) - 3.0f;
    const fs::path p = dir / "t.pt";
    SaveTorchTensor(p, shape, v);
    const TorchTensor t = LoadTorchTensor(p);
    EXPECT_EQ(t.shape, shape);
    EXPECT_EQ(t.data, v);
    // Members start at 64-byte boundaries, as torch requires for mmap loading.
    const zip::Reader zr = zip::Reader::Open(p);
    EXPECT_EQ(zr.entries().size(), 3u);
    EXPECT_EQ(zr.Read("archive/version"), "3\n");
  }
  EXPECT_THROW_WITH(SaveTorchTensor(dir / "bad.pt", {2, 2}, {1, 2, 3}), "bad.pt", "holds 4 values, got 3");
}

// A torch-style archive with a hand-written data.pkl: `body` writes the tensor expression.
struct Archive {
  std::string byteorder;  // empty: no byteorder member
  std::map<std::string, std::string> storages;
};

std::string StorageRaw(const std::vector<double>& v) {
  std::string s(v.size() * 8, '\0');
  std::memcpy(s.data(), v.data(), s.size());
  return s;
}

py::ValuePtr Pid(const std::string& type, const std::string& key, int64_t numel) {
  using py::Value;
  return Value::Tuple({Value::Str("storage"), Value::Global("torch", type), Value::Str(key), Value::Str("cpu"),
                       Value::Int(numel)});
}

// _rebuild_tensor_v2(pid, offset, size, stride, False, OrderedDict())
void WriteRebuild(py::PickleWriter& w, const py::ValuePtr& pid, int64_t offset, const std::vector<int64_t>& size,
                  const std::vector<int64_t>& stride) {
  using py::Value;
  std::vector<py::ValuePtr> s, st;
  for (int64_t x : size) s.push_back(Value::Int(x));
  for (int64_t x : stride) st.push_back(Value::Int(x));
  w.SaveGlobal("torch._utils", "_rebuild_tensor_v2");
  w.Op('(');
  w.Save(pid);
  w.Op('Q');
  w.Save(Value::Int(offset));
  w.Save(Value::Tuple(s));
  w.Save(Value::Tuple(st));
  w.Save(Value::Bool(false));
  w.SaveGlobal("collections", "OrderedDict");
  w.Save(Value::Tuple({}));
  w.Op('R');
  w.Op('t');
  w.Op('R');
}

fs::path WriteArchive(const std::string& name, const std::string& pkl, const Archive& a) {
  zip::Writer zw(zip::Style::kTorch);
  zw.Add("x/data.pkl", pkl);
  if (!a.byteorder.empty()) zw.Add("x/byteorder", a.byteorder);
  for (const auto& [k, v] : a.storages) zw.Add("x/data/" + k, v);
  zw.Add("x/version", "3\n");
  const fs::path p = test::TempDir() / name;
  WriteFileAtomic(p, zw.Finish());
  return p;
}

TEST(TorchPt, StridesOffsetAndDoubleStorage) {
  // Storage [0..7] as float64; a (3, 2) view at offset 1 with stride (1, 3): element (i, j) = 1 + i + 3j.
  py::PickleWriter w(2);
  WriteRebuild(w, Pid("DoubleStorage", "0", 8), 1, {3, 2}, {1, 3});
  const fs::path p = WriteArchive("strided.pt", w.Finish(), {"", {{"0", StorageRaw({0, 1, 2, 3, 4, 5, 6, 7})}}});
  const TorchTensor t = LoadTorchTensor(p);
  EXPECT_EQ(t.dtype, "float64");
  EXPECT_EQ(t.shape, (std::vector<int64_t>{3, 2}));
  EXPECT_EQ(t.data, (std::vector<float>{1, 4, 2, 5, 3, 6}));
}

TEST(TorchPt, BigEndianByteorderAndNewerWrappers) {
  // Newer torch: _rebuild_from_type_v2(_rebuild_tensor_v2, Tensor, (args), {}) and a byteorder member.
  using py::Value;
  py::PickleWriter w(2);
  w.SaveGlobal("torch._tensor", "_rebuild_from_type_v2");
  w.Op('(');
  w.SaveGlobal("torch._utils", "_rebuild_tensor_v2");
  w.SaveGlobal("torch", "Tensor");
  w.Op('(');
  w.Save(Pid("FloatStorage", "7", 2));
  w.Op('Q');
  w.Save(Value::Int(0));
  w.Save(Value::Tuple({Value::Int(2)}));
  w.Save(Value::Tuple({Value::Int(1)}));
  w.Save(Value::Bool(false));
  w.SaveGlobal("collections", "OrderedDict");
  w.Save(Value::Tuple({}));
  w.Op('R');
  w.Op('t');
  w.Save(Value::Dict({}));
  w.Op('t');
  w.Op('R');
  const std::string be("\x3f\xc0\x00\x00\xc0\x20\x00\x00", 8);  // 1.5, -2.5 big-endian
  const TorchTensor t = LoadTorchTensor(WriteArchive("be.pt", w.Finish(), {"big\n", {{"7", be}}}));
  EXPECT_EQ(t.data, (std::vector<float>{1.5f, -2.5f}));
  // Parameters: _rebuild_parameter(tensor, requires_grad, hooks); half storage.
  py::PickleWriter w2(2);
  w2.SaveGlobal("torch._utils", "_rebuild_parameter");
  w2.Op('(');
  WriteRebuild(w2, Pid("HalfStorage", "0", 2), 0, {2}, {1});
  w2.Save(Value::Bool(true));
  w2.SaveGlobal("collections", "OrderedDict");
  w2.Save(Value::Tuple({}));
  w2.Op('R');
  w2.Op('t');
  w2.Op('R');
  const TorchTensor h =
      LoadTorchTensor(WriteArchive("half.pt", w2.Finish(), {"little", {{"0", std::string("\x00\x3c\x00\xb8", 4)}}}));
  EXPECT_EQ(h.dtype, "float16");
  EXPECT_EQ(h.data, (std::vector<float>{1.0f, -0.5f}));
}

TEST(TorchPt, ErrorsNameTheFileAndTheProblem) {
  const fs::path dir = test::TempDir();
  // Legacy serialization: a bare pickle stream starting with torch's magic number.
  WriteFileAtomic(dir / "legacy.pt", std::string("\x80\x02\x8a\x0a\x6c\xfc\x9c\x46\xf9\x20\x6a\xa8\x50\x19.", 15));
  EXPECT_THROW_WITH(LoadTorchTensor(dir / "legacy.pt"), "legacy.pt", "legacy torch serialization");
  WriteFileAtomic(dir / "text.pt", "hello");
  EXPECT_THROW_WITH(LoadTorchTensor(dir / "text.pt"), "text.pt", "not a torch.save archive");
  // Storage member missing / too small; out-of-range view.
  {
    py::PickleWriter w(2);
    WriteRebuild(w, Pid("FloatStorage", "0", 4), 0, {4}, {1});
    const std::string pkl = w.Finish();
    EXPECT_THROW_WITH(LoadTorchTensor(WriteArchive("missing.pt", pkl, {})), "missing.pt", "no member 'x/data/0'");
    EXPECT_THROW_WITH(LoadTorchTensor(WriteArchive("small.pt", pkl, {"", {{"0", std::string(12, '\0')}}})),
                      "small.pt", "has 12 bytes, expected 4 x 4");
  }
  {
    py::PickleWriter w(2);
    WriteRebuild(w, Pid("FloatStorage", "0", 4), 2, {2, 2}, {2, 1});
    EXPECT_THROW_WITH(LoadTorchTensor(WriteArchive("view.pt", w.Finish(), {"", {{"0", std::string(16, '\0')}}})),
                      "view.pt", "reach element 5 of a storage of 4");
  }
  {  // A state dict is not a single tensor.
    py::PickleWriter w(2);
    w.Save(py::Value::Dict({}));
    EXPECT_THROW_WITH(LoadTorchTensor(WriteArchive("dict.pt", w.Finish(), {})), "dict.pt", "holds a dict",
                      "single tensor");
  }
  {  // A forbidden global inside data.pkl.
    py::PickleWriter w(2);
    w.SaveGlobal("os", "system");
    EXPECT_THROW_WITH(LoadTorchTensor(WriteArchive("evil.pt", w.Finish(), {})), "evil.pt", "x/data.pkl",
                      "'os.system'");
  }
}

TEST(Zip, PlainArchivesStoredAndDeflated) {
  zip::Writer w;
  const std::string big(5000, 'a');
  w.Add("a.txt", "hello");
  w.Add("dir/b.bin", big, /*deflate=*/true);
  w.Add("empty", "");
  const std::string bytes = w.Finish();
  EXPECT_LT(bytes.size(), 1000u);  // the deflated member is small
  const zip::Reader r(bytes, "mem.zip");
  ASSERT_EQ(r.entries().size(), 3u);
  EXPECT_EQ(r.entries()[1].method, 8);
  EXPECT_EQ(r.Read("a.txt"), "hello");
  EXPECT_EQ(r.Read("dir/b.bin"), big);
  EXPECT_EQ(r.Read("empty"), "");
  EXPECT_EQ(zip::Crc32("hello"), 0x3610a686u);
  EXPECT_THROW_WITH(r.Read("nope"), "mem.zip", "no member 'nope'", "a.txt");
  // A flipped data byte is caught by the CRC check.
  std::string bad = bytes;
  bad[bad.find("hello")] = 'j';
  EXPECT_THROW_WITH(zip::Reader(bad, "bad.zip").Read("a.txt"), "bad.zip", "CRC-32 mismatch");
  // Saturated (ZIP64) sizes in the end record are refused clearly.
  std::string z64 = bytes;
  const size_t end = z64.rfind("PK\x05\x06");
  z64[end + 10] = z64[end + 11] = '\xff';
  z64[end + 8] = z64[end + 9] = '\xff';
  EXPECT_THROW_WITH(zip::Reader(z64, "z64.zip"), "z64.zip", "ZIP64");
  EXPECT_THROW_WITH(zip::Reader("PK\x03\x04 not really", "t.zip"), "t.zip", "not a zip archive");
  // Truncations never crash.
  for (size_t n = 0; n < bytes.size(); n += 7) {
    try {
      const zip::Reader t(bytes.substr(0, n), "trunc.zip");
      for (const zip::Entry& e : t.entries()) t.Read(e);
    } catch (const InputError&) {
    }
  }
}

}  // namespace
}  // namespace vpr
