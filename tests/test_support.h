// Helpers shared by the tests: where the test data lives, per-test temporary folders.
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "util/fs.h"

namespace vpr::test {

// tests/data of this checkout (VPRBENCH_TEST_DATA overrides).
fs::path DataDir();
// ../shared beside the checkout (VPRBENCH_SHARED overrides); may not exist.
fs::path SharedDir();
// A fresh empty folder under the system temp dir, unique to the running test.
fs::path TempDir();
// The folder holding this process's TempDir()s; removed when the test binary ends.
fs::path ProcessTempRoot();

// The parity fixture copied from ../shared/fixtures/segvlad-reference/dev.
fs::path SegvladDevDir();

// Expects the result JSON files (*.json) directly in `dir` and in `expected_dir` to be the same files with equal
// contents apart from what legitimately differs between runs of the same cells: timing fields (time_s,
// retrieval_ms_per_query, created_utc, pca.sample_seconds / fit_seconds), the thread count, and where and whether
// the PCA artefact was reused (pca.path, pca.reused), and
// the same for a built vocabulary (vocabulary.path, vocabulary.build). Metrics, predictions, options and identities must be equal.
void ExpectSameResults(const fs::path& dir, const fs::path& expected_dir);
// The same for one result file.
void ExpectSameResult(const fs::path& file, const fs::path& expected_file);

// A JPEG file holding only the markers that give its size (SOI, APP0/JFIF, SOF0 with 3 components, EOI): what
// io/image_size.h reads, without any pixels.
void WriteJpegHeader(const fs::path& path, int width, int height);

}  // namespace vpr::test

// Expects `stmt` to throw an exception whose what() contains every one of the given substrings.
#define EXPECT_THROW_WITH(stmt, ...)                                                          \
  do {                                                                                        \
    bool _thrown = false;                                                                     \
    try {                                                                                     \
      stmt;                                                                                   \
    } catch (const std::exception& _e) {                                                      \
      _thrown = true;                                                                         \
      const std::string _what = _e.what();                                                    \
      for (const char* _s : {__VA_ARGS__})                                                    \
        EXPECT_NE(_what.find(_s), std::string::npos) << "message '" << _what << "' lacks '" << _s << "'"; \
    }                                                                                         \
    EXPECT_TRUE(_thrown) << "expected an exception from: " #stmt;                              \
  } while (0)
