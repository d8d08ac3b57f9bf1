#include "viz/retrieval.h"

#include <algorithm>
#include <cstdlib>
#include <set>

#include "report/results.h"
#include "segments/region_source.h"
#include "util/error.h"
#include "util/fs.h"
#include "util/log.h"

namespace vpr::viz {

namespace {

// The data root that makes the descriptor's relative `root` land on the folder the result recorded.
std::string DataRootFor(const nlohmann::ordered_json& result, const fs::path& descriptor) {
  const YAML::Node d = YAML::Load(ReadFile(descriptor));
  const fs::path root = d["root"] ? fs::path(d["root"].as<std::string>()) : fs::path();
  fs::path recorded = fs::path(result.at("dataset").value("root", std::string())).lexically_normal();
  if (root.empty() || root.is_absolute() || recorded.empty()) return "";
  for (const auto& part : root.lexically_normal()) {
    if (part == "." || part.empty()) continue;
    recorded = recorded.parent_path();
  }
  return recorded.string();
}

// The experiment runner keeps artefacts in <out>/work and results in <out> (or a folder below it).
fs::path FindWorkDir(const fs::path& result_file) {
  fs::path dir = fs::absolute(result_file).parent_path();
  for (int up = 0; up < 3 && !dir.empty(); ++up, dir = dir.parent_path())
    if (IsDirectory(dir / "work")) return dir / "work";
  return {};
}

}  // namespace

Dataset ResultDataset(const nlohmann::ordered_json& result, const RecomputeOptions& o) {
  fs::path descriptor = o.dataset;
  if (descriptor.empty()) descriptor = result.at("dataset").value("descriptor", std::string());
  std::string data_root = o.data_root;
  if (descriptor.empty() || !PathExists(descriptor)) {
    // A dataset given by name (datasets/NAME.yaml) records that descriptor; fall back to the name.
    const DatasetContext ctx = MakeDatasetContext(data_root, o.datasets_dir, o.vocab_root);
    return LoadDataset(YAML::Node(result.at("dataset").at("name").get<std::string>()), ctx);
  }
  if (data_root.empty() && !std::getenv("VPRBENCH_DATA")) data_root = DataRootFor(result, descriptor);
  return LoadDatasetFile(descriptor, MakeDatasetContext(data_root, o.datasets_dir, o.vocab_root));
}

RecomputedRun Recompute(const fs::path& result_file, const RecomputeOptions& o) {
  RecomputedRun run;
  run.result_file = result_file;
  run.result = report::LoadResult(result_file).json;
  for (const char* key : {"predictions", "first_hit"})
    if (!run.result.contains(key) || !run.result[key].is_array())
      ThrowInput("show: result '{}' has no '{}' array (pictures need the ranked images of every query); re-run it with "
                 "this vprbench", result_file.string(), key);
  run.label = run.result.contains("label") && run.result["label"].is_string() ? run.result["label"].get<std::string>()
                                                                                : result_file.stem().string();
  run.dataset = ResultDataset(run.result, o);
  run.config = PipelineConfig::FromCanonicalString(run.result.at("config").get<std::string>());
  RunOptions ro;
  ro.work_dir = o.work_dir.empty() ? FindWorkDir(result_file) : o.work_dir;
  ro.threads = o.threads;
  LogInfo("show: recomputing the matches of {} ({}{})", result_file.string(), run.config.CanonicalString(),
          ro.work_dir.empty() ? "" : ", artefacts from " + ro.work_dir.string());
  const DatasetContext ctx = MakeDatasetContext(o.data_root, o.datasets_dir, o.vocab_root);
  run.out = RunPipeline(run.dataset, run.config, ctx, ro);
  run.db_image_of = run.out.db.ImageOfSegment();
  if (run.result.contains("predictions") && run.result["predictions"].get<std::vector<std::vector<int64_t>>>() != run.out.ranking.images)
    LogWarn("show: the recomputed ranking of {} differs from its recorded predictions (the data changed?); pictures "
            "show the recorded ranking with the recomputed matches", result_file.string());
  return run;
}

std::vector<MatchedPair> MatchedPairs(const RecomputedRun& run, int64_t q, int64_t d, size_t max_pairs) {
  const SegmentMatches& m = run.out.matches;
  const auto& qo = run.out.q.offsets;
  const auto& dbo = run.out.db.offsets;
  if (q < 0 || q + 1 >= static_cast<int64_t>(qo.size())) return {};
  const int voting = std::min(m.k, run.config.ranking.segments_per_query);
  std::vector<MatchedPair> all;
  for (int64_t r = qo[q]; r < qo[q + 1]; ++r)
    for (int j = 0; j < voting; ++j) {
      const int64_t label = m.labels[r * m.k + j];
      if (label < 0 || run.db_image_of[label] != d) continue;
      all.push_back({static_cast<int>(r - qo[q]), static_cast<int>(label - dbo[d]), 1.0 - m.distances[r * m.k + j] / 2.0});
    }
  std::stable_sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return a.similarity > b.similarity; });
  std::vector<MatchedPair> out;
  std::set<int> used_q, used_db;
  for (const auto& p : all) {
    if (out.size() >= max_pairs) break;
    if (used_q.count(p.query_segment) || used_db.count(p.db_segment)) continue;
    used_q.insert(p.query_segment);
    used_db.insert(p.db_segment);
    out.push_back(p);
  }
  return out;
}

std::string OverlayUnavailableReason(const PipelineConfig& c) {
  if (c.regions.source != RegionSourceKind::kSam)
    return fmt::format("no segment overlays: regions.source is {}, not sam", EnumName(c.regions.source));
  if (c.iou_filter.psi < 1.0) return "no segment overlays: the IoU filter drops database SuperSegments";
  return "";
}

std::vector<cv::Mat> SuperSegmentMasks(const ImageMasks& masks, const RegionOptions& regions, const GridMapping& grid) {
  if (masks.count() == 0 || regions.source != RegionSourceKind::kSam) return {};
  const auto source = MakeRegionSource(regions, grid);
  const ImageSegments seg = source->Segments(MasksInput(masks), regions.order > 0, false);
  const SuperSegments ss = ExpandSegments(seg, regions.order);
  const int S = static_cast<int>(masks.count());
  if (ss.order_adjacency.n != S) return {};
  std::vector<cv::Mat> out;
  for (int s = 0; s < S; ++s) {
    cv::Mat m = cv::Mat::zeros(masks.height, masks.width, CV_8UC1);
    for (int u = 0; u < S; ++u)
      if (ss.order_adjacency.at(s, u))
        for (int i = 0; i < masks.height * masks.width; ++i)
          if (masks.mask(u)[i]) m.data[i] = 255;
    out.push_back(m);
  }
  return out;
}

fs::path ImagePath(const Dataset& ds, bool query, const std::string& name) {
  const fs::path& dir = query ? ds.q_dir : ds.db_dir;
  return dir.empty() ? fs::path() : dir / name;
}

}  // namespace vpr::viz
