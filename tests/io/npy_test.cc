// .npy reader/writer: Python-made fixtures (tests/data/io/README.md) and round trips for every dtype.
#include <gtest/gtest.h>

#include <cstring>

#include "io/npy.h"
#include "io/zip.h"
#include "test_support.h"
#include "util/error.h"

namespace vpr {
namespace {

fs::path Data(const std::string& name) { return test::DataDir() / "io" / name; }

TEST(Npy, MslsStylePositivesObjectArray) {
  const py::NdArray a = LoadNpy(Data("msls_pidx.npy"));
  ASSERT_TRUE(a.is_object());
  ASSERT_EQ(a.shape, (std::vector<int64_t>{4}));
  EXPECT_EQ(a.objects[0]->AsArray("p0").ToInt64s("p0"), (std::vector<int64_t>{3, 1, 4}));
  EXPECT_TRUE(a.objects[1]->AsArray("p1").ToInt64s("p1").empty());
  EXPECT_EQ(a.objects[1]->array.dtype, "<i8");
  EXPECT_EQ(a.objects[3]->AsArray("p3").ToInt64s("p3"), (std::vector<int64_t>{9, 2, 6, 5, 35}));
}

TEST(Npy, VprBenchStyleGroundTruth) {
  // np.array([[0, [0, 1]], [1, [1, 2, 3]], [2, [5]]], dtype=object): shape (3, 2), rows [query, [refs]].
  const py::NdArray a = LoadNpy(Data("vprbench_gt.npy"));
  ASSERT_EQ(a.shape, (std::vector<int64_t>{3, 2}));
  EXPECT_EQ(a.objects[2]->AsInt("q"), 1);
  std::vector<int64_t> refs;
  for (const py::ValuePtr& r : a.objects[3]->AsSeq("refs")) refs.push_back(r->AsInt("ref"));
  EXPECT_EQ(refs, (std::vector<int64_t>{1, 2, 3}));
  EXPECT_EQ(a.objects[5]->AsSeq("refs")[0]->AsInt("ref"), 5);
}

TEST(Npy, UnicodeStrings) {
  const py::NdArray a = LoadNpy(Data("strings_u.npy"));
  EXPECT_EQ(a.dtype, "<U14");
  EXPECT_EQ(a.ToStrings("s"), (std::vector<std::string>{"database/a.jpg", "caf\xc3\xa9", "\xe6\x9d\xb1\xe4\xba\xac/x.png"}));
}

TEST(Npy, FortranOrderIsTransposedToC) {
  const py::NdArray a = LoadNpy(Data("f64_fortran.npy"));
  EXPECT_TRUE(a.fortran_order);
  EXPECT_EQ(a.shape, (std::vector<int64_t>{3, 4}));
  std::vector<double> want;
  for (int i = 0; i < 12; ++i) want.push_back(1.5 * i);  // np.arange(12).reshape(3, 4) * 1.5
  EXPECT_EQ(a.ToDoubles("f"), want);
  const py::NdArray b = LoadNpy(Data("f32_fortran3d.npy"));
  std::vector<float> want3;
  for (int i = 0; i < 24; ++i) want3.push_back(static_cast<float>(i));
  EXPECT_EQ(b.ToFloats("f3"), want3);
}

TEST(Npy, WriterMatchesNumpyBytes) {
  // numpy 1.24 np.save writes the same header bytes (growth padding included).
  const py::NdArray a = LoadNpy(Data("f64_fortran.npy"));
  const fs::path out = test::TempDir() / "again.npy";
  SaveNpy(out, a);
  EXPECT_EQ(ReadFile(out), ReadFile(Data("f64_fortran.npy")));
  const py::NdArray s = LoadNpy(Data("strings_u.npy"));
  SaveNpy(out, s);
  EXPECT_EQ(ReadFile(out), ReadFile(Data("strings_u.npy")));
}

template <typename T>
py::NdArray Make(const std::string& dtype, std::vector<int64_t> shape, const std::vector<T>& v) {
  py::NdArray a;
  a.dtype = dtype;
  a.shape = std::move(shape);
  a.data.assign(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  return a;
}

TEST(Npy, RoundTripEveryDtype) {
  const fs::path dir = test::TempDir();
  std::vector<py::NdArray> arrays = {
      Make<float>("<f4", {2, 2}, {1.5f, -2, 0, 3}),
      Make<double>("<f8", {3}, {1e-300, -0.5, 7}),
      Make<uint16_t>("<f2", {2}, {0x3c00, 0xc000}),
      Make<int64_t>("<i8", {2}, {-(int64_t{1} << 50), 9}),
      Make<int32_t>("<i4", {1, 3}, {-1, 0, 1}),
      Make<int16_t>("<i2", {2}, {-300, 300}),
      Make<int8_t>("|i1", {2}, {-5, 5}),
      Make<uint8_t>("|u1", {3}, {0, 128, 255}),
      Make<uint16_t>("<u2", {1}, {65535}),
      Make<uint32_t>("<u4", {1}, {4000000000u}),
      Make<uint64_t>("<u8", {1}, {uint64_t{1} << 62}),
      Make<uint8_t>("|b1", {3}, {1, 0, 1}),
      py::NdArray::FromStrings({2}, {"x", "\xc3\xbc\xc3\xbc"}),
      Make<char>("|S3", {2}, {'a', 'b', 'c', 'd', 0, 0}),
      Make<double>("<f8", {}, {42.0}),
      Make<float>("<f4", {0, 4}, {}),
  };
  arrays.push_back(py::NdArray::FromObjects(
      {3}, {py::Value::Array(py::NdArray::FromInt64s({2}, {1, 2})), py::Value::Str("s"), py::Value::None()}));
  for (size_t i = 0; i < arrays.size(); ++i) {
    const py::NdArray& a = arrays[i];
    SCOPED_TRACE(a.dtype);
    const fs::path p = dir / fmt::format("a{}.npy", i);
    SaveNpy(p, a);
    const std::string bytes = ReadFile(p);
    const size_t header = bytes.find('\n') + 1;
    EXPECT_EQ(header % 64, 0u);
    const py::NdArray b = LoadNpy(p);
    EXPECT_EQ(b.dtype, a.dtype);
    EXPECT_EQ(b.shape, a.shape);
    if (a.is_object()) {
      ASSERT_EQ(b.objects.size(), 3u);
      EXPECT_EQ(b.objects[0]->AsArray("o").ToInt64s("o"), (std::vector<int64_t>{1, 2}));
      EXPECT_EQ(b.objects[1]->AsStr("o"), "s");
      EXPECT_TRUE(b.objects[2]->IsNone());
    } else {
      EXPECT_EQ(b.data, a.data);
    }
  }
  EXPECT_EQ(LoadNpy(dir / "a12.npy").ToStrings("u"), (std::vector<std::string>{"x", "\xc3\xbc\xc3\xbc"}));
  EXPECT_EQ(LoadNpy(dir / "a13.npy").ToStrings("s"), (std::vector<std::string>{"abc", "d"}));
  EXPECT_EQ(LoadNpy(dir / "a2.npy").ToDoubles("h"), (std::vector<double>{1, -2}));
  EXPECT_EQ(LoadNpy(dir / "a10.npy").ToInt64s("u8"), (std::vector<int64_t>{int64_t{1} << 62}));
}

TEST(Npy, Format2And3Headers) {
  // Version 2.0 / 3.0 use a 4-byte header length; build one by hand from a version 1.0 file.
  const std::string v1 = ReadFile(Data("f64_fortran.npy"));
  const uint16_t hl = static_cast<uint8_t>(v1[8]) | (static_cast<uint8_t>(v1[9]) << 8);
  for (int major : {2, 3}) {
    std::string v = v1.substr(0, 6);
    v.push_back(static_cast<char>(major));
    v.push_back(0);
    const uint32_t hl4 = hl - 2;  // keep the data at the same offset
    v.append(reinterpret_cast<const char*>(&hl4), 4);
    v += v1.substr(10, hl - 2);
    v += v1.substr(10 + hl);
    const fs::path p = test::TempDir() / "v.npy";
    WriteFileAtomic(p, v);
    EXPECT_EQ(LoadNpy(p).ToDoubles("v")[5], 1.5 * 5);
  }
}

TEST(Npy, CompressedNpzMembers) {
  // np.savez_compressed: a plain zip with deflated .npy members.
  const zip::Reader z = zip::Reader::Open(Data("arrays_compressed.npz"));
  ASSERT_EQ(z.entries().size(), 2u);
  EXPECT_EQ(z.entries()[0].method, 8);
  EXPECT_EQ(ParseNpy(z.Read("ids.npy"), "ids.npy").ToInt64s("ids"), (std::vector<int64_t>{0, 3, 6, 9, 12}));
  EXPECT_EQ(ParseNpy(z.Read("names.npy"), "names.npy").ToStrings("names"), (std::vector<std::string>{"x", "yz"}));
}

TEST(Npy, ErrorsNameTheFile) {
  const fs::path dir = test::TempDir();
  WriteFileAtomic(dir / "junk.npy", "hello world");
  EXPECT_THROW_WITH(LoadNpy(dir / "junk.npy"), "junk.npy", "not a .npy");
  std::string s = ReadFile(Data("f64_fortran.npy"));
  WriteFileAtomic(dir / "short.npy", s.substr(0, s.size() - 8));
  EXPECT_THROW_WITH(LoadNpy(dir / "short.npy"), "short.npy", "needs 96 bytes", "has 88");
  std::string structured = s;
  const size_t at = structured.find("'<f8'");
  structured.replace(at, 5, "[('a', '<f8')]");
  structured.erase(structured.find('\n') - 9, 9);
  WriteFileAtomic(dir / "structured.npy", structured);
  EXPECT_THROW_WITH(LoadNpy(dir / "structured.npy"), "structured.npy", "structured dtypes");
  // An object array whose payload names a forbidden global is refused by the restricted unpickler.
  std::string o = ReadFile(Data("msls_pidx.npy"));
  const size_t g = o.find("numpy.core.multiarray\n_reconstruct");
  ASSERT_NE(g, std::string::npos);
  o.replace(g, 34, "os\nsystem");
  WriteFileAtomic(dir / "evil.npy", o);
  EXPECT_THROW_WITH(LoadNpy(dir / "evil.npy"), "evil.npy", "'os.system'");
}

}  // namespace
}  // namespace vpr
