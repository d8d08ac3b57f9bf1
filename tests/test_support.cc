#include "test_support.h"

#include <unistd.h>

#include <cstdlib>
#include <nlohmann/json.hpp>
#include <set>

namespace vpr::test {

fs::path DataDir() {
  if (const char* e = std::getenv("VPRBENCH_TEST_DATA")) return e;
  return VPRBENCH_TEST_DATA_DIR;
}

fs::path SharedDir() {
  if (const char* e = std::getenv("VPRBENCH_SHARED")) return e;
  return VPRBENCH_SHARED_DIR;
}

fs::path TempDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info ? std::string(info->test_suite_name()) + "." + info->name() : "vprbench";
  for (char& c : name)
    if (c == '/') c = '_';
  const fs::path dir = ProcessTempRoot() / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

fs::path ProcessTempRoot() { return fs::temp_directory_path() / ("vprbench-test-" + std::to_string(::getpid())); }

fs::path SegvladDevDir() { return DataDir() / "segvlad-reference" / "dev"; }

namespace {

nlohmann::json Comparable(const fs::path& file) {
  nlohmann::json j = nlohmann::json::parse(ReadFile(file));
  for (const char* k : {"time_s", "retrieval_ms_per_query", "created_utc", "threads", "seal"}) j.erase(k);
  if (j.contains("pca") && j["pca"].is_object())
    for (const char* k : {"sample_seconds", "fit_seconds", "path", "reused"}) j["pca"].erase(k);
  if (j.contains("vocabulary") && j["vocabulary"].is_object())
    for (const char* k : {"path", "build"}) j["vocabulary"].erase(k);  // where it is kept, and whether built now
  return j;
}

std::set<std::string> JsonFiles(const fs::path& dir) {
  std::set<std::string> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == ".json") out.insert(e.path().filename().string());
  return out;
}

}  // namespace

void WriteJpegHeader(const fs::path& path, int width, int height) {
  std::string b = {'\xFF', '\xD8', '\xFF', '\xE0', 0, 16, 'J', 'F', 'I', 'F', 0, 1, 1, 0, 0, 1, 0, 1, 0, 0};
  const std::string sof = {'\xFF', '\xC0', 0, 17, 8, static_cast<char>(height >> 8), static_cast<char>(height & 255),
                           static_cast<char>(width >> 8), static_cast<char>(width & 255), 3,
                           1, 0x22, 0, 2, 0x11, 1, 3, 0x11, 1};
  b += sof;
  b += std::string{'\xFF', '\xD9'};
  fs::create_directories(path.parent_path());
  WriteFileAtomic(path, b);
}

void ExpectSameResults(const fs::path& dir, const fs::path& expected_dir) {
  const std::set<std::string> files = JsonFiles(dir), expected = JsonFiles(expected_dir);
  ASSERT_FALSE(expected.empty()) << "no results in " << expected_dir;
  EXPECT_EQ(files, expected) << dir << " vs " << expected_dir;
  for (const auto& f : expected)
    if (files.count(f)) ExpectSameResult(dir / f, expected_dir / f);
}

void ExpectSameResult(const fs::path& file, const fs::path& expected_file) {
  const nlohmann::json a = Comparable(file), b = Comparable(expected_file);
  ASSERT_TRUE(a.contains("predictions") && a.contains("recall")) << file;
  EXPECT_EQ(a, b) << file << " differs from " << expected_file << ": " << nlohmann::json::diff(b, a).dump();
}

}  // namespace vpr::test
