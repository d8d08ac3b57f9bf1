// Baidu Mall pose files (SPEC section 3): one `.camera` text file per image: lines 0-2 the intrinsics K,
// line 3 zeros, lines 4-6 the rotation R, line 7 the camera centre x y z, line 8 the image width and height.
#pragma once

#include <array>
#include <string>

#include "util/fs.h"

namespace vpr {

struct BaiduCamera {
  std::array<std::array<double, 3>, 3> K{}, R{};
  std::array<double, 3> centre{};
  int width = 0, height = 0;
};

// As the SegVLAD reader (baidu_dataloader.get_cop_pose): R from lines 4-6, the centre from the
// second-to-last line (line 7 of a 9-line file). Throws naming the file and the line for malformed files.
BaiduCamera ReadBaiduCamera(const fs::path& file);
void WriteBaiduCamera(const fs::path& file, const BaiduCamera& cam);

// scipy's Rotation.from_matrix(R).as_euler('zyx', degrees=True) for a rotation matrix: extrinsic z, y, x
// angles (a, b, c) with R = Rx(c) Ry(b) Rz(a); b in [-90, 90], a and c in (-180, 180]. At gimbal lock
// (|b| = 90) c is set to 0, as scipy does.
std::array<double, 3> EulerZyxDegrees(const std::array<std::array<double, 3>, 3>& R);
// The inverse (for writing fixtures).
std::array<std::array<double, 3>, 3> RotationFromEulerZyxDegrees(double a, double b, double c);

}  // namespace vpr
