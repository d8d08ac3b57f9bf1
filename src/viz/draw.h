// Drawing primitives of the qualitative pictures (OpenCV imgproc, BGR 8-bit images): loading an image or a
// grey placeholder naming it, green/red frames, semi-transparent mask overlays with contours, text with a
// backing box, and row/column layout.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "util/fs.h"

namespace vpr::viz {

// Colours (BGR).
inline const cv::Scalar kPositiveColour{0, 170, 0};     // frame of a database image that is a positive
inline const cv::Scalar kNegativeColour{0, 0, 220};     // frame of one that is not
inline const cv::Scalar kQueryColour{200, 110, 0};      // frame of the query
inline const cv::Scalar kPlaceholderColour{128, 128, 128};
inline const cv::Scalar kBackground{255, 255, 255};
inline const cv::Scalar kTextColour{20, 20, 20};
inline constexpr int kFrameThickness = 6;
inline constexpr double kOverlayAlpha = 0.55;  // opacity of the matched-segment overlays

// The i-th of a palette of distinct colours for matched pairs and SuperSegment orders (cycles).
cv::Scalar PairColour(int i);

struct LoadedImage {
  cv::Mat bgr;
  bool missing = false;  // the file was absent or did not decode: `bgr` is a placeholder
};
// Reads an image (any format imgcodecs decodes); a missing or undecodable file gives a grey placeholder of
// `fallback` size with `name` written on it. Never throws for a missing image.
LoadedImage LoadImageOrPlaceholder(const fs::path& path, const std::string& name, cv::Size fallback);
cv::Mat Placeholder(cv::Size size, const std::string& name);

cv::Mat ScaleToHeight(const cv::Mat& img, int height);
// A frame of `thickness` pixels inside the image border.
void DrawFrame(cv::Mat& img, const cv::Scalar& colour, int thickness = kFrameThickness);
// A [h, w] 0/1 mask as an 8-bit 0/255 image.
cv::Mat MaskFromBits(const uint8_t* bits, int h, int w);
// Blends `colour` into the pixels where `mask` (any size: resized to the image by nearest neighbour) is set,
// at opacity alpha, and draws its outer contours (thickness `contour`, 0 = none).
void OverlayMask(cv::Mat& img, const cv::Mat& mask, const cv::Scalar& colour, double alpha = 0.45, int contour = 2);
// The centre of mass of a mask (resized to `size`), or the image centre if it is empty.
cv::Point MaskCentre(const cv::Mat& mask, cv::Size size);
// Text with a white backing box; org is the top-left corner of the box.
void PutText(cv::Mat& img, const std::string& text, cv::Point org, const cv::Scalar& colour, double scale = 0.5,
             int thickness = 1);
cv::Size TextSize(const std::string& text, double scale = 0.5, int thickness = 1);

// Images side by side (tops aligned) / one above another (left aligned) with `gap` pixels of background.
cv::Mat HConcat(const std::vector<cv::Mat>& images, int gap = 8);
cv::Mat VConcat(const std::vector<cv::Mat>& images, int gap = 8);
// A blank canvas of the background colour.
cv::Mat Canvas(cv::Size size);

std::vector<uint8_t> EncodePng(const cv::Mat& img);
// Writes a PNG (the folder is created); throws naming the file when it cannot.
void WritePng(const fs::path& path, const cv::Mat& img);

}  // namespace vpr::viz
