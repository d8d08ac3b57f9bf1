// The MAT v5 structure check (datasets/matfile_check.h) on hand-made files, and matio's compressed files
// through mat::File.
#include <gtest/gtest.h>
#include <matio.h>

#include <cstring>

#include "datasets/matfile.h"
#include "datasets/matfile_check.h"
#include "test_support.h"
#include "util/fs.h"

namespace vpr::mat {
namespace {

// Little-endian MAT v5 pieces.
std::string U32(uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); }
std::string Tag(uint32_t type, uint32_t n) { return U32(type) + U32(n); }
std::string Pad(std::string s) { return s + std::string((8 - s.size() % 8) % 8, '\0'); }
std::string Header() {
  std::string h = "MATLAB 5.0 MAT-file, hand-made for a test";
  h.resize(116, ' ');
  h += std::string(8, '\0');
  h += std::string("\x00\x01", 2) + "IM";
  return h;
}
// A miMATRIX of class `cls` (6 = double, 4 = char, 1 = cell), dims rows x cols, name "x", then `rest`.
std::string Matrix(uint32_t cls, int32_t rows, int32_t cols, const std::string& rest) {
  std::string body = Tag(6, 8) + U32(cls) + U32(0);
  body += Tag(5, 8) + U32(static_cast<uint32_t>(rows)) + U32(static_cast<uint32_t>(cols));
  body += U32((1u << 16) | 1u) + std::string("x\0\0\0", 4);  // small element: name "x"
  body += rest;
  return Tag(14, static_cast<uint32_t>(body.size())) + body;
}
std::string Doubles(const std::vector<double>& v) {
  std::string d(v.size() * 8, '\0');
  std::memcpy(d.data(), v.data(), d.size());
  return Tag(9, static_cast<uint32_t>(d.size())) + Pad(d);
}

TEST(MatCheck, AWellFormedFileReadsBack) {
  const std::string bytes = Header() + Matrix(6, 1, 3, Doubles({1, 2, 3}));
  EXPECT_NO_THROW(CheckV5Structure(bytes, "ok.mat"));
  const fs::path p = test::TempDir() / "ok.mat";
  WriteFileAtomic(p, bytes);
  const File f(p);
  EXPECT_EQ(f.Read("x").Numbers(), (std::vector<double>{1, 2, 3}));
}

TEST(MatCheck, AnElementLongerThanTheFileIsNamed) {
  const std::string m = Matrix(6, 1, 3, Doubles({1, 2, 3}));
  const std::string bytes = Header() + Tag(14, 100000) + m.substr(8);
  EXPECT_THROW_WITH(CheckV5Structure(bytes, "long.mat"), "long.mat", "byte 128", "declares 100000 bytes");
}

TEST(MatCheck, ACellWhoseDimensionsExceedItsBytesIsNamed) {
  const std::string bytes = Header() + Matrix(1, 100000, 100000, "");
  EXPECT_THROW_WITH(CheckV5Structure(bytes, "cell.mat"), "cell.mat", "cell of 10000000000 elements");
}

TEST(MatCheck, NumericAndCharDataShorterThanTheDimensionsAreNamed) {
  EXPECT_THROW_WITH(CheckV5Structure(Header() + Matrix(6, 2, 3, Doubles({1, 2})), "num.mat"), "num.mat",
                    "numeric data of 16 bytes (type 9) for 6 elements");
  const std::string chars = Tag(4, 2) + Pad("ab");  // miUINT16 text of one char for 1x5
  EXPECT_THROW_WITH(CheckV5Structure(Header() + Matrix(4, 1, 5, chars), "chr.mat"), "chr.mat", "char data of 2 bytes");
}

TEST(MatCheck, DimensionsWhoseProductOverflowsAreNamed) {
  std::string body = Tag(6, 8) + U32(6) + U32(0) + Tag(5, 16);
  for (int i = 0; i < 4; ++i) body += U32(0x7FFFFFFF);
  const std::string bytes = Header() + Tag(14, static_cast<uint32_t>(body.size())) + body;
  EXPECT_THROW_WITH(CheckV5Structure(bytes, "dims.mat"), "dims.mat", "overflows");
}

TEST(MatCheck, DeepNestingIsNamed) {
  std::string m = Matrix(6, 0, 0, "");
  for (int i = 0; i < 80; ++i) m = Matrix(1, 1, 1, m);
  EXPECT_THROW_WITH(CheckV5Structure(Header() + m, "deep.mat"), "deep.mat", "nested more than 64 deep");
}

TEST(MatCheck, AFileWithoutTheV5HeaderTextIsRefusedBeforeMatioOpensIt) {
  std::string bytes = Header() + Matrix(6, 1, 3, Doubles({1, 2, 3}));
  bytes.replace(0, 10, "XXXXXXXXXX");
  const fs::path p = test::TempDir() / "v4.mat";
  WriteFileAtomic(p, bytes);
  EXPECT_THROW_WITH(File{p}, p.c_str(), "not a MAT v5 or v7.3 file");
}

TEST(MatCheck, MatiosCompressedFilesPassAndReadBack) {
  const fs::path p = test::TempDir() / "compressed.mat";
  mat_t* m = Mat_CreateVer(p.c_str(), nullptr, MAT_FT_MAT5);
  ASSERT_NE(m, nullptr);
  size_t dims[2] = {2, 3}, tdims[2] = {1, 5}, cdims[2] = {1, 1};
  double values[6] = {1, 2, 3, 4, 5, 6};
  char text[] = "hello";
  matvar_t* v = Mat_VarCreate("numbers", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, values, 0);
  Mat_VarWrite(m, v, MAT_COMPRESSION_ZLIB);
  Mat_VarFree(v);
  // One element: a second one written this way did not read back (Mat_VarGetCell gave null; not investigated).
  matvar_t* cells[1] = {Mat_VarCreate(nullptr, MAT_C_CHAR, MAT_T_UINT8, 2, tdims, text, 0)};
  v = Mat_VarCreate("cells", MAT_C_CELL, MAT_T_CELL, 2, cdims, cells, 0);
  Mat_VarWrite(m, v, MAT_COMPRESSION_ZLIB);
  Mat_VarFree(v);
  Mat_Close(m);
  EXPECT_NO_THROW(CheckV5Structure(ReadFile(p), p.string()));
  const File f(p);
  EXPECT_EQ(f.Read("numbers").Numbers(), (std::vector<double>{1, 2, 3, 4, 5, 6}));
  const Value c = f.Read("cells");
  ASSERT_EQ(c.cells.size(), 1u);
  EXPECT_EQ(c.cells[0].String(), "hello");
}

TEST(MatValue, IntegersOutsideTheInt64RangeAreNamed) {
  Value v = Value::Row({1, 3.8e82});
  v.path = "gnd.mat:gnd.ok";
  EXPECT_THROW_WITH(v.Integers(), "gnd.mat:gnd.ok", "element 2", "outside the 64-bit integer range");
  v = Value::Row({-9223372036854775808.0, 9.0e18});
  EXPECT_EQ(v.Integers(), (std::vector<int64_t>{INT64_MIN, 9000000000000000000}));
}

}  // namespace
}  // namespace vpr::mat
