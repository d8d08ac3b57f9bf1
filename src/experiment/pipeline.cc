#include "experiment/pipeline.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <ctime>
#include <set>

#include "aggregate/pca.h"
#include "aggregate/vocabulary.h"
#include "eval/revisitop.h"
#include "experiment/describe.h"
#include "io/caches.h"
#include "io/sklearn_pca.h"
#include "search/index.h"
#include "segments/grid.h"
#include "util/blas.h"
#include "util/error.h"
#include "util/log.h"
#include "util/progress.h"
#include "util/strings.h"
#include "util/thread_pool.h"

namespace vpr {
namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Every listed image must be in both caches of its split; say which are missing, where.
void CheckNames(const std::string& split, const std::vector<std::string>& names, const MaskCache* masks,
                const FeatureCache& features, const std::string& dataset) {
  if (names.empty()) ThrowInput("dataset '{}' has no {} images", dataset, split);
  std::set<std::string> m, f;
  if (masks)
    for (auto& n : masks->ImageNames()) m.insert(std::move(n));
  for (auto& n : features.ImageNames()) f.insert(std::move(n));
  auto report = [&](const std::set<std::string>& have, const fs::path& file, const char* kind,
                    const std::set<std::string>* other_names, const fs::path& other) {
    std::vector<std::string> missing;
    for (const auto& n : names)
      if (!have.count(n)) missing.push_back(n);
    if (missing.empty()) return;
    std::vector<std::string> shown(missing.begin(), missing.begin() + std::min<size_t>(missing.size(), 5));
    const bool in_other = other_names && other_names->count(missing[0]) > 0;
    ThrowInput("dataset '{}': {} of {} {} images are missing from the {} cache '{}' (first: '{}'{}){}", dataset,
               missing.size(), names.size(), split, kind, file.string(), Join(shown, "', '"),
               missing.size() > 5 ? ", ..." : "",
               in_other ? fmt::format("; '{}' is present in '{}'", missing[0], other.string()) : "");
  };
  if (masks) report(m, masks->path(), "masks", &f, features.path());
  report(f, features.path(), "features", masks ? &m : nullptr, masks ? masks->path() : fs::path());
}

std::string FileStamp(const fs::path& p) {
  std::error_code ec;
  const auto size = fs::file_size(p, ec);
  const auto t = fs::last_write_time(p, ec).time_since_epoch().count();
  // weakly_canonical: "root/./out/x.h5" and "root/out/x.h5" are the same file.
  return fmt::format("{}:{}:{}", fs::weakly_canonical(fs::absolute(p), ec).string(), size, t);
}

// Bump when the artefact format or the descriptor arithmetic changes: old artefacts are then not reused.
constexpr const char* kArtefactVersion = "artefacts-v1";

// What the artefacts depend on besides the configuration: the image lists, the cache files, the vocabulary
// and the PCA model file.
std::string DatasetIdentity(const Dataset& ds, const CacheFiles& files, const fs::path& vocab, const fs::path& pca_model) {
  return fmt::format("{}|{}|{}|{}|{}x{}|{}x{}|{}|{}|{}|{}|{}|{}", kArtefactVersion, ds.name,
                     HexKey(Join(ds.db_images, "\n")), HexKey(Join(ds.q_images, "\n")), ds.image_width,
                     ds.image_height, ds.sam_width, ds.sam_height, FileStamp(files.db_masks), FileStamp(files.q_masks),
                     FileStamp(files.db_features), FileStamp(files.q_features), FileStamp(vocab),
                     pca_model.empty() ? std::string("-") : FileStamp(pca_model));
}

std::string GroundTruthKey(const Dataset& ds) {
  std::string s = fmt::format("{}|{}|{}|{}|", ds.gt.rule, ds.gt.radius, ds.queries_without_positives, ds.evaluation);
  for (size_t q = 0; q < ds.gt.positives.size(); ++q) {
    s += fmt::format("{};", fmt::join(ds.gt.positives[q], ","));
    if (q < ds.gt.junk.size() && !ds.gt.junk[q].empty()) s += fmt::format("j{};", fmt::join(ds.gt.junk[q], ","));
  }
  return HexKey(s);
}

fs::path ResolvedVocabulary(const Dataset& ds, const PipelineConfig& cfg, const DatasetContext& ctx) {
  const std::string& v = cfg.vocabulary;
  if (v != "domain" && v != "map" && fs::path(v).is_relative() &&
      (v.find('/') != std::string::npos || EndsWith(v, ".pt")))
    return ResolveDatasetPath(v, ds);
  return ResolveVocabulary(ds, v, cfg.backbone, ctx);
}

struct SplitInput {
  std::string split;  // "database" / "query"
  const std::vector<std::string>* names;
  const MaskCache* masks;
  const FeatureCache* features;
};

// Reads image i of a split and computes its SuperSegment VLADs (steps 1-6); errors get the dataset, split and
// image index prepended. Without a masks cache (the global AnyLoc baseline) only the features are read.
ImageDescription DescribeOne(const SplitInput& in, size_t i, const Dataset& ds, const ImageDescriber& d,
                             const Vocabulary& vocab) {
  const std::string& name = (*in.names)[i];
  try {
    ImageMasks masks;
    masks.image = name;
    if (in.masks) {
      masks = in.masks->Read(name, false, ds.sam_height, ds.sam_width);
      if (masks.count() == 0) {
        // SAM found nothing: the image has no segments (a query with none counts as a miss).
        ImageDescription empty;
        empty.dim = d.out_dim();
        return empty;
      }
    }
    const FeatureGrid f = in.features->Read(name, d.grid().grid_h(), d.grid().grid_w(), vocab.dim);
    return d.DescribeVlad(masks, f, false);
  } catch (const InputError& e) {
    ThrowInput("dataset '{}', {} image {} ('{}'): {}", ds.name, in.split, i, name, e.what());
  }
}

// Images are described in fixed groups of kGroup consecutive images: one task per group on the thread pool,
// one PCA product per group. The grouping never depends on the thread count.
constexpr size_t kGroup = 4;

SplitDescriptors DescribeSplit(const SplitInput& in, const Dataset& ds, const ImageDescriber& d,
                               const Vocabulary& vocab, const fs::path& dir, const std::string& prefix, int threads,
                               int64_t part_bytes) {
  const int64_t n = static_cast<int64_t>(in.names->size());
  SplitDescriptors out;
  out.dim = d.out_dim();
  const int64_t done = dir.empty() ? 0 : LoadDescriptorParts(dir, prefix, out.dim, n, &out);
  if (done > 0) LogInfo("{}: reusing descriptors of {} of {} images from '{}'", in.split, done, n, dir.string());
  if (done == n) return out;
  std::optional<DescriptorPartWriter> writer;
  if (!dir.empty()) writer.emplace(dir, prefix, out.dim, done, part_bytes);
  Progress progress(fmt::format("{} descriptors", in.split), static_cast<size_t>(n - done));
  // Groups are aligned to absolute multiples of kGroup (a resumed run groups images as a fresh run does;
  // parts end only at group boundaries), so the PCA products and hence the descriptors are the same.
  std::vector<size_t> starts;
  for (size_t i = static_cast<size_t>(done); i < static_cast<size_t>(n); i = (i / kGroup + 1) * kGroup) starts.push_back(i);
  starts.push_back(static_cast<size_t>(n));
  const size_t groups = starts.size() - 1;
  const size_t window = static_cast<size_t>(threads) + 1;
  std::vector<std::vector<ImageDescription>> slots(window);
  OrderedParallel(
      groups, threads, window,
      [&](size_t g, int) {
        auto& slot = slots[g % window];
        slot.clear();
        for (size_t i = starts[g]; i < starts[g + 1]; ++i) slot.push_back(DescribeOne(in, i, ds, d, vocab));
        std::vector<ImageDescription*> ptrs;
        for (auto& r : slot) ptrs.push_back(&r);
        d.Project(ptrs);
      },
      [&](size_t g) {
        auto& slot = slots[g % window];
        for (size_t j = 0; j < slot.size(); ++j) {
          ImageDescription& r = slot[j];
          const size_t i = starts[g] + j;
          if (r.num_segments == 0 && in.masks)
            LogWarn("dataset '{}': {} image '{}' has zero masks in '{}': it yields no segments{}", ds.name, in.split,
                    (*in.names)[i], in.masks->path().string(),
                    in.split == "query" ? " and counts as a miss" : " and cannot be retrieved");
          out.Append(r.descriptors.data(), r.num_segments);
          if (writer) writer->Add(r.descriptors.data(), r.num_segments);
          progress.Tick();
        }
        if (writer) writer->FlushIfFull();
        slot.clear();
      });
  if (writer) writer->Flush();
  progress.Finish();
  return out;
}

// SPEC 1.4: database SuperSegment descriptors (float32) for the PCA fit: per image a random subset of
// int(S * min(1, max_samples / total)) segments, stopping after the image that reaches max_samples.
// Subsets come from a per-image seeded shuffle (independent of the thread count); with ratio 1 all segments
// are taken in their natural order.
std::vector<float> SamplePcaTraining(const SplitInput& in, const Dataset& ds, const PipelineConfig& cfg,
                                     const GridMapping& grid, const Vocabulary& vocab, int threads,
                                     int64_t* n_samples, double* ratio_out) {
  const int64_t n = static_cast<int64_t>(in.names->size());
  int64_t total = 0;
  for (const auto& name : *in.names) total += in.masks ? in.masks->CountMasks(name) : 1;
  if (total == 0) ThrowInput("dataset '{}': the database has no segments to fit a PCA on", ds.name);
  const double ratio = std::min(1.0, static_cast<double>(cfg.pca.max_samples) / static_cast<double>(total));
  *ratio_out = ratio;
  PipelineConfig raw = cfg;
  raw.pca.enabled = false;
  ImageDescriber vlad_only(raw, grid, vocab, nullptr);
  const int dim = vlad_only.out_dim();
  std::vector<float> X;
  int64_t accumulated = 0;
  std::atomic<bool> stop{false};
  const size_t window = static_cast<size_t>(2 * threads);
  std::vector<std::vector<float>> slots(window);
  // Exact bound: with ratio < 1 the per-image int(S * ratio) sum to at most max_samples.
  X.reserve(static_cast<size_t>(std::min(total, cfg.pca.max_samples)) * dim);
  Progress progress("PCA training descriptors", static_cast<size_t>(n));
  OrderedParallel(
      static_cast<size_t>(n), threads, window,
      [&](size_t i, int) {
        slots[i % window].clear();
        if (stop) return;
        const ImageDescription r = DescribeOne(in, i, ds, vlad_only, vocab);
        const int S = r.num_segments;
        const auto take = static_cast<int64_t>(static_cast<double>(S) * ratio);  // Python int() truncation
        std::vector<int> rows(S);
        for (int s = 0; s < S; ++s) rows[s] = s;
        if (ratio < 1.0) {
          std::mt19937_64 rng(DeriveSeed(cfg.pca.seed, i));
          for (int s = S - 1; s > 0; --s) std::swap(rows[s], rows[rng() % static_cast<uint64_t>(s + 1)]);
        }
        auto& slot = slots[i % window];
        slot.resize(static_cast<size_t>(take) * dim);
        // float32, as the reference fits on gd.to(torch.float32)
        for (int64_t j = 0; j < take; ++j)
          std::copy_n(r.vlad.data() + static_cast<size_t>(rows[j]) * dim, dim, slot.data() + j * dim);
      },
      [&](size_t i) {
        progress.Tick();
        if (accumulated >= cfg.pca.max_samples) return;
        auto& slot = slots[i % window];
        X.insert(X.end(), slot.begin(), slot.end());
        accumulated += static_cast<int64_t>(slot.size() / dim);
        slot = std::vector<float>();
        if (accumulated >= cfg.pca.max_samples) stop = true;
      });
  progress.Finish();
  *n_samples = accumulated;
  return X;
}

}  // namespace

fs::path ResolveDatasetPath(const fs::path& p, const Dataset& ds) {
  if (p.is_absolute() || ds.root.empty()) return p;
  return ds.root / p;
}

std::string RunIdentity(const Dataset& ds, const PipelineConfig& cfg, const DatasetContext& ctx) {
  const CacheFiles& files = ds.Caches(cfg.backbone);
  const fs::path model = cfg.pca.enabled && !cfg.pca.model.empty() ? ResolveDatasetPath(cfg.pca.model, ds) : fs::path();
  return HexKey(DatasetIdentity(ds, files, ResolvedVocabulary(ds, cfg, ctx), model) + "#" + GroundTruthKey(ds) + "#" +
                cfg.CanonicalString());
}

ArtefactDirs CellArtefactDirs(const Dataset& ds, const PipelineConfig& cfg, const DatasetContext& ctx,
                              const fs::path& work_dir) {
  const CacheFiles& files = ds.Caches(cfg.backbone);
  const fs::path model = cfg.pca.enabled && !cfg.pca.model.empty() ? ResolveDatasetPath(cfg.pca.model, ds) : fs::path();
  const std::string identity = DatasetIdentity(ds, files, ResolvedVocabulary(ds, cfg, ctx), model);
  return {work_dir / ds.name / HexKey(identity + "#" + cfg.DescriptorKey()),
          work_dir / ds.name / ("pca-" + HexKey(identity + "#" + cfg.PcaKey()))};
}

RunOutput RunPipeline(const Dataset& ds, const PipelineConfig& cfg, const DatasetContext& ctx, const RunOptions& opt) {
  cfg.Check();
  const auto t_total = Clock::now();
  const int threads = ResolveThreads(opt.threads);
  nlohmann::ordered_json times = nlohmann::ordered_json::object();
  const bool global = cfg.regions.source == "global";

  const CacheFiles& files = ds.Caches(cfg.backbone);
  auto t0 = Clock::now();
  // The global (AnyLoc) baseline reads no masks: their caches need not exist.
  std::optional<MaskCache> dbm, qm;
  if (!global) {
    dbm.emplace(files.db_masks);
    qm.emplace(files.q_masks);
  }
  const FeatureCache dbf(files.db_features, files.features_dataset), qf(files.q_features, files.features_dataset);
  CheckNames("database", ds.db_images, dbm ? &*dbm : nullptr, dbf, ds.name);
  CheckNames("query", ds.q_images, qm ? &*qm : nullptr, qf, ds.name);
  if (ds.gt.num_queries() != ds.q_images.size())
    ThrowInput("dataset '{}': the ground truth has {} queries but there are {} query images", ds.name,
               ds.gt.num_queries(), ds.q_images.size());
  const fs::path vocab_path = ResolvedVocabulary(ds, cfg, ctx);
  const Vocabulary vocab = Vocabulary::Load(vocab_path);
  const GridMapping grid(ds.image_width, ds.image_height, ds.sam_width, ds.sam_height);
  // Pre-flight on the first image of each split: wrong sizes fail now, not after an hour of descriptors.
  for (const auto* f : {&dbf, &qf}) {
    const std::string& first = f == &dbf ? ds.db_images.front() : ds.q_images.front();
    const auto [D, h, w] = f->Shape(first);
    if (D != vocab.dim)
      ThrowInput("dataset '{}': features in '{}' have D={} (image '{}'), but the vocabulary '{}' has D={}", ds.name,
                 f->path().string(), D, first, vocab_path.string(), vocab.dim);
    if (h != grid.grid_h() || w != grid.grid_w())
      ThrowInput("dataset '{}': the feature grid of image '{}' in '{}' is {}x{} (h x w), but image_size {}x{} gives {}x{}",
                 ds.name, first, f->path().string(), h, w, ds.image_width, ds.image_height, grid.grid_h(),
                 grid.grid_w());
  }
  const fs::path pca_model =
      cfg.pca.enabled && !cfg.pca.model.empty() ? ResolveDatasetPath(cfg.pca.model, ds) : fs::path();
  times["open"] = Seconds(t0);

  const std::string identity = DatasetIdentity(ds, files, vocab_path, pca_model);
  fs::path key_dir, pca_dir;
  if (!opt.work_dir.empty()) {
    key_dir = opt.work_dir / ds.name / HexKey(identity + "#" + cfg.DescriptorKey());
    if (opt.fresh) fs::remove_all(key_dir);
    EnsureDir(key_dir);
    WriteFileAtomic(key_dir / "key.txt", identity + "\n" + cfg.DescriptorKey() + "\n");
    pca_dir = opt.work_dir / ds.name / ("pca-" + HexKey(identity + "#" + cfg.PcaKey()));
    if (opt.fresh) fs::remove_all(pca_dir);
  }

  // BLAS runs single-threaded inside our per-image workers (see util/blas.h).
  const ScopedBlasThreads blas_one(1);

  // ---- PCA (SPEC 1.4 / step 7) ----
  std::optional<PcaModel> pca;
  nlohmann::ordered_json pca_info = nullptr;
  const SplitInput db_in{"database", &ds.db_images, dbm ? &*dbm : nullptr, &dbf};
  const SplitInput q_in{"query", &ds.q_images, qm ? &*qm : nullptr, &qf};
  if (cfg.pca.enabled) {
    t0 = Clock::now();
    if (!pca_model.empty()) {
      pca = PcaModel::FromSklearn(LoadSklearnPca(pca_model));
      // The configuration string must describe the model that is applied.
      if (pca->n_components != cfg.pca.components || pca->whiten != cfg.pca.whiten)
        ThrowConfig("pca.model '{}' has {} components, whiten={}; set pca.components: {} and pca.whiten: {} to apply it",
                    pca_model.string(), pca->n_components, pca->whiten, pca->n_components, pca->whiten);
      pca_info = {{"source", "file"}, {"path", pca_model.string()}, {"components", pca->n_components}};
      times["pca_load"] = Seconds(t0);
    } else {
      // A fitted PCA is reused when both of its files are there and readable (pca.json is written first).
      if (!pca_dir.empty() && fs::exists(pca_dir / "pca.pkl") && fs::exists(pca_dir / "pca.json")) {
        try {
          pca_info = nlohmann::ordered_json::parse(ReadFile(pca_dir / "pca.json"));
          pca = PcaModel::FromSklearn(LoadSklearnPca(pca_dir / "pca.pkl"));
          pca_info["reused"] = true;
          pca_info["path"] = (pca_dir / "pca.pkl").string();
          LogInfo("reusing the PCA fitted earlier ({})", (pca_dir / "pca.pkl").string());
          times["pca_load"] = Seconds(t0);
        } catch (const std::exception& e) {
          LogWarn("the PCA artefact in '{}' is unusable ({}); fitting again", pca_dir.string(), e.what());
          pca.reset();
        }
      }
      if (!pca) {
        int64_t n_samples = 0;
        double ratio = 1.0;
        std::vector<float> X = SamplePcaTraining(db_in, ds, cfg, grid, vocab, threads, &n_samples, &ratio);
        const double t_sample = Seconds(t0);
        const auto t1 = Clock::now();
        PcaFitOptions fo;
        fo.n_components = cfg.pca.components;
        fo.whiten = cfg.pca.whiten;
        fo.solver = cfg.pca.solver;
        fo.seed = cfg.pca.seed;
        fo.threads = threads;
        PcaFitReport report;
        {
          const ScopedBlasThreads blas_all(threads);  // one big fit: the solver blocks its products itself
          pca = FitPca(X.data(), n_samples, vocab.num_clusters * vocab.dim, fo, &report);
        }
        X = std::vector<float>();
        const double t_fit = Seconds(t1);
        pca_info = {{"source", "fit"},          {"samples", n_samples},       {"sampling_ratio", ratio},
                    {"seed", cfg.pca.seed},     {"solver", report.solver},    {"components", pca->n_components},
                    {"sample_seconds", t_sample}, {"fit_seconds", t_fit}};
        if (!pca_dir.empty()) {
          WriteFileAtomic(pca_dir / "pca.json", pca_info.dump(2));
          SaveSklearnPca(pca_dir / "pca.pkl", pca->ToSklearn());
          pca_info["path"] = (pca_dir / "pca.pkl").string();
        }
        times["pca_sample"] = t_sample;
        times["pca_fit"] = t_fit;
      }
    }
  }

  // ---- descriptors (steps 1-7) ----
  const ImageDescriber describer(cfg, grid, vocab, pca ? &*pca : nullptr);
  RunOutput out;
  t0 = Clock::now();
  out.db = DescribeSplit(db_in, ds, describer, vocab, key_dir, "db", threads, opt.part_bytes);
  times["db_descriptors"] = Seconds(t0);
  t0 = Clock::now();
  out.q = DescribeSplit(q_in, ds, describer, vocab, key_dir, "q", threads, opt.part_bytes);
  times["query_descriptors"] = Seconds(t0);
  if (out.db.segments() == 0) ThrowInput("dataset '{}': no database image has any segment", ds.name);

  // ---- search (step 8) ----
  t0 = Clock::now();
  std::unique_ptr<Index> index = MakeIndex(cfg.index.spec, out.db.dim, threads);
  index->Add(out.db.data.data(), out.db.segments());
  if (!opt.keep_descriptors) out.db.data = std::vector<float>();  // the index holds its own copy
  times["index_build"] = Seconds(t0);
  const int k = cfg.index.search_k;
  out.matches.rows = out.q.segments();
  out.matches.k = k;
  const std::string match_key = HexKey(index->name() + fmt::format(":k{}", k));
  const fs::path match_file = key_dir.empty() ? fs::path() : key_dir / fmt::format("matches-{}.bin", match_key);
  const fs::path match_time = key_dir.empty() ? fs::path() : key_dir / fmt::format("matches-{}.json", match_key);
  t0 = Clock::now();
  double search_seconds = 0;
  bool search_reused = false;
  if (!match_file.empty() && fs::exists(match_time) &&
      LoadMatches(match_file, out.matches.rows, k, &out.matches.labels, &out.matches.distances)) {
    try {
      search_seconds = nlohmann::ordered_json::parse(ReadFile(match_time)).at("search_seconds").get<double>();
      search_reused = true;
    } catch (const std::exception&) {
    }
  }
  if (!search_reused) {
    SearchResult sr = index->Search(out.q.data.data(), out.q.segments(), k);
    out.matches.labels = std::move(sr.labels);
    out.matches.distances = std::move(sr.distances);
    search_seconds = Seconds(t0);
    if (!match_file.empty()) {
      SaveMatches(match_file, out.matches.rows, k, out.matches.labels, out.matches.distances);
      WriteFileAtomic(match_time, nlohmann::ordered_json{{"search_seconds", search_seconds}}.dump() + "\n");
    }
  }
  // The search time of the run that computed the matches (also when they were reused from the artefacts).
  times["search"] = search_seconds;
  if (search_reused) times["search_reused"] = true;
  if (!opt.keep_descriptors) out.q.data = std::vector<float>();

  // ---- ranking (step 9) and Recall@K (step 10) ----
  t0 = Clock::now();
  RankingOptions ro = cfg.ranking;
  ro.top_k = EffectiveTopK(cfg);
  // Protocols with junk (ROxford/RParis) and mAP need the whole ranking of the retrieved images.
  const bool revisitop = ds.evaluation == "revisitop" && !ds.gt.labels.empty();
  if (ds.gt.has_junk() || revisitop) ro.top_k = static_cast<int>(std::max<size_t>(ro.top_k, ds.db_images.size()));
  out.ranking = RankImages(out.matches, out.q.offsets, out.db.ImageOfSegment(), ro);
  times["rank"] = Seconds(t0);
  RecallOptions rec;
  rec.ks = cfg.eval.recall_at;
  rec.queries_without_positives =
      cfg.eval.queries_without_positives == "auto" ? ds.queries_without_positives : cfg.eval.queries_without_positives;
  // R@K with junk removed from the ranking (docs/adding-a-dataset.md): junk images are neither hits nor misses.
  std::vector<std::vector<int64_t>> ranked = out.ranking.images;
  if (ds.gt.has_junk())
    for (size_t q = 0; q < ranked.size(); ++q) {
      const auto& junk = ds.gt.junk[q];
      std::erase_if(ranked[q], [&](int64_t i) { return std::find(junk.begin(), junk.end(), i) != junk.end(); });
    }
  out.recall = ComputeRecall(ranked, ds.gt.positives, rec);
  if (out.recall.denominator == 0)
    LogWarn("dataset '{}': no query counts for Recall@K (all {} queries lack positives and the convention is '{}'); "
            "the recall values are 0 by definition", ds.name, out.recall.num_queries, rec.queries_without_positives);
  nlohmann::ordered_json revisitop_json = nullptr;
  if (revisitop) {
    // revisitop's compute_map ranks every database image: images that no query segment retrieved follow the
    // retrieved ones in ascending index order (tied at score 0).
    std::vector<std::vector<int64_t>> full = out.ranking.images;
    std::vector<char> seen(ds.db_images.size());
    for (auto& r : full) {
      std::fill(seen.begin(), seen.end(), 0);
      for (int64_t i : r) seen[i] = 1;
      for (size_t i = 0; i < seen.size(); ++i)
        if (!seen[i]) r.push_back(static_cast<int64_t>(i));
    }
    revisitop_json = nlohmann::ordered_json::object();
    revisitop_json["unretrieved"] = "appended in ascending database index";
    for (const auto protocol : {revisitop::Protocol::kEasy, revisitop::Protocol::kMedium, revisitop::Protocol::kHard}) {
      const revisitop::ProtocolResult pr = revisitop::Evaluate(full, ds.gt.labels, protocol, {1, 5, 10}, cfg.eval.recall_at);
      nlohmann::ordered_json pj;
      pj["map"] = pr.map.map;
      for (size_t i = 0; i < pr.map.kappas.size(); ++i) pj["mp@" + std::to_string(pr.map.kappas[i])] = pr.map.mp[i];
      for (size_t i = 0; i < pr.ks.size(); ++i) pj["recall@" + std::to_string(pr.ks[i])] = pr.recall[i];
      pj["queries_evaluated"] = pr.map.num_evaluated;
      revisitop_json[revisitop::ProtocolName(protocol)] = pj;
    }
  }
  times["total"] = Seconds(t_total);

  // ---- result ----
  nlohmann::ordered_json& j = out.result;
  j["vprbench_version"] = "0.1.0";
  j["config"] = cfg.CanonicalString();
  j["run_id"] = HexKey(identity + "#" + GroundTruthKey(ds) + "#" + cfg.CanonicalString());
  j["config_id"] = HexKey(cfg.CanonicalString());
  j["dataset"] = {{"name", ds.name},
                  {"descriptor", ds.descriptor.string()},
                  {"adapter", ds.adapter},
                  {"root", ds.root.string()},
                  {"db_images", ds.db_images.size()},
                  {"query_images", ds.q_images.size()},
                  {"image_size", {ds.image_width, ds.image_height}},
                  {"sam_size", {ds.sam_width, ds.sam_height}},
                  {"caches",
                   {{"db_masks", files.db_masks.string()},
                    {"q_masks", files.q_masks.string()},
                    {"db_features", files.db_features.string()},
                    {"q_features", files.q_features.string()}}},
                  {"ground_truth",
                   {{"rule", ds.gt.rule},
                    {"radius", ds.gt.radius},
                    {"radius_unit", ds.gt.radius_unit},
                    {"source", ds.gt.source},
                    {"queries_with_positives", ds.gt.num_with_positives()}}}};
  j["options"] = cfg.ToJson();
  j["seeds"] = {{"pca", cfg.pca.seed}};
  j["vocabulary"] = {{"path", vocab_path.string()}, {"clusters", vocab.num_clusters}, {"dim", vocab.dim}};
  j["pca"] = pca_info;
  nlohmann::ordered_json recall = nlohmann::ordered_json::object();
  for (size_t i = 0; i < out.recall.ks.size(); ++i) recall[std::to_string(out.recall.ks[i])] = out.recall.recall[i];
  j["recall"] = recall;
  if (!revisitop_json.is_null()) {
    j["revisitop"] = revisitop_json;
    j["map"] = {{"easy", revisitop_json["easy"]["map"]}, {"medium", revisitop_json["medium"]["map"]},
                {"hard", revisitop_json["hard"]["map"]}};
  }
  j["recall_denominator"] = out.recall.denominator;
  j["queries_without_positives"] = rec.queries_without_positives;
  j["num_queries"] = out.recall.num_queries;
  j["segments"] = {{"database", out.db.segments()}, {"query", out.q.segments()}};
  j["descriptor_dim"] = out.db.dim;
  j["index"] = {{"spec", index->name()}, {"search_k", k}, {"storage_bytes", index->StorageBytes()}};
  j["storage_bytes"] = index->StorageBytes();
  j["ranking"] = {{"sims_min", out.ranking.sims_min}, {"sims_max", out.ranking.sims_max}, {"top_k", ro.top_k}};
  j["time_s"] = times;
  j["retrieval_ms_per_query"] = ds.q_images.empty() ? 0.0 : 1000.0 * search_seconds / ds.q_images.size();
  j["threads"] = threads;
  j["warnings"] = TakeWarnings();
  j["predictions"] = out.ranking.images;
  j["first_hit"] = out.recall.first_hit;
  {
    const std::time_t now = std::time(nullptr);
    char buf[32];
    std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
    j["created_utc"] = buf;
  }
  if (!opt.output.empty()) WriteFileAtomic(opt.output, j.dump(1) + "\n");
  return out;
}

std::string FormatRecallLine(const nlohmann::ordered_json& r) {
  std::vector<std::string> parts;
  for (const auto& [k, v] : r.at("recall").items()) parts.push_back(fmt::format("R@{} {:.2f}", k, 100.0 * v.get<double>()));
  return Join(parts, "  ");
}

}  // namespace vpr
