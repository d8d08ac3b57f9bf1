// Baidu Mall (SPEC section 3): positives = database images whose camera centre is within `radius` (10 m)
// of the query's in 3-D, read from one .camera pose file per image; optionally also within an angle
// threshold (the SegVLAD reader's use_ang_positives: mean absolute difference of the zyx Euler angles in
// degrees below 20, no wrap-around, as the code computes it).
#include <cmath>

#include "datasets/adapter.h"
#include "datasets/camera.h"
#include "datasets/image_lists.h"
#include "util/error.h"
#include "util/fs.h"

namespace vpr {
namespace {

struct Poses {
  Points centres;
  std::vector<std::array<double, 3>> euler;
};

// Pose files are matched to images by stem (<gt_dir>/<stem><ext>), which is what the SegVLAD reader's
// pairing of two natural-sorted listings amounts to when every image has its pose file.
Poses ReadPoses(const std::vector<std::string>& images, const fs::path& dir, const std::string& ext,
                const std::string& what) {
  if (!IsDirectory(dir)) ThrowInput("{}: pose folder {} does not exist", what, dir.string());
  Poses p;
  p.centres.dim = 3;
  for (const auto& im : images) {
    const fs::path f = dir / (Stem(im) + ext);
    if (!PathExists(f)) ThrowInput("{}: image '{}' has no pose file {}", what, im, f.string());
    const BaiduCamera c = ReadBaiduCamera(f);
    p.centres.xyz.insert(p.centres.xyz.end(), c.centre.begin(), c.centre.end());
    p.euler.push_back(EulerZyxDegrees(c.R));
  }
  return p;
}

void BaiduAdapter(const AdapterContext& c, Options& o, Dataset& ds) {
  const fs::path db_dir = o.Path("db_gt_dir", "training_gt");
  const fs::path q_dir = o.Path("q_gt_dir", "query_gt");
  const std::string ext = o.Str("extension", ".camera");
  const double radius = o.Double("radius", 10.0);
  const bool angle = o.Bool("angle_filter", false);
  const double angle_thr = o.Double("angle_threshold", 20.0);
  o.Finish();
  RequireImages(ds, c, true, true);
  const std::string w = "dataset " + c.dataset;
  const Poses db = ReadPoses(ds.db_images, db_dir, ext, w + " database");
  const Poses q = ReadPoses(ds.q_images, q_dir, ext, w + " queries");
  ds.gt = RadiusGroundTruth(db.centres, q.centres, radius, angle ? "pose-3d-radius+angle" : "pose-3d-radius", "m",
                            db_dir.string() + ", " + q_dir.string(), w);
  if (angle) {
    for (size_t i = 0; i < ds.gt.positives.size(); ++i) {
      std::vector<int64_t> kept;
      for (int64_t j : ds.gt.positives[i]) {
        double diff = 0.0;
        for (int k = 0; k < 3; ++k) diff += std::abs(q.euler[i][k] - db.euler[static_cast<size_t>(j)][k]);
        if (diff / 3.0 < angle_thr) kept.push_back(j);
      }
      ds.gt.positives[i] = std::move(kept);
    }
    ds.gt.notes = fmt::format("angle filter: mean |zyx Euler difference| < {} deg", angle_thr);
  }
}

}  // namespace

void RegisterBaiduAdapter(std::vector<AdapterInfo>& r) {
  r.push_back({"baidu",
               "Baidu Mall .camera pose files (`db_gt_dir`, `q_gt_dir`), 3-D camera centres within `radius` (10 m), "
               "optional `angle_filter` (`angle_threshold` 20 deg)",
               BaiduAdapter});
}

}  // namespace vpr
