#include "datasets/camera.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>

#include "util/error.h"
#include "util/fs.h"
#include "util/strings.h"

namespace vpr {
namespace {

std::vector<double> Numbers(const std::string& line, const fs::path& file, size_t lineno) {
  std::vector<double> v;
  std::string l = line;
  for (char& ch : l)
    if (ch == '\t' || ch == ',') ch = ' ';
  for (const auto& tok : Split(l, ' '))
    if (!Trim(tok).empty()) v.push_back(ParseDouble(tok, fmt::format("{} line {}", file.string(), lineno + 1)));
  return v;
}

}  // namespace

BaiduCamera ReadBaiduCamera(const fs::path& file) {
  if (!PathExists(file)) ThrowInput("pose file {} does not exist", file.string());
  std::vector<std::string> lines;
  std::vector<size_t> numbers;  // original line numbers
  {
    const auto all = Split(ReadFile(file), '\n');
    for (size_t i = 0; i < all.size(); ++i)
      if (!Trim(all[i]).empty()) {
        lines.push_back(all[i]);
        numbers.push_back(i);
      }
  }
  if (lines.size() < 9)
    ThrowInput("pose file {}: {} non-empty lines, expected 9 (K, zeros, R, centre, size)", file.string(), lines.size());
  auto row3 = [&](size_t i) {
    const auto v = Numbers(lines[i], file, numbers[i]);
    if (v.size() != 3) ThrowInput("pose file {} line {}: expected 3 numbers, found {}", file.string(), numbers[i] + 1, v.size());
    return std::array<double, 3>{v[0], v[1], v[2]};
  };
  BaiduCamera c;
  for (int i = 0; i < 3; ++i) c.K[i] = row3(i);
  for (int i = 0; i < 3; ++i) c.R[i] = row3(4 + i);
  c.centre = row3(lines.size() - 2);
  const auto wh = Numbers(lines.back(), file, numbers.back());
  if (wh.size() >= 2) {
    c.width = static_cast<int>(wh[0]);
    c.height = static_cast<int>(wh[1]);
  }
  return c;
}

void WriteBaiduCamera(const fs::path& file, const BaiduCamera& c) {
  std::string s;
  auto row = [&](const std::array<double, 3>& r) { s += fmt::format("{:.17g} {:.17g} {:.17g}\n", r[0], r[1], r[2]); };
  for (const auto& r : c.K) row(r);
  s += "0 0 0\n";
  for (const auto& r : c.R) row(r);
  row(c.centre);
  s += fmt::format("{} {}\n", c.width, c.height);
  if (!file.parent_path().empty()) fs::create_directories(file.parent_path());
  // A fixture writer: a plain write (no fsync), fixtures can have thousands of files.
  std::ofstream(file, std::ios::binary) << s;
}

std::array<double, 3> EulerZyxDegrees(const std::array<std::array<double, 3>, 3>& R) {
  // R = Rx(c) Ry(b) Rz(a): R[0][2] = sin b, R[0][0] = cos b cos a, R[0][1] = -cos b sin a,
  // R[1][2] = -sin c cos b, R[2][2] = cos c cos b.
  constexpr double kDeg = 180.0 / std::numbers::pi;
  const double sb = std::clamp(R[0][2], -1.0, 1.0);
  const double b = std::asin(sb);
  double a, c;
  if (std::abs(std::abs(sb) - 1.0) < 1e-12) {
    // Gimbal lock: only a -/+ c is determined; scipy sets the third angle to zero.
    c = 0.0;
    a = std::atan2(R[1][0], R[1][1]);
  } else {
    a = std::atan2(-R[0][1], R[0][0]);
    c = std::atan2(-R[1][2], R[2][2]);
  }
  return {a * kDeg, b * kDeg, c * kDeg};
}

std::array<std::array<double, 3>, 3> RotationFromEulerZyxDegrees(double a, double b, double c) {
  constexpr double kRad = std::numbers::pi / 180.0;
  const double ca = std::cos(a * kRad), sa = std::sin(a * kRad), cb = std::cos(b * kRad), sb = std::sin(b * kRad),
               cc = std::cos(c * kRad), sc = std::sin(c * kRad);
  return {{{cb * ca, -cb * sa, sb},
           {cc * sa + sc * sb * ca, cc * ca - sc * sb * sa, -sc * cb},
           {sc * sa - cc * sb * ca, sc * ca + cc * sb * sa, cc * cb}}};
}

}  // namespace vpr
