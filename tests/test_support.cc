#include "test_support.h"

#include <unistd.h>

#include <cstdlib>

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

}  // namespace vpr::test
