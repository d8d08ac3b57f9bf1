#include "util/fs.h"

#include <gtest/gtest.h>

#include <string>

#include "util/error.h"

namespace vpr {
namespace {

TEST(ReadFile, RefusesAFolderWithANamedError) {
  const fs::path dir = fs::temp_directory_path();
  try {
    (void)ReadFile(dir);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(dir.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("directory"), std::string::npos) << e.what();
  }
}

TEST(ReadFile, MissingFileIsNamed) {
  EXPECT_THROW((void)ReadFile("/nonexistent-vprbench/x.yaml"), Error);
}

TEST(PathExists, AnswersForFilesFoldersAndAbsentPaths) {
  EXPECT_TRUE(PathExists(fs::temp_directory_path()));
  EXPECT_TRUE(IsDirectory(fs::temp_directory_path()));
  EXPECT_FALSE(PathExists("/nonexistent-vprbench/x.yaml"));
  EXPECT_FALSE(IsDirectory("/nonexistent-vprbench"));
}

// std::filesystem::exists throws filesystem_error here; the fuzzed run-file reader let it escape.
TEST(PathExists, NameTooLongIsANamedError) {
  const fs::path p = fs::temp_directory_path() / std::string(300, 'a');
  EXPECT_THROW((void)PathExists(p), Error);
  EXPECT_THROW((void)IsDirectory(p), Error);
}

}  // namespace
}  // namespace vpr
