// The cache readers' raw fast path (pread of contiguous / chunked unfiltered data, io/caches.h) against the
// H5Dread path, on the fixture files and on every storage layout a file may use.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "io/caches.h"
#include "io/hdf5.h"
#include "test_support.h"
#include "util/natsort.h"

namespace vpr {
namespace {

using h5::Id;

// The values through H5Dread only: each mask with ReadBools, the features with ReadFloats, then transposed.
ImageMasks MasksThroughH5Dread(const h5::File& f, const std::string& image) {
  ImageMasks m;
  m.keys = f.List(image + "/masks");
  NaturalSort(m.keys);
  for (const std::string& k : m.keys) {
    h5::DatasetInfo info;
    const std::vector<uint8_t> b = f.ReadBools(image + "/masks/" + k + "/segmentation", &info);
    m.height = static_cast<int>(info.dims[0]);
    m.width = static_cast<int>(info.dims[1]);
    m.bits.insert(m.bits.end(), b.begin(), b.end());
  }
  return m;
}

std::vector<float> FeaturesThroughH5Dread(const h5::File& f, const std::string& p) {
  h5::DatasetInfo info;
  const std::vector<float> chw = f.ReadFloats(p, &info);
  const size_t D = info.dims[1], N = info.dims[2] * info.dims[3];
  std::vector<float> out(chw.size());
  for (size_t d = 0; d < D; ++d)
    for (size_t q = 0; q < N; ++q) out[q * D + d] = chw[d * N + q];
  return out;
}

TEST(CacheFastPath, FixtureFilesReadAsThroughH5Dread) {
  const fs::path out = test::SegvladDevDir() / "inputs" / "synthdev" / "out";
  for (const char* split : {"r", "q"}) {
    const fs::path masks = out / fmt::format("synthdev_{}_masks_112.h5", split);
    const fs::path feats = out / fmt::format("synthdev_{}_dino_224.h5", split);
    const MaskCache mc(masks);
    const FeatureCache fc(feats);
    const h5::File mf = h5::File::OpenRead(masks), ff = h5::File::OpenRead(feats);
    for (const std::string& image : mc.ImageNames()) {
      const ImageMasks fast = mc.Read(image);
      const ImageMasks slow = MasksThroughH5Dread(mf, image);
      EXPECT_EQ(fast.keys, slow.keys) << image;
      EXPECT_EQ(fast.bits, slow.bits) << image;
      EXPECT_EQ(fast.height, slow.height);
      const FeatureGrid g = fc.Read(image);
      EXPECT_EQ(g.data, FeaturesThroughH5Dread(ff, image + "/ift_dino")) << image;
    }
  }
}

TEST(CacheFastPath, FixtureLayoutsTakeTheRawPath) {
  const fs::path out = test::SegvladDevDir() / "inputs" / "synthdev" / "out";
  const h5::File mf = h5::File::OpenRead(out / "synthdev_r_masks_112.h5");
  const h5::File ff = h5::File::OpenRead(out / "synthdev_r_dino_224.h5");
  const std::string image = MaskCache(mf.path()).ImageNames().at(0);
  const std::string mp = image + "/masks/0/segmentation", fp = image + "/ift_dino";
  const Id md = mf.OpenDataset(mp), fd = ff.OpenDataset(fp);
  const h5::RawLayout ml = mf.Locate(md, mf.Info(md, mp));
  EXPECT_TRUE(ml.usable());
  EXPECT_TRUE(ml.chunk.empty());  // masks: contiguous
  const h5::RawLayout fl = ff.Locate(fd, ff.Info(fd, fp));
  EXPECT_TRUE(fl.usable());
  EXPECT_FALSE(fl.chunk.empty());  // features: h5py chunks=True
  EXPECT_TRUE(ff.StoredAs(fd, H5T_NATIVE_FLOAT));
}

// Creates `file` with the groups of `groups`.
void CreateFileWithGroups(const fs::path& file, const std::vector<std::string>& groups) {
  h5::File f = h5::File::Create(file);
  for (const std::string& g : groups) f.CreateGroup(g);
}

// Adds a dataset with the C API, in a layout the project's writers do not produce (file and group must exist).
void AddWithLayout(const fs::path& file, const std::string& path, const std::vector<int64_t>& dims, hid_t type,
                   const void* data, H5D_layout_t layout, const std::vector<int64_t>& chunks = {}, int gzip = 0) {
  std::lock_guard<std::recursive_mutex> lock(h5::Lock());
  const hid_t fid = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(fid, 0);
  std::vector<hsize_t> hd(dims.begin(), dims.end()), hc(chunks.begin(), chunks.end());
  const hid_t space = H5Screate_simple(static_cast<int>(hd.size()), hd.data(), nullptr);
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_layout(dcpl, layout);
  if (layout == H5D_CHUNKED) H5Pset_chunk(dcpl, static_cast<int>(hc.size()), hc.data());
  if (gzip > 0) H5Pset_deflate(dcpl, static_cast<unsigned>(gzip));
  const hid_t d = H5Dcreate2(fid, path.c_str(), type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  EXPECT_GE(d, 0);
  EXPECT_GE(H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), 0);
  H5Dclose(d);
  H5Pclose(dcpl);
  H5Sclose(space);
  H5Fclose(fid);
}

std::vector<float> RandomChw(int D, int h, int w, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> n01;
  std::vector<float> x(static_cast<size_t>(D) * h * w);
  for (float& v : x) v = n01(rng);
  return x;
}

std::vector<float> PatchMajor(const std::vector<float>& chw, int D, int N) {
  std::vector<float> out(chw.size());
  for (int d = 0; d < D; ++d)
    for (int q = 0; q < N; ++q) out[static_cast<size_t>(q) * D + d] = chw[static_cast<size_t>(d) * N + q];
  return out;
}

struct FeatureLayout {
  const char* name;
  H5D_layout_t layout;
  std::vector<int64_t> chunks;
  int gzip;
  bool raw;  // expected to take the pread path
};

TEST(CacheFastPath, EveryFeatureLayoutGivesTheSameGrid) {
  const int D = 10, h = 6, w = 9;
  const std::vector<float> chw = RandomChw(D, h, w, 3);
  const std::vector<float> expected = PatchMajor(chw, D, h * w);
  const std::vector<FeatureLayout> layouts = {
      {"contiguous", H5D_CONTIGUOUS, {}, 0, true},
      {"chunked, edge chunks clipped", H5D_CHUNKED, {1, 4, 4, 5}, 0, true},
      {"chunked, one chunk", H5D_CHUNKED, {1, D, h, w}, 0, true},
      {"chunked, h5py guess", H5D_CHUNKED, h5::GuessChunks({1, D, h, w}, 4), 0, true},
      {"chunked, gzip", H5D_CHUNKED, {1, 3, 2, 4}, 4, false},
      {"compact", H5D_COMPACT, {}, 0, false},
  };
  const fs::path dir = test::TempDir();
  for (const FeatureLayout& l : layouts) {
    const fs::path file = dir / fmt::format("{}.h5", &l - layouts.data());
    CreateFileWithGroups(file, {"img.jpg"});
    AddWithLayout(file, "img.jpg/ift_dino", {1, D, h, w}, H5T_NATIVE_FLOAT, chw.data(), l.layout, l.chunks, l.gzip);
    const FeatureCache fc(file);
    const FeatureGrid g = fc.Read("img.jpg", h, w, D);
    EXPECT_EQ(g.data, expected) << l.name;
    EXPECT_EQ(g.h, h);
    EXPECT_EQ(g.w, w);
    const h5::File f = h5::File::OpenRead(file);
    const Id d = f.OpenDataset("img.jpg/ift_dino");
    EXPECT_EQ(f.Locate(d, f.Info(d, "img.jpg/ift_dino")).usable(), l.raw) << l.name;
  }
}

TEST(CacheFastPath, Float64FeaturesConvertThroughH5Dread) {
  const int D = 3, h = 2, w = 4;
  const std::vector<float> chw = RandomChw(D, h, w, 4);
  const std::vector<double> chw64(chw.begin(), chw.end());
  const fs::path file = test::TempDir() / "f64.h5";
  CreateFileWithGroups(file, {"a"});
  AddWithLayout(file, "a/ift_dino", {1, D, h, w}, H5T_NATIVE_DOUBLE, chw64.data(), H5D_CHUNKED, {1, 2, 2, 2});
  EXPECT_EQ(FeatureCache(file).Read("a").data, PatchMajor(chw, D, h * w));
}

TEST(CacheFastPath, NonFiniteFeaturesNameTheFirstInTheFilesOrder) {
  const int D = 6, h = 3, w = 5;
  std::vector<float> chw = RandomChw(D, h, w, 5);
  const int N = h * w;
  chw[4 * N + 2] = NAN;        // channel 4, patch 2
  chw[1 * N + 13] = INFINITY;  // channel 1, patch 13: first in channel-major order
  const fs::path dir = test::TempDir();
  for (const bool chunked : {false, true}) {
    const fs::path file = dir / (chunked ? "c.h5" : "k.h5");
    CreateFileWithGroups(file, {"x.jpg"});
    AddWithLayout(file, "x.jpg/ift_dino", {1, D, h, w}, H5T_NATIVE_FLOAT, chw.data(),
                  chunked ? H5D_CHUNKED : H5D_CONTIGUOUS,
                  chunked ? std::vector<int64_t>{1, 4, 2, 2} : std::vector<int64_t>{});
    EXPECT_THROW_WITH(FeatureCache(file).Read("x.jpg"), "features of image 'x.jpg'",
                      "contain inf at patch 13 (row 2, col 3), channel 1");
  }
}

struct MaskLayout {
  const char* name;
  hid_t type;
  H5D_layout_t layout;
  std::vector<int64_t> chunks;
  int gzip;
};

TEST(CacheFastPath, EveryMaskLayoutAndByteTypeGivesTheSameBits) {
  const int h = 5, w = 7;
  std::vector<int8_t> values(2 * h * w);
  for (size_t i = 0; i < values.size(); ++i) values[i] = static_cast<int8_t>(i % 5 == 0 ? 0 : i % 7 == 0 ? -3 : i % 3);
  const fs::path dir = test::TempDir();
  const std::vector<MaskLayout> layouts = {
      {"int8 contiguous", H5T_STD_I8LE, H5D_CONTIGUOUS, {}, 0},
      {"uint8 contiguous", H5T_STD_U8LE, H5D_CONTIGUOUS, {}, 0},
      {"int8 chunked", H5T_STD_I8LE, H5D_CHUNKED, {2, 3}, 0},
      {"uint8 chunked gzip", H5T_STD_U8LE, H5D_CHUNKED, {2, 3}, 6},
      {"int8 compact", H5T_STD_I8LE, H5D_COMPACT, {}, 0},
  };
  for (const MaskLayout& l : layouts) {
    const fs::path file = dir / fmt::format("{}.h5", &l - layouts.data());
    CreateFileWithGroups(file, {"im.jpg/masks/0", "im.jpg/masks/1"});
    for (int s = 0; s < 2; ++s)
      AddWithLayout(file, fmt::format("im.jpg/masks/{}/segmentation", s), {h, w}, l.type, values.data() + s * h * w,
                    l.layout, l.chunks, l.gzip);
    const ImageMasks fast = MaskCache(file).Read("im.jpg", false, h, w);
    const ImageMasks slow = MasksThroughH5Dread(h5::File::OpenRead(file), "im.jpg");
    EXPECT_EQ(fast.bits, slow.bits) << l.name;
    // H5Dread converts a negative int8 to uint8 0 (clipping); other nonzero values are on.
    for (size_t i = 0; i < values.size(); ++i) {
      const bool on = l.type == H5T_STD_I8LE ? values[i] > 0 : static_cast<uint8_t>(values[i]) != 0;
      ASSERT_EQ(fast.bits[i], on ? 1 : 0) << l.name << " value " << int(values[i]) << " at " << i;
    }
  }
}

TEST(CacheFastPath, AnExtentBeyondTheEndOfTheFileIsANamedError) {
  const fs::path file = test::TempDir() / "m.h5";
  MaskCacheWriter w(file);
  std::vector<uint8_t> bits(4 * 6, 1);
  w.Add("a.jpg", 4, 6, bits);
  w.Close();
  const h5::File f = h5::File::OpenRead(file);
  std::vector<char> buf(64);
  EXPECT_THROW_WITH(f.ReadRaw(fs::file_size(file) - 8, 16, buf.data(), "a.jpg/masks/0/segmentation"),
                    "'a.jpg/masks/0/segmentation'", "lie beyond the end of the file", "truncated or corrupt");
}

}  // namespace
}  // namespace vpr
