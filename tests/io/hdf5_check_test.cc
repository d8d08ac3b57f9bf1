// Declared shapes against stored bytes, and the isolated structure check of HDF5 files (io/hdf5.h).
#include <gtest/gtest.h>

#include <cstdlib>

#include "io/caches.h"
#include "io/hdf5.h"
#include "test_support.h"
#include "util/fs.h"

namespace vpr::h5 {
namespace {

// Sets an environment variable for the scope of a test.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const std::string& value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    setenv(name, value.c_str(), 1);
  }
  ~ScopedEnv() { old_.empty() ? unsetenv(name_) : setenv(name_, old_.c_str(), 1); }

 private:
  const char* name_;
  std::string old_;
};

fs::path SmallFeatures(const fs::path& dir) {
  const fs::path p = dir / "features.h5";
  FeatureCacheWriter w(p);
  std::vector<float> grid(2 * 3 * 4, 0.5f);
  w.Add("a.jpg", 2, 3, 4, grid.data());
  w.Add("b.jpg", 2, 3, 4, grid.data());
  w.Close();
  return p;
}

DatasetInfo Float32(std::vector<int64_t> dims, uint64_t stored, bool filtered) {
  DatasetInfo i;
  i.dims = std::move(dims);
  i.type_class = TypeClass::kFloat;
  i.type_size = 4;
  i.chunked = filtered;
  i.filtered = filtered;
  i.stored_bytes = stored;
  return i;
}

TEST(Hdf5Shape, DeclaredShapesAreCheckedAgainstStoredBytes) {
  EXPECT_NO_THROW(CheckDeclaredShape(Float32({1, 4, 2, 3}, 96, false), "a/ift_dino", "f.h5"));
  EXPECT_THROW_WITH(CheckDeclaredShape(Float32({1, 4, 2, 3}, 95, false), "a/ift_dino", "f.h5"), "'a/ift_dino'",
                    "'f.h5'", "declares shape float32 [1, 4, 2, 3] (96 bytes) but the file stores 95 bytes");
  // Compressed chunks: at most deflate's ratio of 1032:1, plus 1 MiB.
  EXPECT_NO_THROW(CheckDeclaredShape(Float32({1024, 1024, 64}, 100, true), "m", "f.h5"));
  EXPECT_THROW_WITH(CheckDeclaredShape(Float32({1024, 1024, 1024}, 100, true), "m", "f.h5"), "stores 100 bytes",
                    "compressed");
  EXPECT_THROW_WITH(CheckDeclaredShape(Float32({1 << 30, 1 << 30, 1 << 30}, 100, false), "m", "f.h5"),
                    "the size overflows");
  EXPECT_THROW_WITH(CheckDeclaredShape(Float32({int64_t{1} << 40, int64_t{1} << 21}, 100, false), "m", "f.h5"),
                    "the size overflows");
}

TEST(Hdf5Check, AValidFileIsWalkedAndOpened) {
  const fs::path p = SmallFeatures(test::TempDir());
  EXPECT_NO_THROW(CheckFileIsolated(p));
  const File f = File::OpenRead(p);
  EXPECT_EQ(f.AllDatasets(), (std::vector<std::string>{"a.jpg/ift_dino", "b.jpg/ift_dino"}));
  EXPECT_NO_THROW(WalkFile(p, true));
}

TEST(Hdf5Check, ATruncatedFileGivesANamedErrorFromTheCheck) {
  const fs::path dir = test::TempDir();
  const fs::path p = SmallFeatures(dir);
  std::string bytes = ReadFile(p);
  const fs::path cut = dir / "cut.h5";
  WriteFileAtomic(cut, bytes.substr(0, bytes.size() / 2));
  EXPECT_THROW_WITH(FeatureCache{cut}, cut.c_str());
}

TEST(Hdf5Check, ARewrittenFileIsCheckedAgain) {
  const fs::path dir = test::TempDir();
  const fs::path p = SmallFeatures(dir);
  EXPECT_NO_THROW(File::OpenRead(p));
  WriteFileAtomic(p, std::string(4096, 'x'));  // same path, new stamp
  EXPECT_THROW_WITH(File::OpenRead(p), p.c_str(), "not an HDF5 file");
}

TEST(Hdf5Check, ACheckThatDoesNotFinishInTimeIsAHang) {
  const fs::path p = SmallFeatures(test::TempDir());
  const ScopedEnv timeout("VPRBENCH_H5_CHECK_TIMEOUT", "0");
  EXPECT_THROW_WITH(File::OpenRead(p), p.c_str(), "did not finish reading its structure within 0 s (a hang)");
}

TEST(Hdf5Check, ABigFilePassesOncePerMachine) {
  const fs::path dir = test::TempDir();
  const ScopedEnv cache("XDG_CACHE_HOME", (dir / "cache").string());
  const fs::path p = dir / "big.h5";
  {
    File f = File::Create(p);
    std::vector<float> v(size_t{4} << 20, 1.0f);  // 16 MiB of values
    f.WriteFloats("x", {int64_t(v.size())}, v.data());
  }
  EXPECT_NO_THROW(File::OpenRead(p));
  const fs::path markers = dir / "cache" / "vprbench" / "h5-checked";
  ASSERT_TRUE(fs::is_directory(markers));
  EXPECT_EQ(std::distance(fs::directory_iterator(markers), fs::directory_iterator()), 1);
}

}  // namespace
}  // namespace vpr::h5
