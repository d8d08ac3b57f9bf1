// Image sizes from file headers (io/image_size.h): JPEG, PNG and PNM by hand, and named errors.
#include "io/image_size.h"

#include <gtest/gtest.h>

#include "test_support.h"

namespace vpr {
namespace {

TEST(ImageSize, JpegPngAndPnmHeaders) {
  const fs::path d = test::TempDir();
  test::WriteJpegHeader(d / "a.jpg", 1024, 768);
  ImageSize s = ReadImageSize(d / "a.jpg");
  EXPECT_EQ(s.width, 1024);
  EXPECT_EQ(s.height, 768);
  // PNG: signature, IHDR length 13, "IHDR", width 300, height 2 (big-endian), then the rest of IHDR.
  std::string png("\x89PNG\r\n\x1a\n", 8);
  png += std::string("\0\0\0\x0dIHDR\0\0\x01\x2c\0\0\0\x02\x08\x02\0\0\0", 21);
  WriteFileAtomic(d / "b.png", png);
  s = ReadImageSize(d / "b.png");
  EXPECT_EQ(s.width, 300);
  EXPECT_EQ(s.height, 2);
  WriteFileAtomic(d / "c.ppm", "P6\n# a comment\n17 5\n255\n");
  s = ReadImageSize(d / "c.ppm");
  EXPECT_EQ(s.width, 17);
  EXPECT_EQ(s.height, 5);
}

TEST(ImageSize, NamedErrors) {
  const fs::path d = test::TempDir();
  EXPECT_THROW_WITH(ReadImageSize(d / "missing.jpg"), "missing.jpg", "does not exist");
  WriteFileAtomic(d / "empty.jpg", "");
  EXPECT_THROW_WITH(ReadImageSize(d / "empty.jpg"), "empty.jpg", "cannot read its header");
  WriteFileAtomic(d / "text.jpg", "hello, world");
  EXPECT_THROW_WITH(ReadImageSize(d / "text.jpg"), "text.jpg", "not a JPEG, PNG or PNM");
  // A JPEG that reaches its scan without a frame header.
  WriteFileAtomic(d / "noframe.jpg", std::string("\xFF\xD8\xFF\xDA\0\x02\xFF\xD9", 8));
  EXPECT_THROW_WITH(ReadImageSize(d / "noframe.jpg"), "noframe.jpg", "no image size in its JPEG header");
}

}  // namespace
}  // namespace vpr
