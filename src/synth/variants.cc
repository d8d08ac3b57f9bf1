#include "synth/variants.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <map>
#include <tuple>

#include "aggregate/pooling.h"
#include "io/caches.h"
#include "io/global_descriptors.h"
#include "util/error.h"
#include "util/log.h"

namespace vpr::synth {
namespace {

std::string JsonString(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o + "\"";
}

}  // namespace

SynthVariantPaths SynthVariantLayout(const fs::path& out_dir) {
  return {out_dir / "ooi_annotations.json", out_dir / "dataset_ooi.yaml", out_dir / "global_descriptors.h5"};
}

size_t WriteSynthOoiAnnotations(const World& world, const fs::path& file) {
  const int sw = world.opts.SamWidth(), sh = world.opts.SamHeight();
  std::string js = "{\n  \"format\": \"vprbench-ooi/1\",\n  \"coordinates\": \"sam\",\n  \"objects\": [\n";
  size_t written = 0;
  for (size_t q = 0; q < world.queries.size(); ++q) {
    const View& v = world.queries[q];
    if (world.positives[q].empty()) continue;
    // Bounding boxes (SAM pixels, [x1, x2) x [y1, y2)) of the place's own objects visible in the view.
    const std::vector<int> labels = RenderLabels(world, v);
    std::map<int, std::array<int, 5>> boxes;  // entity -> x1, y1, x2, y2, area
    for (int y = 0; y < sh; ++y)
      for (int x = 0; x < sw; ++x) {
        const int e = labels[static_cast<size_t>(y) * sw + x];
        if (e < 0 || world.entities[e].kind != EntityKind::kObject || world.entities[e].place != v.place) continue;
        if (std::find(v.transients.begin(), v.transients.end(), e) != v.transients.end()) continue;
        auto [it, fresh] = boxes.try_emplace(e, std::array<int, 5>{x, y, x + 1, y + 1, 0});
        auto& b = it->second;
        b = {std::min(b[0], x), std::min(b[1], y), std::max(b[2], x + 1), std::max(b[3], y + 1), b[4] + 1};
      }
    if (boxes.empty()) continue;
    const auto best = std::max_element(boxes.begin(), boxes.end(), [](const auto& a, const auto& b) {
      return a.second[4] < b.second[4];  // largest area; the lower entity id on ties (map order)
    });
    std::string pos;
    for (int64_t d : world.positives[q]) pos += (pos.empty() ? "" : ", ") + JsonString(world.db[d].name);
    const auto& b = best->second;
    js += fmt::format("{}    {{\"id\": \"ooi-{:03d}\", \"image\": {}, \"box\": [{}, {}, {}, {}], \"positives\": [{}]}}",
                      written ? ",\n" : "", written, JsonString(v.name), b[0], b[1], b[2], b[3], pos);
    ++written;
  }
  js += "\n  ]\n}\n";
  WriteFileAtomic(file, js);
  return written;
}

void WriteSynthOoiDatasetYaml(const World& world, const SynthPaths& P, const fs::path& out_dir) {
  auto rel = [&](const fs::path& p) { return fs::relative(p, out_dir).generic_string(); };
  const std::string yaml = fmt::format(
      "# Objects of interest in the synthetic world of dataset.yaml (`vprbench synth --variants`): database = its\n"
      "# database images, one query per object of ooi_annotations.json (a box in a query image).\n"
      "name: {}_ooi\n"
      "adapter: ooi\n"
      "root: \".\"\n"
      "db_images: cache\n"
      "image_size: [{}, {}]\n"
      "sam_size: [{}, {}]\n"
      "vocabulary:\n"
      "  domain: {}\n"
      "  map: {}\n"
      "caches:\n"
      "  dinov2_vitg14:\n"
      "    db_masks: {}\n"
      "    q_masks: {}\n"
      "    db_features: {}\n"
      "    q_features: {}\n"
      "ground_truth:\n"
      "  annotations: ooi_annotations.json\n"
      "queries_without_positives: skip\n",
      world.opts.DatasetName(), world.opts.width, world.opts.height, world.opts.SamWidth(), world.opts.SamHeight(),
      rel(P.vocabulary), rel(P.vocabulary), rel(P.db_masks), rel(P.q_masks), rel(P.db_features), rel(P.q_features));
  WriteFileAtomic(SynthVariantLayout(out_dir).ooi_dataset_yaml, yaml);
}

void WriteSynthGlobalDescriptors(const World& world, const SynthPaths& P, const fs::path& file) {
  GlobalDescriptorFile g;
  g.method = "synth-gap";
  for (const auto& [views, cache_path, out] :
       {std::tuple{&world.db, &P.db_features, &g.db}, std::tuple{&world.queries, &P.q_features, &g.q}}) {
    const FeatureCache cache(*cache_path);
    out->dim = world.dim;
    for (const View& v : *views) {
      const FeatureGrid f = cache.Read(v.name, 0, 0, world.dim);
      const std::vector<double> gap = GlobalAveragePool(NormalizedPatchFeatures(f), f.dim);
      out->names.push_back(v.name);
      out->data.insert(out->data.end(), gap.begin(), gap.end());
    }
  }
  const fs::path tmp = file.string() + ".tmp";
  WriteGlobalDescriptorFile(tmp, g);
  fs::rename(tmp, file);
}

SynthVariantPaths WriteSynthVariantFiles(const World& world, const fs::path& out_dir) {
  const SynthVariantPaths V = SynthVariantLayout(out_dir);
  const SynthPaths P = SynthLayout(world.opts, out_dir);
  const size_t n = WriteSynthOoiAnnotations(world, V.ooi_annotations);
  WriteSynthOoiDatasetYaml(world, P, out_dir);
  WriteSynthGlobalDescriptors(world, P, V.global_descriptors);
  LogInfo("synth: wrote {} objects of interest, {} and {}", n, V.ooi_dataset_yaml.string(),
          V.global_descriptors.string());
  return V;
}

}  // namespace vpr::synth
