#include "viz/image_check.h"

#include <fmt/format.h>

#include <opencv2/imgcodecs.hpp>

#include <set>

#include "util/strings.h"

namespace vpr::viz {

namespace {

std::string Listed(const std::vector<std::string>& v, size_t max) {
  std::vector<std::string> shown(v.begin(), v.begin() + std::min(v.size(), max));
  return Join(shown, ", ") + (v.size() > max ? ", ..." : "");
}

void CheckSplit(const Dataset& ds, const char* side, const fs::path& dir, const std::vector<std::string>& images,
                size_t max, std::vector<CheckIssue>* out) {
  if (dir.empty()) {
    out->push_back({Severity::kInfo, fmt::format("{} images not decoded: no image folder known (set {}_dir)", side,
                                                 side == std::string("database") ? "db" : "q")});
    return;
  }
  std::vector<std::string> missing, broken, wrong;
  std::set<std::string> seen;
  size_t checked = 0;
  for (const auto& name : images) {
    if (!seen.insert(name).second) continue;
    ++checked;
    const fs::path p = dir / name;
    std::error_code ec;
    if (!fs::is_regular_file(p, ec)) {
      missing.push_back(name);
      continue;
    }
    const cv::Mat img = cv::imread(p.string(), cv::IMREAD_UNCHANGED);
    if (img.empty()) broken.push_back(name);
    else if (img.cols != ds.image_width || img.rows != ds.image_height)
      wrong.push_back(fmt::format("{} is {}x{}", name, img.cols, img.rows));
  }
  if (!missing.empty())
    out->push_back({Severity::kError, fmt::format("{} images: {} of {} files missing from {} ({})", side, missing.size(),
                                                  checked, dir.string(), Listed(missing, max))});
  if (!broken.empty())
    out->push_back({Severity::kError, fmt::format("{} images: {} of {} files in {} do not decode ({})", side,
                                                  broken.size(), checked, dir.string(), Listed(broken, max))});
  if (!wrong.empty())
    out->push_back({Severity::kError, fmt::format("{} images: {} of {} are not {}x{} (W x H, the descriptor's image_size) "
                                                  "in {}: {}", side, wrong.size(), checked, ds.image_width,
                                                  ds.image_height, dir.string(), Listed(wrong, max))});
  if (missing.empty() && broken.empty() && wrong.empty())
    out->push_back({Severity::kOk, fmt::format("{} images: all {} decode and are {}x{} ({})", side, checked,
                                               ds.image_width, ds.image_height, dir.string())});
}

}  // namespace

std::vector<CheckIssue> CheckImageFiles(const Dataset& ds, size_t max_listed) {
  std::vector<CheckIssue> out;
  CheckSplit(ds, "database", ds.db_dir, ds.db_images, max_listed, &out);
  CheckSplit(ds, "query", ds.q_dir, ds.q_images, max_listed, &out);
  return out;
}

}  // namespace vpr::viz
