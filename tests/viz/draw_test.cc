// Drawing primitives and the picture layout, checked pixel by pixel on hand-made images.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "test_support.h"
#include "viz/draw.h"
#include "viz/html.h"
#include "viz/show.h"

namespace vpr::viz {
namespace {

cv::Vec3b Px(const cv::Mat& m, int x, int y) { return m.at<cv::Vec3b>(y, x); }
cv::Vec3b Bgr(const cv::Scalar& s) { return cv::Vec3b(uchar(s[0]), uchar(s[1]), uchar(s[2])); }
const cv::Scalar kGrey(90, 90, 90);

TEST(Draw, FramesAreGreenForPositivesRedOtherwiseAndLeaveTheInsideAlone) {
  const cv::Mat img(100, 120, CV_8UC3, kGrey);
  for (const bool positive : {true, false}) {
    Tile t;
    t.image = img;
    t.positive = positive;
    const cv::Mat out = RenderTileImage(t, 100);
    const cv::Vec3b want = Bgr(positive ? kPositiveColour : kNegativeColour);
    for (const cv::Point p : {cv::Point(0, 0), cv::Point(kFrameThickness - 1, 50), cv::Point(119, 99), cv::Point(60, 2)})
      EXPECT_EQ(Px(out, p.x, p.y), want) << "frame pixel " << p;
    EXPECT_EQ(Px(out, kFrameThickness, 50), Bgr(kGrey));  // just inside the frame
    EXPECT_EQ(Px(out, 60, 50), Bgr(kGrey));
  }
  Tile q;
  q.image = img;
  q.query = true;
  EXPECT_EQ(Px(RenderTileImage(q, 100), 3, 3), Bgr(kQueryColour));
  Tile none;
  none.image = img;
  EXPECT_EQ(Px(RenderTileImage(none, 100), 0, 0), Bgr(kGrey));  // no frame without a verdict
}

TEST(Draw, OverlayIsBlendedWhereTheMaskIsWithAContourAndNowhereElse) {
  cv::Mat img(80, 80, CV_8UC3, kGrey);
  // A mask at half resolution: the square [10, 30) x [10, 30) -> [20, 60) x [20, 60) at full size.
  cv::Mat mask = cv::Mat::zeros(40, 40, CV_8UC1);
  mask(cv::Rect(10, 10, 20, 20)).setTo(255);
  const cv::Scalar c(255, 0, 0);
  OverlayMask(img, mask, c, 0.5, 2);
  const cv::Vec3b inside = Px(img, 40, 40);
  EXPECT_NEAR(inside[0], (90 + 255) / 2.0, 1);
  EXPECT_NEAR(inside[1], 45, 1);
  EXPECT_NEAR(inside[2], 45, 1);
  EXPECT_EQ(Px(img, 5, 5), Bgr(kGrey));    // far outside
  EXPECT_EQ(Px(img, 70, 40), Bgr(kGrey));
  // The contour: the mask's border pixels carry the overlay colour (over a dark rim).
  EXPECT_EQ(Px(img, 20, 40), Bgr(c));
  EXPECT_EQ(Px(img, 40, 59), Bgr(c));
  int coloured = 0;
  for (int y = 0; y < 80; ++y)
    for (int x = 0; x < 80; ++x) coloured += Px(img, x, y) == Bgr(c);
  EXPECT_GT(coloured, 4 * 35);  // around the whole square
}

TEST(Draw, MissingImageGivesAGreyPlaceholderWithItsName) {
  const fs::path dir = test::TempDir();
  const LoadedImage im = LoadImageOrPlaceholder(dir / "nope.jpg", "nope.jpg", {200, 150});
  EXPECT_TRUE(im.missing);
  ASSERT_EQ(im.bgr.size(), cv::Size(200, 150));
  EXPECT_EQ(Px(im.bgr, 199, 149), Bgr(kPlaceholderColour));
  EXPECT_EQ(Px(im.bgr, 100, 140), Bgr(kPlaceholderColour));
  int dark = 0;  // the text ("missing image" and the name)
  for (int y = 0; y < 60; ++y)
    for (int x = 0; x < 200; ++x) dark += Px(im.bgr, x, y)[0] < 60;
  EXPECT_GT(dark, 50);
  // A file that does not decode is a placeholder too.
  WriteFileAtomic(dir / "bad.jpg", "not a jpeg");
  EXPECT_TRUE(LoadImageOrPlaceholder(dir / "bad.jpg", "bad.jpg", {50, 40}).missing);
  // An empty path (no image folder known) as well.
  EXPECT_TRUE(LoadImageOrPlaceholder("", "x.jpg", {50, 40}).missing);
}

TEST(Draw, QueryPictureFramesEachRankedTileByItsVerdict) {
  QueryPictureSpec spec;
  spec.title = {"title"};
  spec.tile_height = 60;
  spec.query.image = cv::Mat(60, 80, CV_8UC3, kGrey);
  spec.query.query = true;
  spec.query.title = {"query"};
  const std::vector<bool> verdict = {true, false, false, true};
  for (bool v : verdict) {
    Tile t;
    t.image = cv::Mat(30, 40, CV_8UC3, kGrey);  // scaled up to the tile height
    t.positive = v;
    t.title = {v ? "pos" : "neg"};
    spec.ranked.push_back(t);
  }
  PairRow row;
  row.query = spec.query;
  row.db = spec.ranked[0];
  cv::Mat m = cv::Mat::zeros(60, 80, CV_8UC1);
  m(cv::Rect(5, 5, 60, 40)).setTo(255);
  row.db.overlays.push_back({m, PairColour(0), "0.91"});
  row.lines.emplace_back("pair", PairColour(0));
  spec.pairs.push_back(row);
  const Picture pic = RenderQueryPicture(spec);
  ASSERT_EQ(pic.ranked.size(), verdict.size());
  EXPECT_EQ(Px(pic.image, pic.query.x + 2, pic.query.y + 2), Bgr(kQueryColour));
  for (size_t i = 0; i < verdict.size(); ++i) {
    const cv::Rect& r = pic.ranked[i];
    EXPECT_EQ(r.height, 60);
    EXPECT_EQ(r.width, 80);
    const cv::Vec3b want = Bgr(verdict[i] ? kPositiveColour : kNegativeColour);
    EXPECT_EQ(Px(pic.image, r.x + 2, r.y + 2), want) << "tile " << i;
    EXPECT_EQ(Px(pic.image, r.br().x - 3, r.br().y - 3), want) << "tile " << i;
    EXPECT_EQ(Px(pic.image, r.x + 40, r.y + 30), Bgr(kGrey)) << "tile " << i;
  }
  ASSERT_EQ(pic.pairs.size(), 1u);
  const cv::Rect& d = pic.pairs[0].second;
  // Overlay where the mask is (away from its contour and from the label in the middle), none elsewhere.
  const cv::Vec3b blended = Px(pic.image, d.x + 12, d.y + 12);
  const cv::Scalar c = PairColour(0);
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(blended[k], (1 - kOverlayAlpha) * 90 + kOverlayAlpha * c[k], 1.0) << "channel " << k;
  EXPECT_EQ(Px(pic.image, d.x + 70, d.y + 50), Bgr(kGrey));
  EXPECT_EQ(Px(pic.image, d.x + 2, d.y + 2), Bgr(kPositiveColour));
}

TEST(Html, Base64MatchesRfc4648) {
  EXPECT_EQ(Base64(""), "");
  EXPECT_EQ(Base64("f"), "Zg==");
  EXPECT_EQ(Base64("fo"), "Zm8=");
  EXPECT_EQ(Base64("foo"), "Zm9v");
  EXPECT_EQ(Base64("foobar"), "Zm9vYmFy");
  EXPECT_EQ(Base64(std::string("\xff\x00\x10", 3)), "/wAQ");
}

}  // namespace
}  // namespace vpr::viz
