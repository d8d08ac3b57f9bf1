#include "synth/synth.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <unordered_map>

#include "io/caches.h"
#include "io/torch_pt.h"
#include "synth/images.h"
#include "synth/kmeans.h"
#include "synth/masks.h"
#include "synth/rng.h"
#include "util/error.h"
#include "util/log.h"
#include "util/thread_pool.h"

namespace vpr::synth {

namespace {

using ojson = nlohmann::ordered_json;

constexpr int kMaxRedraws = 50;

uint64_t SplitId(const View& v) { return v.split == 'r' ? 0 : 1; }

// Noise-free feature of every entity a view shows: its prototype, plus (objects and buildings) a fixed
// instance offset, so that two instances of a shared prototype are similar but not identical, plus the view's
// photometric shift g (|g| = sigma_image). Every part has its own stream.
std::unordered_map<int, std::vector<double>> ViewMeans(const World& world, const View& view, const std::vector<int>& ents) {
  const int D = world.dim;
  std::vector<double> g(D), u(D);
  Rng r(world.opts.seed, "shift", SplitId(view), static_cast<uint64_t>(view.serial));
  r.UnitVector(D, g.data());
  std::unordered_map<int, std::vector<double>> means;
  for (int e : ents) {
    auto [it, added] = means.try_emplace(e);
    if (!added) continue;
    const Entity& ent = world.entities[e];
    const double* proto = world.proto(ent.proto);
    std::vector<double>& m = it->second;
    m.resize(D);
    const bool instance = world.opts.instance_spread > 0 &&
                          (ent.kind == EntityKind::kObject || ent.kind == EntityKind::kBuilding);
    if (instance) Rng(world.opts.seed, "instance", static_cast<uint64_t>(e)).UnitVector(D, u.data());
    for (int d = 0; d < D; ++d)
      m[d] = proto[d] + (instance ? world.opts.instance_spread * u[d] : 0.0) + world.opts.sigma_image * g[d];
  }
  return means;
}

// One patch feature = normalize(mean + noise); every (view, patch, attempt) has its own stream, so a patch can
// be regenerated alone.
void PatchFeature(const World& world, const View& view, const std::vector<double>& mean, size_t patch, int attempt,
                  double* tmp, float* out) {
  const int D = world.dim;
  Rng r(world.opts.seed, "patch", SplitId(view), static_cast<uint64_t>(view.serial),
        static_cast<uint64_t>(patch) * 64 + static_cast<uint64_t>(attempt));
  const double sd = world.opts.sigma_patch / std::sqrt(static_cast<double>(D));  // E|noise| ~ sigma_patch
  double n2 = 0;
  for (int d = 0; d < D; ++d) {
    tmp[d] = mean[d] + sd * r.Normal();
    n2 += tmp[d] * tmp[d];
  }
  const double inv = 1.0 / std::max(std::sqrt(n2), 1e-12);
  for (int d = 0; d < D; ++d) out[d] = static_cast<float>(tmp[d] * inv);
}

fs::path Partial(const fs::path& p) { return fs::path(p.string() + ".partial"); }

void Publish(const fs::path& partial, const fs::path& final_path) {
  std::error_code ec;
  fs::rename(partial, final_path, ec);
  if (ec) Throw("cannot rename '{}' to '{}': {}", partial.string(), final_path.string(), ec.message());
}

// JSON with one top-level key per line and long arrays one element per line: readable and diff-friendly.
std::string DumpLines(const ojson& j) {
  std::string out = "{\n";
  size_t i = 0;
  for (auto it = j.begin(); it != j.end(); ++it, ++i) {
    out += "  " + ojson(it.key()).dump() + ": ";
    const ojson& v = it.value();
    if (v.is_array() && v.size() > 8) {
      out += "[\n";
      for (size_t k = 0; k < v.size(); ++k) out += "    " + v[k].dump() + (k + 1 < v.size() ? ",\n" : "\n");
      out += "  ]";
    } else {
      out += v.dump();
    }
    out += i + 1 < j.size() ? ",\n" : "\n";
  }
  return out + "}\n";
}

double Round3(double x) { return std::round(x * 1000.0) / 1000.0; }

}  // namespace

SynthPaths SynthLayout(const SynthOptions& opts, const fs::path& out_dir) {
  const std::string n = opts.DatasetName();
  SynthPaths p;
  const fs::path out = out_dir / "out";
  p.db_masks = out / fmt::format("{}_r_masks_{}.h5", n, opts.SamWidth());
  p.q_masks = out / fmt::format("{}_q_masks_{}.h5", n, opts.SamWidth());
  p.db_features = out / fmt::format("{}_r_dino_{}.h5", n, opts.width);
  p.q_features = out / fmt::format("{}_q_dino_{}.h5", n, opts.width);
  p.vocabulary = out_dir / "cache" / "vocabulary" / "dinov2_vitg14" / fmt::format("l31_value_c{}", opts.clusters) / n /
                 "c_centers.pt";
  p.gt_json = out_dir / "gt.json";
  p.world_json = out_dir / "world.json";
  p.dataset_yaml = out_dir / "dataset.yaml";
  return p;
}

std::vector<float> ViewFeatures(const World& world, const View& view, const float* centres, size_t* redrawn,
                                double* min_margin) {
  const SynthOptions& o = world.opts;
  const int D = world.dim;
  const size_t N = static_cast<size_t>(o.GridH()) * o.GridW();
  const std::vector<int> ents = PatchEntities(world, view);
  const auto means = ViewMeans(world, view, ents);
  std::vector<double> tmp(D);
  std::vector<float> f(N * D);
  for (size_t p = 0; p < N; ++p) PatchFeature(world, view, means.at(ents[p]), p, 0, tmp.data(), f.data() + p * D);
  if (centres && o.label_margin > 0) {
    std::vector<float> margin;
    CosineAssign(f.data(), N, D, centres, o.clusters, 1, &margin);
    for (size_t p = 0; p < N; ++p) {
      if (margin[p] >= o.label_margin) continue;
      if (redrawn) ++*redrawn;
      for (int attempt = 1; attempt <= kMaxRedraws && margin[p] < o.label_margin; ++attempt) {
        PatchFeature(world, view, means.at(ents[p]), p, attempt, tmp.data(), f.data() + p * D);
        std::vector<float> m1;
        CosineAssign(f.data() + p * D, 1, D, centres, o.clusters, 1, &m1);
        margin[p] = m1[0];
      }
    }
    if (min_margin) *min_margin = *std::min_element(margin.begin(), margin.end());
  }
  return f;
}

SynthSummary WriteSynthDataset(const SynthOptions& opts, const fs::path& out_dir) {
  const auto t0 = std::chrono::steady_clock::now();
  const World world = BuildWorld(opts);  // checks opts
  return WriteSynthWorld(world, out_dir, t0);
}

SynthSummary WriteSynthWorld(const World& world, const fs::path& out_dir, std::chrono::steady_clock::time_point t0) {
  const SynthOptions& opts = world.opts;
  opts.Check();
  const int threads = ResolveThreads(opts.threads);
  const size_t window = static_cast<size_t>(2 * threads);
  SynthSummary sum;
  sum.paths = SynthLayout(opts, out_dir);
  const SynthPaths& P = sum.paths;
  EnsureDir(P.db_masks.parent_path());
  EnsureDir(P.vocabulary.parent_path());
  const int sh = opts.SamHeight(), sw = opts.SamWidth(), gh = opts.GridH(), gw = opts.GridW(), D = opts.dim;
  const std::string name = opts.DatasetName();
  LogInfo("synth: {} ({} preset, seed {}): {} db + {} query images, {}x{} (grid {}x{}, SAM {}x{}), D = {}, {} places",
          name, opts.preset, opts.seed, world.db.size(), world.queries.size(), opts.width, opts.height, gh, gw, sw,
          sh, D, world.places.size());

  // ---- masks ----
  struct ImageRecord {
    size_t masks = 0;
    int attempts = 1;
    bool degenerate = false;
    std::array<int, 2> pair{-1, -1};
    std::vector<std::string> provenance;  // kept for edge-case images only
  };
  std::vector<ImageRecord> db_rec(world.db.size()), q_rec(world.queries.size());
  auto write_masks = [&](const std::vector<View>& views, std::vector<ImageRecord>& rec, const fs::path& path) {
    MaskCacheWriter writer(Partial(path));
    std::vector<MaskSet> slots(window);
    OrderedParallel(
        views.size(), threads, window,
        [&](size_t i, int) { slots[i % window] = MakeMasks(world, views[i], RenderLabels(world, views[i])); },
        [&](size_t i) {
          MaskSet& m = slots[i % window];
          writer.Add(views[i].name, sh, sw, m.bits, m.meta);
          rec[i].masks = m.count();
          rec[i].attempts = m.attempts;
          rec[i].degenerate = m.degenerate;
          rec[i].pair = m.dup_pair;
          if (views[i].edge != Edge::kNone && views[i].edge != Edge::kNoPositives) rec[i].provenance = m.provenance;
          m = MaskSet();  // free the slot's bits early
        });
    writer.Close();
    Publish(Partial(path), path);
  };
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  write_masks(world.db, db_rec, P.db_masks);
  write_masks(world.queries, q_rec, P.q_masks);
  LogDebug("synth: masks written after {:.2f} s", elapsed());

  // ---- vocabulary: cosine k-means on (a sample of) the database patches ----
  const size_t N = static_cast<size_t>(gh) * gw;
  const size_t total = world.db.size() * N;
  const size_t n_sample = std::min(total, static_cast<size_t>(opts.vocab_sample));
  std::vector<uint64_t> picks;
  if (n_sample == total) {
    picks.resize(total);
    for (size_t i = 0; i < total; ++i) picks[i] = i;
  } else {
    Rng vs(opts.seed, "vocab-sample");
    picks = vs.Sample(total, n_sample);
  }
  std::vector<float> sample(n_sample * D);
  {
    // Rows of each database image inside `picks` (sorted, so image-major).
    std::vector<size_t> first(world.db.size() + 1, 0);
    for (size_t k = 0, img = 0; img <= world.db.size(); ++img) {
      while (k < picks.size() && picks[k] / N < img) ++k;
      first[img] = k;
    }
    ParallelFor(world.db.size(), threads, [&](size_t img, int) {
      if (first[img] == first[img + 1]) return;
      const View& v = world.db[img];
      const std::vector<int> ents = PatchEntities(world, v);
      const auto means = ViewMeans(world, v, ents);
      std::vector<double> tmp(D);
      for (size_t k = first[img]; k < first[img + 1]; ++k) {
        const size_t p = picks[k] % N;
        PatchFeature(world, v, means.at(ents[p]), p, 0, tmp.data(), sample.data() + k * D);
      }
    });
  }
  const KMeansResult km = CosineKMeans(sample.data(), n_sample, D, opts.clusters, opts.kmeans_iterations,
                                       StreamSeed(opts.seed, "kmeans"), threads);
  sample = {};
  sum.vocab_norm_min = std::numeric_limits<float>::infinity();
  for (int c = 0; c < opts.clusters; ++c) {
    double n2 = 0;
    for (int d = 0; d < D; ++d) n2 += double(km.centres[c * D + d]) * km.centres[c * D + d];
    const float nrm = static_cast<float>(std::sqrt(n2));
    sum.vocab_norm_min = std::min(sum.vocab_norm_min, nrm);
    sum.vocab_norm_max = std::max(sum.vocab_norm_max, nrm);
  }
  // torch.save names the archive folder after the file stem, as in the released vocabularies.
  SaveTorchTensor(P.vocabulary, {opts.clusters, D}, km.centres, "c_centers");
  LogDebug("synth: vocabulary ({} patches, {} iterations) written after {:.2f} s", n_sample, km.iterations, elapsed());

  // ---- features ----
  sum.min_label_margin = std::numeric_limits<double>::infinity();
  auto write_features = [&](const std::vector<View>& views, const fs::path& path) {
    FeatureCacheWriter writer(Partial(path));
    std::vector<std::vector<float>> slots(window);
    std::vector<size_t> redrawn(window);
    std::vector<double> margins(window);
    OrderedParallel(
        views.size(), threads, window,
        [&](size_t i, int) {
          redrawn[i % window] = 0;
          margins[i % window] = std::numeric_limits<double>::infinity();
          slots[i % window] = ViewFeatures(world, views[i], km.centres.data(), &redrawn[i % window], &margins[i % window]);
        },
        [&](size_t i) {
          writer.Add(views[i].name, gh, gw, D, slots[i % window].data());
          sum.patches_redrawn += redrawn[i % window];
          sum.min_label_margin = std::min(sum.min_label_margin, margins[i % window]);
          slots[i % window] = {};
        });
    writer.Close();
    Publish(Partial(path), path);
  };
  write_features(world.db, P.db_features);
  write_features(world.queries, P.q_features);
  LogDebug("synth: features written after {:.2f} s", elapsed());

  // ---- summary numbers ----
  sum.db_images = world.db.size();
  sum.q_images = world.queries.size();
  sum.min_masks = std::numeric_limits<size_t>::max();
  for (const auto* rec : {&db_rec, &q_rec})
    for (const auto& r : *rec) {
      (rec == &db_rec ? sum.db_masks : sum.q_masks) += r.masks;
      sum.min_masks = std::min(sum.min_masks, r.masks);
      sum.max_masks = std::max(sum.max_masks, r.masks);
      sum.images_redrawn += r.attempts > 1;
      sum.images_degenerate += r.degenerate;
    }
  sum.mean_masks = double(sum.db_masks + sum.q_masks) / double(sum.db_images + sum.q_images);
  for (const auto& p : world.positives) sum.queries_without_positives += p.empty();
  if (sum.images_degenerate > 0)
    LogWarn("synth: {} images still have a near-degenerate Delaunay configuration after {} mask draws (see world.json)",
            sum.images_degenerate, 50);

  // ---- gt.json ----
  {
    ojson gt;
    gt["rule"] = fmt::format(
        "database images within {} m of the query; (east, north) = float fields 1 and 2 of the '@'-split file name "
        "(VG / SF-XL names); indices into db_names",
        kPositiveRadius);
    gt["radius_m"] = kPositiveRadius;
    ojson dbn = ojson::array(), qn = ojson::array(), pos = ojson::array();
    for (const auto& v : world.db) dbn.push_back(v.name);
    for (const auto& v : world.queries) qn.push_back(v.name);
    for (const auto& p : world.positives) pos.push_back(p);
    gt["db_names"] = dbn;
    gt["q_names"] = qn;
    gt["positives"] = pos;
    WriteFileAtomic(P.gt_json, DumpLines(gt));
  }

  if (opts.images) {
    const size_t n = WriteViewImages(world, out_dir, threads);
    LogDebug("synth: {} images written after {:.2f} s", n, elapsed());
  }

  const auto t1 = std::chrono::steady_clock::now();
  sum.seconds = std::chrono::duration<double>(t1 - t0).count();

  // ---- world.json ----
  {
    ojson w;
    w["generator"] = "vprbench synth";
    w["preset"] = opts.preset;
    w["name"] = name;
    w["seed"] = opts.seed;
    w["image_size"] = {opts.width, opts.height};
    w["sam_size"] = {sw, sh};
    w["grid"] = {gh, gw};
    w["dim"] = D;
    w["m_per_px"] = world.m_per_px;
    w["positive_radius_m"] = kPositiveRadius;
    w["options"] = {{"db_per_place", opts.db_per_place},
                    {"masks_per_image_target", opts.masks_per_image},
                    {"min_mask_px", opts.min_mask_px},
                    {"p_drop", opts.p_drop},
                    {"p_part", opts.p_part},
                    {"p_merge", opts.p_merge},
                    {"p_split_background", opts.p_split_background},
                    {"edge_cases", opts.edge_cases},
                    {"with_collinear", opts.with_collinear},
                    {"classes", opts.classes},
                    {"shared_objects", opts.shared_objects},
                    {"shared_facades", opts.shared_facades},
                    {"ground_tiles", opts.ground_tiles},
                    {"unique_classes", opts.unique_classes},
                    {"p_shared_object", opts.p_shared_object},
                    {"p_shared_facade", opts.p_shared_facade},
                    {"places_per_theme", opts.places_per_theme},
                    {"object_scale", {{"shared", opts.shared_object_scale}, {"unique", opts.unique_object_scale}}},
                    {"transients_per_view", opts.transients_per_view},
                    {"transient_scale", opts.transient_scale},
                    {"proto_spread", opts.proto_spread},
                    {"instance_spread", opts.instance_spread},
                    {"sigma_image", opts.sigma_image},
                    {"sigma_patch", opts.sigma_patch},
                    {"window_stride", opts.window_stride},
                    {"query_shift", {opts.query_shift_min, opts.query_shift_max}}};
    size_t n_db_places = 0;
    for (const auto& pl : world.places) n_db_places += pl.in_database;
    w["counts"] = {{"db", sum.db_images},
                   {"queries", sum.q_images},
                   {"queries_without_positives", sum.queries_without_positives},
                   {"places", world.places.size()},
                   {"db_places", n_db_places},
                   {"entities", world.entities.size()},
                   {"prototypes", world.num_protos()},
                   {"shared_prototypes", world.num_shared_protos},
                   {"db_masks", sum.db_masks},
                   {"q_masks", sum.q_masks},
                   {"masks_per_image", {{"mean", Round3(sum.mean_masks)}, {"min", sum.min_masks}, {"max", sum.max_masks}}}};
    w["vocabulary"] = {{"path", fs::relative(P.vocabulary, out_dir).generic_string()},
                       {"clusters", opts.clusters},
                       {"dim", D},
                       {"kmeans", "cosine assignment to normalised centres, mean update"},
                       {"kmeans_iterations", km.iterations},
                       {"sample_patches", n_sample},
                       {"cluster_sizes", km.sizes},
                       {"row_norm_min", sum.vocab_norm_min},
                       {"row_norm_max", sum.vocab_norm_max},
                       {"label_margin_threshold", opts.label_margin},
                       {"min_label_margin", opts.label_margin > 0 ? sum.min_label_margin : 0.0},
                       {"patches_redrawn", sum.patches_redrawn}};
    w["delaunay_screening"] = {{"max_masks", opts.degeneracy_check_max_masks},
                               {"images_redrawn", sum.images_redrawn},
                               {"images_degenerate", sum.images_degenerate}};
    ojson edges = ojson::array(), images = ojson::array();
    for (const auto* views : {&world.db, &world.queries}) {
      const auto& rec = views == &world.db ? db_rec : q_rec;
      for (size_t i = 0; i < views->size(); ++i) {
        const View& v = (*views)[i];
        ojson im = {{"name", v.name},          {"split", std::string(1, v.split)},
                    {"index", i},              {"place", v.place},
                    {"window", v.window},      {"x0", Round3(v.x0)},
                    {"y0", Round3(v.y0)},      {"masks", rec[i].masks}};
        if (v.edge != Edge::kNone) im["edge"] = EdgeName(v.edge);
        if (rec[i].attempts > 1) im["mask_attempts"] = rec[i].attempts;
        if (rec[i].degenerate) im["degenerate"] = true;
        images.push_back(im);
        if (v.edge == Edge::kNone) continue;
        ojson e = {{"split", std::string(1, v.split)}, {"index", i}, {"kind", EdgeName(v.edge)},
                   {"masks", rec[i].masks},             {"name", v.name}};
        if (v.edge == Edge::kDupCentroid) e["pair"] = rec[i].pair;
        if (!rec[i].provenance.empty()) e["mask_provenance"] = rec[i].provenance;
        edges.push_back(e);
      }
    }
    w["edge_cases"] = edges;
    w["images"] = images;
    WriteFileAtomic(P.world_json, DumpLines(w));
  }

  // ---- dataset.yaml (docs/dataset-yaml.md); root "." = the folder of this file ----
  {
    auto rel = [&](const fs::path& p) { return fs::relative(p, out_dir).generic_string(); };
    const std::string vocab = rel(P.vocabulary);
    const std::string yaml = fmt::format(
        "# Synthetic dataset written by `vprbench synth --preset {} --seed {}` (see world.json).\n"
        "name: {}\n"
        "adapter: vg\n"
        "root: \".\"\n"
        "db_images: cache\n"
        "q_images: cache\n"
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
        "  radius: {}\n"
        "queries_without_positives: skip\n"
        "expected_counts: {{db: {}, query: {}}}\n{}",
        opts.preset, opts.seed, name, opts.width, opts.height, sw, sh, vocab, vocab, rel(P.db_masks), rel(P.q_masks),
        rel(P.db_features), rel(P.q_features), kPositiveRadius, sum.db_images, sum.q_images,
        opts.images ? fmt::format("db_dir: {}\nq_dir: {}\n", rel(DatabaseImageDir(out_dir)), rel(QueryImageDir(out_dir)))
                    : std::string());
    WriteFileAtomic(P.dataset_yaml, yaml);
  }
  LogInfo("synth: wrote {} ({} + {} masks, {:.1f} per image [{}, {}], {} queries without positives, {} patch "
          "redraws) in {:.2f} s",
          out_dir.string(), sum.db_masks, sum.q_masks, sum.mean_masks, sum.min_masks, sum.max_masks,
          sum.queries_without_positives, sum.patches_redrawn, sum.seconds);
  return sum;
}

}  // namespace vpr::synth
