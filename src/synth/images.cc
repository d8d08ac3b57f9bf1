#include "synth/images.h"

#include <fmt/format.h>
#include <unistd.h>

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>

#include "util/error.h"
#include "util/splitmix.h"
#include "util/thread_pool.h"

namespace vpr::synth {

namespace {

// HSV (h in [0, 360), s and v in [0, 1]) to BGR bytes.
std::array<uint8_t, 3> HsvToBgr(double h, double s, double v) {
  const double c = v * s, hp = std::fmod(h, 360.0) / 60.0, x = c * (1 - std::fabs(std::fmod(hp, 2.0) - 1));
  double r = 0, g = 0, b = 0;
  if (hp < 1) r = c, g = x;
  else if (hp < 2) r = x, g = c;
  else if (hp < 3) g = c, b = x;
  else if (hp < 4) g = x, b = c;
  else if (hp < 5) r = x, b = c;
  else r = c, b = x;
  const double m = v - c;
  auto byte = [&](double u) { return static_cast<uint8_t>(std::clamp(std::lround(255.0 * (u + m)), 0L, 255L)); };
  return {byte(b), byte(g), byte(r)};
}

// A number in [0, 1) from a key (SplitMix64 finaliser).
double Unit(uint64_t key) { return static_cast<double>(SplitMix(key).Next() >> 11) * 0x1.0p-53; }

}  // namespace

fs::path DatabaseImageDir(const fs::path& out_dir) { return out_dir / "images" / "db"; }
fs::path QueryImageDir(const fs::path& out_dir) { return out_dir / "images" / "queries"; }

std::array<uint8_t, 3> EntityColour(const World& world, int entity) {
  const Entity& e = world.entities[entity];
  const uint64_t proto = static_cast<uint64_t>(e.proto), id = static_cast<uint64_t>(entity);
  switch (e.kind) {
    case EntityKind::kSky: return HsvToBgr(200 + 15 * Unit(id * 7 + 1), 0.35, 0.95);
    case EntityKind::kGround: return HsvToBgr(30 + 20 * Unit(proto * 7 + 2), 0.25, 0.40 + 0.15 * Unit(id * 7 + 3));
    case EntityKind::kBuilding:
      return HsvToBgr(360 * Unit(proto * 7 + 4), 0.30 + 0.2 * Unit(proto * 7 + 5), 0.60 + 0.2 * Unit(id * 7 + 6));
    case EntityKind::kObject: break;
  }
  return HsvToBgr(360 * Unit(proto * 7 + 4), 0.75 + 0.2 * Unit(proto * 7 + 5), 0.65 + 0.3 * Unit(id * 7 + 6));
}

std::vector<uint8_t> RenderViewBgr(const World& world, const View& view) {
  const int w = world.opts.width, h = world.opts.height;
  const std::vector<int> labels = RenderLabelsAt(world, view, w, h);
  std::vector<uint8_t> bgr(static_cast<size_t>(w) * h * 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const size_t i = static_cast<size_t>(y) * w + x;
      std::array<uint8_t, 3> c = EntityColour(world, labels[i]);
      // A darker outline where the entity changes to the right or below.
      const bool edge = (x + 1 < w && labels[i + 1] != labels[i]) || (y + 1 < h && labels[i + w] != labels[i]);
      for (int k = 0; k < 3; ++k) bgr[i * 3 + k] = edge ? static_cast<uint8_t>(c[k] / 2) : c[k];
    }
  return bgr;
}

size_t WriteViewImages(const World& world, const fs::path& out_dir, int threads) {
  const fs::path db_dir = DatabaseImageDir(out_dir), q_dir = QueryImageDir(out_dir);
  EnsureDir(db_dir);
  EnsureDir(q_dir);
  std::vector<std::pair<const View*, fs::path>> jobs;
  for (const auto& v : world.db) jobs.emplace_back(&v, db_dir / v.name);
  for (const auto& v : world.queries) jobs.emplace_back(&v, q_dir / v.name);
  ParallelFor(jobs.size(), ResolveThreads(threads), [&](size_t i, int) {
    std::vector<uint8_t> px = RenderViewBgr(world, *jobs[i].first);
    const cv::Mat img(world.opts.height, world.opts.width, CV_8UC3, px.data());
    // Per process: two processes may complete the pictures of one shared stand-in world at the same time.
    const fs::path tmp = fmt::format("{}.{}.partial.jpg", jobs[i].second.string(), ::getpid());
    if (!cv::imwrite(tmp.string(), img, {cv::IMWRITE_JPEG_QUALITY, 90}))
      Throw("synth: cannot write the image '{}'", tmp.string());
    fs::rename(tmp, jobs[i].second);
  });
  return jobs.size();
}

}  // namespace vpr::synth
