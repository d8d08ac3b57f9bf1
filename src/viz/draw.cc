#include "viz/draw.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>

#include "util/error.h"

namespace vpr::viz {

cv::Scalar PairColour(int i) {
  static const cv::Scalar kPalette[] = {{255, 140, 0},  {0, 200, 255}, {255, 0, 200}, {0, 255, 160},
                                        {80, 80, 255},  {255, 255, 0}, {160, 0, 255}, {0, 128, 255}};
  return kPalette[static_cast<size_t>(i) % std::size(kPalette)];
}

cv::Mat Canvas(cv::Size size) { return cv::Mat(size, CV_8UC3, kBackground); }

cv::Mat Placeholder(cv::Size size, const std::string& name) {
  cv::Mat img(size, CV_8UC3, kPlaceholderColour);
  const double scale = 0.4;
  PutText(img, "missing image", {6, 6}, kTextColour, scale);
  // The name, cut into lines that fit.
  const int chars = std::max(8, static_cast<int>(size.width / (TextSize("M", scale).width + 1)) - 2);
  int y = 6 + TextSize("M", scale).height + 12;
  for (size_t p = 0; p < name.size() && y + 14 < size.height; p += static_cast<size_t>(chars), y += 18)
    PutText(img, name.substr(p, static_cast<size_t>(chars)), {6, y}, kTextColour, scale);
  return img;
}

LoadedImage LoadImageOrPlaceholder(const fs::path& path, const std::string& name, cv::Size fallback) {
  LoadedImage out;
  std::error_code ec;
  if (!path.empty() && fs::is_regular_file(path, ec)) out.bgr = cv::imread(path.string(), cv::IMREAD_COLOR);
  if (out.bgr.empty()) {
    out.bgr = Placeholder(fallback, name);
    out.missing = true;
  }
  return out;
}

cv::Mat ScaleToHeight(const cv::Mat& img, int height) {
  if (img.rows == height) return img.clone();
  const int w = std::max(1, static_cast<int>(std::lround(double(img.cols) * height / img.rows)));
  cv::Mat out;
  cv::resize(img, out, {w, height}, 0, 0, height > img.rows ? cv::INTER_LINEAR : cv::INTER_AREA);
  return out;
}

void DrawFrame(cv::Mat& img, const cv::Scalar& colour, int thickness) {
  const int t = std::min({thickness, img.cols / 2, img.rows / 2});
  if (t <= 0) return;
  img(cv::Rect(0, 0, img.cols, t)).setTo(colour);
  img(cv::Rect(0, img.rows - t, img.cols, t)).setTo(colour);
  img(cv::Rect(0, 0, t, img.rows)).setTo(colour);
  img(cv::Rect(img.cols - t, 0, t, img.rows)).setTo(colour);
}

cv::Mat MaskFromBits(const uint8_t* bits, int h, int w) {
  cv::Mat m(h, w, CV_8UC1);
  for (int i = 0; i < h * w; ++i) m.data[i] = bits[i] ? 255 : 0;
  return m;
}

namespace {
cv::Mat ResizedMask(const cv::Mat& mask, cv::Size size) {
  if (mask.size() == size) return mask;
  cv::Mat m;
  cv::resize(mask, m, size, 0, 0, cv::INTER_NEAREST);
  return m;
}
}  // namespace

void OverlayMask(cv::Mat& img, const cv::Mat& mask, const cv::Scalar& colour, double alpha, int contour) {
  const cv::Mat m = ResizedMask(mask, img.size());
  cv::Mat tinted;
  cv::addWeighted(img, 1.0 - alpha, cv::Mat(img.size(), img.type(), colour), alpha, 0.0, tinted);
  tinted.copyTo(img, m);
  if (contour <= 0) return;
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(m.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  cv::drawContours(img, contours, -1, cv::Scalar(0, 0, 0), contour + 2);  // a dark rim keeps it visible on any colour
  cv::drawContours(img, contours, -1, colour, contour);
}

cv::Point MaskCentre(const cv::Mat& mask, cv::Size size) {
  const cv::Moments mo = cv::moments(ResizedMask(mask, size), true);
  if (mo.m00 <= 0) return {size.width / 2, size.height / 2};
  return {static_cast<int>(mo.m10 / mo.m00), static_cast<int>(mo.m01 / mo.m00)};
}

cv::Size TextSize(const std::string& text, double scale, int thickness) {
  int base = 0;
  cv::Size s = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, thickness, &base);
  return {s.width, s.height + base};
}

void PutText(cv::Mat& img, const std::string& text, cv::Point org, const cv::Scalar& colour, double scale, int thickness) {
  int base = 0;
  const cv::Size s = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, thickness, &base);
  const cv::Rect box = cv::Rect(org.x, org.y, s.width + 6, s.height + base + 6) & cv::Rect(0, 0, img.cols, img.rows);
  if (box.area() > 0) img(box).setTo(kBackground);
  cv::putText(img, text, {org.x + 3, org.y + 3 + s.height}, cv::FONT_HERSHEY_SIMPLEX, scale, colour, thickness,
              cv::LINE_AA);
}

cv::Mat HConcat(const std::vector<cv::Mat>& images, int gap) {
  int w = 0, h = 0;
  for (const auto& m : images) w += m.cols + gap, h = std::max(h, m.rows);
  cv::Mat out = Canvas({std::max(1, w - gap), std::max(1, h)});
  int x = 0;
  for (const auto& m : images) {
    m.copyTo(out(cv::Rect(x, 0, m.cols, m.rows)));
    x += m.cols + gap;
  }
  return out;
}

cv::Mat VConcat(const std::vector<cv::Mat>& images, int gap) {
  int w = 0, h = 0;
  for (const auto& m : images) h += m.rows + gap, w = std::max(w, m.cols);
  cv::Mat out = Canvas({std::max(1, w), std::max(1, h - gap)});
  int y = 0;
  for (const auto& m : images) {
    m.copyTo(out(cv::Rect(0, y, m.cols, m.rows)));
    y += m.rows + gap;
  }
  return out;
}

std::vector<uint8_t> EncodePng(const cv::Mat& img) {
  std::vector<uint8_t> buf;
  if (!cv::imencode(".png", img, buf)) Throw("cannot encode a {}x{} picture as PNG", img.cols, img.rows);
  return buf;
}

void WritePng(const fs::path& path, const cv::Mat& img) {
  if (path.has_parent_path()) EnsureDir(path.parent_path());
  const std::vector<uint8_t> buf = EncodePng(img);
  WriteFileAtomic(path, std::string(buf.begin(), buf.end()));
}

}  // namespace vpr::viz
