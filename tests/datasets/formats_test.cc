// File formats read by the adapters: MAT files (matio), CSV, Baidu .camera, OOI annotations and masks.
#include <gtest/gtest.h>

#include <cmath>

#include "datasets/camera.h"
#include "datasets/csv.h"
#include "datasets/matfile.h"
#include "datasets/ooi.h"
#include "io/npy.h"
#include "test_support.h"

namespace vpr {
namespace {

TEST(MatFile, WriteReadRoundTrip) {
  const fs::path f = test::TempDir() / "x.mat";
  using mat::Value;
  const Value s = Value::Struct(1, 1, {"names", "utm", "n", "label"},
                                {Value::CellColumn({"a/b.jpg", "c.jpg"}), Value::Matrix(2, 2, {1, 2, 3, 4}),
                                 Value::Number(2), Value::Str("test")});
  mat::WriteMatFile(f, {{"dbStruct", s}, {"empty", Value::Matrix(0, 0, {})}});
  const mat::File m(f);
  EXPECT_EQ(m.VariableNames(), (std::vector<std::string>{"dbStruct", "empty"}));
  const Value r = m.Read("dbStruct");
  EXPECT_EQ(r.kind, mat::Kind::kStruct);
  EXPECT_EQ(r.Field("names").Strings(), (std::vector<std::string>{"a/b.jpg", "c.jpg"}));
  EXPECT_EQ(r.Field("utm").dims, (std::vector<size_t>{2, 2}));
  EXPECT_EQ(r.Field("utm").Numbers(), (std::vector<double>{1, 2, 3, 4}));
  EXPECT_EQ(r.Field("n").Scalar(), 2.0);
  EXPECT_EQ(r.Field("label").String(), "test");
  EXPECT_EQ(m.Read("empty").numel(), 0u);
  EXPECT_THROW_WITH(r.Field("utmQ"), "x.mat:dbStruct", "no field 'utmQ'", "names, utm, n, label");
  EXPECT_THROW_WITH(m.Read("gnd"), "no variable 'gnd'", "dbStruct, empty");
  EXPECT_THROW_WITH(r.Field("label").Numbers(), "x.mat:dbStruct.label", "expected a numeric array", "char array");
  EXPECT_THROW_WITH(mat::File(test::TempDir() / "none.mat"), "none.mat", "does not exist");
}

TEST(MatFile, ReadsFilesWrittenByScipy) {
  // tests/data/datasets/README.md: written by scipy.io.savemat (MATLAB-style cells of char rows).
  const mat::File m(test::DataDir() / "datasets" / "pitts_scipy.mat");
  const mat::Value s = m.Read("dbStruct");
  EXPECT_EQ(s.Field("dbImageFns").Strings(),
            (std::vector<std::string>{"000/000829_pitch1_yaw1.jpg", "000/000829_pitch1_yaw2.jpg",
                                      "001/001000_pitch1_yaw1.jpg"}));
  EXPECT_EQ(s.Field("qImageFns").Strings()[1], "queries_real/000/000546_pitch1_yaw2.jpg");
  EXPECT_EQ(s.Field("utmDb").dims, (std::vector<size_t>{2, 3}));
  EXPECT_DOUBLE_EQ(s.Field("utmDb").Numbers()[2], 584220.0);  // column-major: easting of image 1
  EXPECT_EQ(s.Field("whichSet").String(), "test");
  EXPECT_EQ(s.Field("posDistThr").Scalar(), 25.0);

  const mat::File g(test::DataDir() / "datasets" / "gnd_scipy.mat");
  const mat::Value gnd = g.Read("gnd");
  EXPECT_EQ(gnd.numel(), 2u);
  EXPECT_EQ(gnd.Field("easy", 0).Integers(), (std::vector<int64_t>{1, 3}));
  EXPECT_TRUE(gnd.Field("junk", 0).Integers().empty());
  EXPECT_EQ(gnd.Field("bbx", 0).Numbers()[0], 10.5);
  EXPECT_THROW_WITH(gnd.Field("easy", 2), "struct element 3", "has 2");
}

TEST(Csv, QuotesHeadersAndBlankLines) {
  const fs::path f = test::TempDir() / "t.csv";
  WriteFileAtomic(f, ",key,easting,northing\r\n0,\"a,b\",1.5,2\r\n\r\n1,\"say \"\"hi\"\"\",3,4\n2,c,5,6");
  const CsvTable t = ReadCsv(f);
  EXPECT_EQ(t.header, (std::vector<std::string>{"", "key", "easting", "northing"}));
  ASSERT_EQ(t.rows.size(), 3u);
  EXPECT_EQ(t.rows[0][1], "a,b");
  EXPECT_EQ(t.rows[1][1], "say \"hi\"");
  EXPECT_EQ(t.rows[2][3], "6");
  EXPECT_EQ(t.Column("easting"), 2u);
  EXPECT_THROW_WITH(t.Column("utm_x"), "t.csv", "no column 'utm_x'", "key, easting, northing");
  const fs::path g = test::TempDir() / "n.csv";
  WriteFileAtomic(g, "a.jpg,1,2\nb.jpg,3,4\n");
  EXPECT_TRUE(ReadCsv(g).header.empty());  // the second field of the first row is a number: no header
  EXPECT_EQ(ReadCsv(g).rows.size(), 2u);
}

TEST(BaiduCamera, ReadsTheNineLineFormat) {
  const fs::path f = test::TempDir() / "x.camera";
  // K, zeros, R (a rotation about z by 90 degrees), centre, size.
  WriteFileAtomic(f,
                  "1000 0 320\n0 1000 240\n0 0 1\n0 0 0\n0 -1 0\n1 0 0\n0 0 1\n12.5 -3 1.75\n640 480\n");
  const BaiduCamera c = ReadBaiduCamera(f);
  EXPECT_EQ(c.centre, (std::array<double, 3>{12.5, -3, 1.75}));
  EXPECT_EQ(c.width, 640);
  EXPECT_EQ(c.K[0][2], 320);
  // scipy: Rotation.from_matrix(R).as_euler('zyx', degrees=True) = [90, 0, 0].
  const auto e = EulerZyxDegrees(c.R);
  EXPECT_NEAR(e[0], 90.0, 1e-12);
  EXPECT_NEAR(e[1], 0.0, 1e-12);
  EXPECT_NEAR(e[2], 0.0, 1e-12);
  WriteFileAtomic(f, "1000 0 320\n0 1000 240\n0 0 1\n0 0 0\n1 0 0\n");
  EXPECT_THROW_WITH(ReadBaiduCamera(f), "x.camera", "5 non-empty lines, expected 9");
  WriteFileAtomic(f, "1000 0 320\n0 1000 240\n0 0 1\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n1 2\n640 480\n");
  EXPECT_THROW_WITH(ReadBaiduCamera(f), "x.camera line 8", "expected 3 numbers, found 2");
}

TEST(BaiduCamera, EulerAnglesMatchScipy) {
  // R = Rotation.from_euler('zyx', [30, -20, 10], degrees=True).as_matrix(), printed by scipy 1.10; its
  // as_euler('zyx', degrees=True) gives back [30, -20, 10].
  const std::array<std::array<double, 3>, 3> R = {{{0.81379768, -0.46984631, -0.34202014},
                                                   {0.44096961, 0.88256412, -0.16317591},
                                                   {0.37852231, -0.01802831, 0.92541658}}};
  const auto e = EulerZyxDegrees(R);
  EXPECT_NEAR(e[0], 30.0, 1e-6);
  EXPECT_NEAR(e[1], -20.0, 1e-6);
  EXPECT_NEAR(e[2], 10.0, 1e-6);
  const auto back = RotationFromEulerZyxDegrees(30, -20, 10);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(back[i][j], R[i][j], 1e-8);
  // Gimbal lock (b = 90): scipy sets the third angle to zero and returns [30, 90, 0].
  const auto g = EulerZyxDegrees(RotationFromEulerZyxDegrees(30, 90, 0));
  EXPECT_NEAR(g[0], 30.0, 1e-6);
  EXPECT_NEAR(g[1], 90.0, 1e-6);
  EXPECT_NEAR(g[2], 0.0, 1e-6);
}

TEST(Ooi, RasterisesBoxesAndPolygonsAtPixelCentres) {
  // A 4x4 SAM grid for an 8x8 annotation: SAM pixel x has centre (x + 0.5) * 2 = 1, 3, 5, 7.
  const auto box = RasteriseBox({2, 0, 6, 4}, 8, 8, 4, 4);
  // u in [2, 6): columns 1 (3) and 2 (5); v in [0, 4): rows 0 (1) and 1 (3).
  const std::vector<uint8_t> want_box = {0, 1, 1, 0, 0, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  EXPECT_EQ(box, want_box);
  // Triangle (0,0) (8,0) (0,8): centres with u + v < 8 are inside (u + v = 8 lies on the hypotenuse and
  // falls outside by the half-open rule).
  const auto tri = RasterisePolygon({{0, 0}, {8, 0}, {0, 8}}, 8, 8, 4, 4);
  const std::vector<uint8_t> want_tri = {1, 1, 1, 0, 1, 1, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0};
  EXPECT_EQ(tri, want_tri);
  // Nearest resampling 2x2 -> 4x4 repeats each source pixel.
  const auto up = ResampleMask({1, 0, 0, 1}, 2, 2, 4, 4);
  EXPECT_EQ(up, (std::vector<uint8_t>{1, 1, 0, 0, 1, 1, 0, 0, 0, 0, 1, 1, 0, 0, 1, 1}));
}

TEST(Ooi, MaskFilesPgmPbmAndNpy) {
  const fs::path d = test::TempDir();
  const std::vector<uint8_t> m = {0, 1, 1, 0, 0, 1};
  WritePgmMask(d / "m.pgm", m, 3, 2);
  int w = 0, h = 0;
  EXPECT_EQ(ReadMaskFile(d / "m.pgm", &w, &h), m);
  EXPECT_EQ(w, 3);
  EXPECT_EQ(h, 2);
  WriteFileAtomic(d / "a.pbm", "P1\n# comment\n3 2\n011\n001\n");
  EXPECT_EQ(ReadMaskFile(d / "a.pbm", &w, &h), (std::vector<uint8_t>{0, 1, 1, 0, 0, 1}));
  SaveNpy(d / "m.npy", py::NdArray::FromInt64s({2, 3}, {0, 1, 1, 0, 0, 1}));
  EXPECT_EQ(ReadMaskFile(d / "m.npy", &w, &h), m);
  WriteFileAtomic(d / "x.png", "not really");
  EXPECT_THROW_WITH(ReadMaskFile(d / "x.png", &w, &h), "x.png", "use .npy, .pgm or .pbm");
}

TEST(Ooi, AnnotationFileAndErrors) {
  const fs::path d = test::TempDir();
  WritePgmMask(d / "masks" / "o3.pgm", std::vector<uint8_t>(640 * 480, 1), 640, 480);
  WriteFileAtomic(d / "a.json", R"({"format": "vprbench-ooi/1", "coordinates": [1280, 960], "objects": [
    {"id": "o1", "image": "x.jpg", "box": [0, 0, 640, 480], "positives": ["p.jpg", 3, "17"]},
    {"id": "o2", "image": "y.jpg", "polygon": [[0, 0], [100, 0], [0, 100]], "size": [320, 240]},
    {"id": "o3", "image": "x.jpg", "mask": "masks/o3.pgm"}]})");
  const auto a = ReadOoiAnnotations(d / "a.json", 640, 480, 320, 240);
  ASSERT_EQ(a.size(), 3u);
  EXPECT_EQ(a[0].shape, "box");
  EXPECT_EQ(a[0].ann_width, 1280);
  EXPECT_EQ(a[1].ann_width, 320);  // per-object size
  ASSERT_EQ(a[0].positives.size(), 3u);
  EXPECT_TRUE(a[0].positives[0].is_name);
  EXPECT_FALSE(a[0].positives[1].is_name);
  EXPECT_EQ(a[0].positives[1].index, 3);
  EXPECT_TRUE(a[0].positives[2].is_name);  // a quoted number is a name
  EXPECT_EQ(a[0].positives[2].name, "17");
  EXPECT_EQ(a[2].mask_file, d / "masks" / "o3.pgm");
  WriteFileAtomic(d / "b.json", R"({"format": "vprbench-ooi/1", "objects": [{"id": "o1", "image": "x.jpg"}]})");
  EXPECT_THROW_WITH(ReadOoiAnnotations(d / "b.json", 640, 480, 320, 240), "objects[0] (o1)",
                    "exactly one of box, polygon or mask");
  WriteFileAtomic(d / "c.json", R"({"format": "ooi", "objects": []})");
  EXPECT_THROW_WITH(ReadOoiAnnotations(d / "c.json", 640, 480, 320, 240), "format is 'ooi'", "vprbench-ooi/1");
}

}  // namespace
}  // namespace vpr
