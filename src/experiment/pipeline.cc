// RunPipeline as a sequence of named stages (preflight, vocabulary, PCA, describe, search, rank, evaluate,
// result), each a function of the run's state that reads like the paper's pipeline (SPEC section 2).
#include "experiment/pipeline.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <ctime>
#include <set>

#include "aggregate/pca.h"
#include "aggregate/vocab_build.h"
#include "aggregate/vocabulary.h"
#include "describe/describer.h"
#include "describe/pca_sample.h"
#include "eval/revisitop.h"
#include "experiment/iou_tables.h"
#include "experiment/seal.h"
#include "io/caches.h"
#include "io/global_descriptors.h"
#include "io/image_size.h"
#include "io/sklearn_pca.h"
#include "search/index.h"
#include "search/ivf_index.h"
#include "segments/grid.h"
#include "segments/local.h"
#include "segments/query_crop.h"
#include "segments/region_source.h"
#include "util/blas.h"
#include "util/error.h"
#include "util/fs.h"
#include "util/log.h"
#include "util/prefetch.h"
#include "util/progress.h"
#include "util/strings.h"
#include "util/thread_pool.h"

#ifndef VPRBENCH_VERSION
#error "VPRBENCH_VERSION comes from the CMake project version"
#endif

namespace vpr {
namespace {

using Clock = std::chrono::steady_clock;
using Json = nlohmann::ordered_json;
double Seconds(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Bump when the artefact format or the descriptor arithmetic changes: old artefacts are then not reused.
// v2: the canonical string (and so the artefact keys) is generated from the field table.
// v3: the database is stored unfiltered with its IoU tables (db-extra parts); psi left the descriptor key.
// v4: every artefact is sealed (kind, identity, checksum: experiment/seal.h), results too.
// v5: the factorised projection sums atoms first (rounding-level changes), and pca.solver = auto fits by
//     block-Krylov at scale where v4 fitted by the randomized solver (issue 8).
constexpr const char* kArtefactVersion = "artefacts-v5";

// ---------------- identities (what artefacts and results depend on) ----------------

std::string FileStamp(const fs::path& p) {
  if (p.empty()) return "-";
  std::error_code ec;
  const auto size = fs::file_size(p, ec);
  const auto t = fs::last_write_time(p, ec).time_since_epoch().count();
  // weakly_canonical: "root/./out/x.h5" and "root/out/x.h5" are the same file.
  return fmt::format("{}:{}:{}", fs::weakly_canonical(fs::absolute(p), ec).string(), size, t);
}

// The files a configuration reads besides the caches: the vocabulary, the PCA model, precomputed descriptors.
struct InputFiles {
  fs::path vocabulary, pca_model, descriptors;
  std::vector<VocabularySource> vocab_sources;  // vocabulary: build-map / build-domain
  std::string VocabSourcesKey() const {
    std::string k;
    for (const auto& v : vocab_sources)
      k += fmt::format("{}:{}:{}:{};", FileStamp(v.features), HexKey(Join(v.images, "\n")), v.image_step, v.map_rule);
    return k;
  }
};

// revisitop query boxes (regions.query_crop cuts the query masks to them).
std::string QueryBoxesKey(const Dataset& ds) {
  if (ds.gt.query_boxes.empty()) return "";
  std::string k;
  for (const auto& b : ds.gt.query_boxes) k += fmt::format("{},{},{},{};", b[0], b[1], b[2], b[3]);
  return "|boxes:" + HexKey(k);
}

// What the artefacts depend on besides the configuration: the image lists, the cache files and InputFiles.
std::string DatasetIdentity(const Dataset& ds, const CacheFiles& files, const InputFiles& in) {
  return fmt::format("{}|{}|{}|{}|{}x{}|{}x{}|{}|{}|{}|{}|{}|{}{}", kArtefactVersion, ds.name,
                     HexKey(Join(ds.db_images, "\n")), HexKey(Join(ds.q_images, "\n")), ds.image_width,
                     ds.image_height, ds.sam_width, ds.sam_height, FileStamp(files.db_masks), FileStamp(files.q_masks),
                     FileStamp(files.db_features), FileStamp(files.q_features), FileStamp(in.vocabulary),
                     FileStamp(in.pca_model), in.descriptors.empty() ? std::string() : fmt::format("|{}", FileStamp(in.descriptors)))
         + (in.vocab_sources.empty() ? std::string() : "|vocab-sources:" + in.VocabSourcesKey())
         // revisitop query boxes (regions.query_crop cuts the query masks to them)
         + QueryBoxesKey(ds);
}

std::string GroundTruthKey(const Dataset& ds) {
  std::string s = fmt::format("{}|{}|{}|{}|", ds.gt.rule, ds.gt.radius, ds.queries_without_positives, ds.evaluation);
  for (size_t q = 0; q < ds.gt.positives.size(); ++q) {
    s += fmt::format("{};", fmt::join(ds.gt.positives[q], ","));
    if (q < ds.gt.junk.size() && !ds.gt.junk[q].empty()) s += fmt::format("j{};", fmt::join(ds.gt.junk[q], ","));
  }
  for (const auto& o : ds.objects) s += fmt::format("o{}:{};", o.id, HexKey(std::string(o.mask.begin(), o.mask.end())));
  return HexKey(s);
}

// The one definition of a result's run_id.
std::string RunIdOf(const std::string& dataset_identity, const Dataset& ds, const PipelineConfig& cfg) {
  return HexKey(dataset_identity + "#" + GroundTruthKey(ds) + "#" + cfg.CanonicalString());
}

InputFiles ResolveInputs(const Dataset& ds, const PipelineConfig& cfg, const DatasetContext& ctx) {
  InputFiles in;
  if (cfg.aggregation.UsesVocabulary() && cfg.regions.source != RegionSourceKind::kPrecomputed && cfg.BuildsVocabulary()) {
    // SPEC 1.3: a map vocabulary from this dataset's database features with the code's sampling rule; a domain
    // vocabulary from the database features of the listed datasets (NAME@N: every N-th image).
    if (cfg.vocabulary == "build-map") {
      VocabularySource src;
      src.features = ds.Caches(cfg.backbone).db_features;
      src.images = ds.db_images;
      src.map_rule = true;
      in.vocab_sources.push_back(std::move(src));
    } else {
      for (const std::string& entry : cfg.vocabulary_options.domain) {
        const size_t at = entry.find('@');
        const std::string name = entry.substr(0, at);
        const Dataset other = name == ds.name ? ds : LoadDataset(YAML::Node(name), ctx);
        VocabularySource src;
        src.features = other.Caches(cfg.backbone).db_features;
        src.images = other.db_images;
        if (at != std::string::npos)
          src.image_step = static_cast<int>(ParseInt(entry.substr(at + 1), "vocabulary_options.domain step"));
        in.vocab_sources.push_back(std::move(src));
      }
    }
  } else if (cfg.aggregation.UsesVocabulary() && cfg.regions.source != RegionSourceKind::kPrecomputed) {
    const std::string& v = cfg.vocabulary;
    if (v != "domain" && v != "map" && fs::path(v).is_relative() &&
        (v.find('/') != std::string::npos || EndsWith(v, ".pt")))
      in.vocabulary = ResolveDatasetPath(v, ds);
    else
      in.vocabulary = ResolveVocabulary(ds, v, cfg.backbone, ctx);
  }
  if (cfg.pca.enabled && !cfg.pca.model.empty()) in.pca_model = ResolveDatasetPath(cfg.pca.model, ds);
  if (cfg.regions.source == RegionSourceKind::kPrecomputed) in.descriptors = ResolveDatasetPath(cfg.regions.descriptors, ds);
  return in;
}

// ---------------- the run's state, filled stage by stage ----------------

// regions.query_crop: query i's gnd box and the size of its original image (segments/query_crop.h).
struct QueryCrop {
  std::array<double, 4> box{};
  ImageSize original;
};

struct SplitInput {
  std::string split;  // "database" / "query"
  const std::vector<std::string>* names = nullptr;
  const MaskCache* masks = nullptr;       // null when the split's region source reads no masks
  const FeatureCache* features = nullptr;
  const std::vector<OoiObject>* objects = nullptr;  // object queries: objects[i] belongs to image i
  int feature_dim = 0;                               // D, checked on every image read
  const std::vector<QueryCrop>* crops = nullptr;     // regions.query_crop: crops[i] belongs to image i
};

struct Run {
  Run(const Dataset& d, const PipelineConfig& c, const RunOptions& o) : ds(d), cfg(c), opt(o) {}
  const Dataset& ds;
  const PipelineConfig& cfg;
  const RunOptions& opt;
  int threads = 1;
  Json times = Json::object();
  CacheFiles files;
  InputFiles inputs;
  std::optional<MaskCache> db_masks, q_masks;
  std::optional<FeatureCache> db_features, q_features;
  std::optional<GridMapping> grid;
  int feature_dim = 0;
  std::optional<int> local_count;  // regions.count = auto resolved
  std::vector<QueryCrop> q_crops;  // regions.query_crop
  int64_t db_segments_before_filter = 0;
  std::vector<IouTable> db_iou;  // one per database image (DescribeOptions::iou_tables)
  std::string precomputed_method;
  std::optional<Vocabulary> vocab;
  fs::path built_vocabulary;
  Json vocab_info = nullptr;
  std::string identity;
  fs::path key_dir, pca_dir;
  std::optional<PcaModel> pca;
  Json pca_info = nullptr;
  SplitInput db_in, q_in;
  RunOutput out;
  std::unique_ptr<Index> index;
  std::optional<IvfGemmIndex::Probe> index_probe;  // ivf-gemm:NLIST:recall=R: the NPROBE its tuning chose
  double search_seconds = 0;
  int rank_top_k = 0;
  RecallOptions recall_options;
  Json revisitop = nullptr;
};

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

// ---------------- stage 1: preflight ----------------

// regions.query_crop: every query's gnd box (revisitop) and its original size, read from the image under q_dir.
std::vector<QueryCrop> QueryCrops(const Dataset& ds) {
  if (ds.gt.query_boxes.size() != ds.q_images.size())
    ThrowConfig("regions.query_crop: dataset '{}' has {} query boxes for {} queries (the revisitop gnd's bbx; "
                "adapter '{}')", ds.name, ds.gt.query_boxes.size(), ds.q_images.size(), ds.adapter);
  if (ds.q_dir.empty())
    ThrowInput("regions.query_crop: dataset '{}' ({}) names no q_dir, where the query images give their original size",
               ds.name, ds.descriptor.string());
  std::vector<QueryCrop> crops(ds.q_images.size());
  for (size_t i = 0; i < crops.size(); ++i) {
    crops[i].box = ds.gt.query_boxes[i];
    try {
      crops[i].original = ReadImageSize(ds.q_dir / ds.q_images[i]);
    } catch (const InputError& e) {
      ThrowInput("regions.query_crop: dataset '{}', query {}: {}", ds.name, i, e.what());
    }
  }
  return crops;
}

// Opens the caches, checks image lists, ground truth and grid sizes on the first image of each split: wrong
// inputs fail now, not after an hour of descriptors. The masks caches are opened only for the sources that
// read them (the global baseline's need not exist).
void Preflight(Run& r, const DatasetContext& ctx) {
  const auto t0 = Clock::now();
  const Dataset& ds = r.ds;
  r.files = ds.Caches(r.cfg.backbone);
  r.inputs = ResolveInputs(ds, r.cfg, ctx);
  const bool object = r.cfg.regions.source == RegionSourceKind::kObject;
  if (object && ds.objects.size() != ds.q_images.size())
    ThrowConfig("regions.source: object needs a dataset of object queries (adapter 'ooi'); dataset '{}' has {} objects "
                "for {} queries",
                ds.name, ds.objects.size(), ds.q_images.size());
  if (r.cfg.regions.source == RegionSourceKind::kPrecomputed) {
    // Baselines from precomputed global descriptors (SPEC 1.5) read neither masks nor features.
    if (ds.gt.num_queries() != ds.q_images.size())
      ThrowInput("dataset '{}': the ground truth has {} queries but there are {} query images", ds.name,
                 ds.gt.num_queries(), ds.q_images.size());
    r.times["open"] = Seconds(t0);
    return;
  }
  if (r.cfg.DescribeFor(false).regions.ReadsMasks()) r.db_masks.emplace(r.files.db_masks);
  if (r.cfg.DescribeFor(true).regions.ReadsMasks()) r.q_masks.emplace(r.files.q_masks);
  r.db_features.emplace(r.files.db_features, r.files.features_dataset);
  r.q_features.emplace(r.files.q_features, r.files.features_dataset);
  CheckNames("database", ds.db_images, r.db_masks ? &*r.db_masks : nullptr, *r.db_features, ds.name);
  CheckNames("query", ds.q_images, r.q_masks ? &*r.q_masks : nullptr, *r.q_features, ds.name);
  if (ds.gt.num_queries() != ds.q_images.size())
    ThrowInput("dataset '{}': the ground truth has {} queries but there are {} query images", ds.name,
               ds.gt.num_queries(), ds.q_images.size());
  r.grid.emplace(ds.image_width, ds.image_height, ds.sam_width, ds.sam_height);
  for (const FeatureCache* f : {&*r.db_features, &*r.q_features}) {
    const std::string& first = f == &*r.db_features ? ds.db_images.front() : ds.q_images.front();
    const auto [D, h, w] = f->Shape(first);
    if (h != r.grid->grid_h() || w != r.grid->grid_w())
      ThrowInput("dataset '{}': the feature grid of image '{}' in '{}' is {}x{} (h x w), but image_size {}x{} gives {}x{}",
                 ds.name, first, f->path().string(), h, w, ds.image_width, ds.image_height, r.grid->grid_h(),
                 r.grid->grid_w());
    if (r.feature_dim != 0 && D != r.feature_dim)
      ThrowInput("dataset '{}': database features have D={} but query features in '{}' have D={}", ds.name,
                 r.feature_dim, f->path().string(), D);
    r.feature_dim = static_cast<int>(D);
  }
  if (r.cfg.regions.source == RegionSourceKind::kLocal && !r.cfg.regions.count) {
    // regions.count = auto: the dataset's mean SAM segments per image (supplementary table 9), both splits.
    std::vector<int64_t> counts;
    const MaskCache dbm(r.files.db_masks), qm(r.files.q_masks);
    for (const auto& n : ds.db_images) counts.push_back(static_cast<int64_t>(dbm.CountMasks(n)));
    for (const auto& n : ds.q_images) counts.push_back(static_cast<int64_t>(qm.CountMasks(n)));
    r.local_count = AverageSegmentsPerImage(counts);
  }
  r.db_in = {"database", &ds.db_images, r.db_masks ? &*r.db_masks : nullptr, &*r.db_features, nullptr, r.feature_dim};
  r.q_in = {"query", &ds.q_images, r.q_masks ? &*r.q_masks : nullptr, &*r.q_features, object ? &ds.objects : nullptr,
            r.feature_dim};
  if (r.cfg.regions.query_crop) {
    r.q_crops = QueryCrops(ds);
    r.q_in.crops = &r.q_crops;
  }
  r.times["open"] = Seconds(t0);
}

// ---------------- stage 2: vocabulary (SPEC 1.3) ----------------

// vocabulary: build-map / build-domain: cosine k-means (aggregate/vocab_build.h), written as c_centers.pt
// under the work folder (keyed by the options and the sources) and read back from there by later runs.
void BuildVocabularyStage(Run& r) {
  const VocabularyBuildConfig& vo = r.cfg.vocabulary_options;
  VocabularyBuildOptions o;
  o.clusters = vo.clusters;
  o.iterations = vo.iterations;
  o.max_samples = vo.max_samples;
  o.seed = vo.seed;
  o.threads = r.threads;
  const std::string key = HexKey(fmt::format("{}|{}|{}|{}|{}|{}|{}", kArtefactVersion, r.cfg.vocabulary, vo.clusters,
                                             vo.iterations, vo.max_samples, vo.seed, r.inputs.VocabSourcesKey()));
  const fs::path file = r.opt.work_dir.empty() ? fs::path() : r.opt.work_dir / r.ds.name / ("vocab-" + key) / "c_centers.pt";
  const auto t0 = Clock::now();
  if (!file.empty() && !r.opt.fresh && UsableSealedFile(file, "vocabulary", ArtefactIdentity(file))) {
    r.vocab = Vocabulary::Load(file);
    LogInfo("reusing the vocabulary built earlier ({})", file.string());
  } else {
    KMeansResult fit;
    r.vocab = BuildVocabulary(r.inputs.vocab_sources, o, &fit);
    if (!file.empty()) {
      EnsureDir(file.parent_path());
      SaveVocabulary(*r.vocab, file);
      SealFile(file, "vocabulary", ArtefactIdentity(file));
      r.vocab = Vocabulary::Load(file);  // what later runs will read
    }
    r.vocab_info = {{"built", r.cfg.vocabulary}, {"iterations", fit.iterations}};
  }
  r.built_vocabulary = file;
  r.times["vocabulary_build"] = Seconds(t0);
}

void LoadVocabularyStage(Run& r) {
  if (!r.inputs.vocab_sources.empty()) {
    BuildVocabularyStage(r);
  } else if (!r.inputs.vocabulary.empty()) {
    r.vocab = Vocabulary::Load(r.inputs.vocabulary);
  } else {
    return;  // pooling aggregations and precomputed descriptors need none
  }
  if (r.vocab->dim != r.feature_dim)
    ThrowInput("dataset '{}': features in '{}' have D={} (image '{}'), but the vocabulary '{}' has D={}", r.ds.name,
               r.db_features->path().string(), r.feature_dim, r.ds.db_images.front(),
               r.vocab->source.string(), r.vocab->dim);
}

// The artefact folders: descriptors keyed by the dataset identity and the descriptor key, the fitted PCA by
// the PCA key.
void ArtefactDirsStage(Run& r) {
  r.identity = DatasetIdentity(r.ds, r.files, r.inputs);
  if (r.opt.work_dir.empty()) return;
  r.key_dir = r.opt.work_dir / r.ds.name / HexKey(r.identity + "#" + r.cfg.DescriptorKey());
  if (r.opt.fresh) fs::remove_all(r.key_dir);
  EnsureDir(r.key_dir);
  const std::string key_text = r.identity + "\n" + r.cfg.DescriptorKey() + "\n";
  std::error_code ec;
  if (!fs::exists(r.key_dir / "key.txt", ec) || ReadFile(r.key_dir / "key.txt") != key_text)  // for people, not read
    WriteFileAtomic(r.key_dir / "key.txt", key_text);
  r.pca_dir = r.opt.work_dir / r.ds.name / ("pca-" + HexKey(r.identity + "#" + r.cfg.PcaKey()));
  if (r.opt.fresh) fs::remove_all(r.pca_dir);
}

// ---------------- describing images (steps 1-7) ----------------

DescribeOptions DescribeOptionsOf(const Run& r, bool query) {
  DescribeOptions d = r.cfg.DescribeFor(query);
  d.local_count = r.local_count;
  return d;
}

// What describing image i of a split reads: its masks (step 1, cropped for regions.query_crop) and its
// feature grid, which is not read when the masks leave the image without segments.
struct ImageInput {
  ImageMasks masks;
  std::optional<FeatureGrid> features;
  size_t bytes() const { return masks.bits.size() + (features ? features->data.size() * sizeof(float) : 0); }
};

// Errors of image i get the dataset, split and image index prepended.
template <typename F>
auto ForImage(const SplitInput& in, size_t i, const Dataset& ds, F&& f) {
  try {
    return f();
  } catch (const InputError& e) {
    ThrowInput("dataset '{}', {} image {} ('{}'): {}", ds.name, in.split, i, (*in.names)[i], e.what());
  }
}

ImageInput ReadImage(const SplitInput& in, size_t i, const Dataset& ds, const ImageDescriber& d) {
  return ForImage(in, i, ds, [&] {
    ImageInput input;
    const std::string& name = (*in.names)[i];
    input.masks.image = name;
    if (in.masks) input.masks = in.masks->Read(name, false, ds.sam_height, ds.sam_width);
    if (in.crops) input.masks = CropMasksToBox(input.masks, (*in.crops)[i].box, (*in.crops)[i].original);
    // SAM found nothing: the image has no segments and its features are not needed.
    if (!(in.masks && input.masks.count() == 0 && !in.objects))
      input.features = in.features->Read(name, d.grid().grid_h(), d.grid().grid_w(), in.feature_dim);
    return input;
  });
}

// Computes image i's raw descriptors (steps 1-6) from what ReadImage read: all of them, or the rows `choose`
// picks (ImageDescriber::DescribeRawRows).
ImageDescription DescribeRead(const SplitInput& in, size_t i, const Dataset& ds, const ImageDescriber& d,
                              const ImageInput& input, const RowChooser* choose = nullptr) {
  return ForImage(in, i, ds, [&] {
    RegionInput ri = MasksInput(input.masks, static_cast<int64_t>(i));
    ri.image = (*in.names)[i];
    ri.split = in.split;
    if (in.objects) {
      ri.object_mask = &(*in.objects)[i].mask;
      ri.object_id = (*in.objects)[i].id;
    }
    if (!input.features) {  // a query with no segments counts as a miss
      ImageDescription empty;
      empty.dim = d.out_dim();
      return empty;
    }
    return choose ? d.DescribeRawRows(ri, *input.features, *choose) : d.DescribeRaw(ri, *input.features, false);
  });
}

// Reading runs on its own thread, at most kPrefetchImages images (and beyond the first, kPrefetchBytes) ahead of
// the describing threads: reading overlaps describing with bounded memory, and the images and their order are
// those of a serial loop.
constexpr size_t kPrefetchImages = 4, kPrefetchBytes = size_t{256} << 20;

// Images first + [0, n) of a split, read ahead.
class ImagePrefetch {
 public:
  ImagePrefetch(const SplitInput& in, const Dataset& ds, const ImageDescriber& d, size_t first, size_t n)
      : first_(first),
        queue_(
            n, kPrefetchImages, kPrefetchBytes,
            [&in, &ds, &d, first](size_t k) { return ReadImage(in, first + k, ds, d); },
            [](const ImageInput& x) { return x.bytes(); }) {}
  ImageInput Take(size_t i) { return queue_.Take(i - first_); }
  void Drop(size_t i) { queue_.Drop(i - first_); }

 private:
  size_t first_;
  Prefetcher<ImageInput> queue_;
};

// Images are described in fixed groups of kGroup consecutive images: one task per group on the thread pool,
// one PCA product per group. The grouping never depends on the thread count.
constexpr size_t kGroup = 4;

// Computes images [begin, end) and appends them to `out` (and their IoU tables to `tables`, when the describer
// makes them), writing them as parts into `dir` (if not empty): each descriptor part is preceded by its IoU
// table part (experiment/iou_tables.h).
void DescribeImages(const SplitInput& in, const Dataset& ds, const ImageDescriber& d, const fs::path& dir,
                    const std::string& prefix, int threads, int64_t part_bytes, int64_t begin, int64_t end,
                    SplitDescriptors* out, std::vector<IouTable>* tables) {
  std::optional<DescriptorPartWriter> writer;
  if (!dir.empty()) writer.emplace(dir, prefix, out->dim, begin, part_bytes);
  const bool with_tables = d.options().iou_tables;
  // The tables of the writer's pending part (a part ends at a group boundary once it is Full()), so that they
  // are written just before it.
  std::vector<IouTable> pending_tables;
  int64_t pending_first = begin;
  auto flush = [&](bool only_if_full) {
    if (!writer || (only_if_full && !writer->Full())) return;
    if (with_tables && !pending_tables.empty()) SaveIouTablePart(dir, prefix, pending_first, pending_tables);
    writer->Flush();
    pending_first += static_cast<int64_t>(pending_tables.size());
    pending_tables.clear();
  };
  Progress progress(fmt::format("{} descriptors", in.split), static_cast<size_t>(end - begin));
  // Groups are aligned to absolute multiples of kGroup (a resumed run groups images as a fresh run does;
  // parts end only at group boundaries), so the PCA products and hence the descriptors are the same.
  std::vector<size_t> starts;
  for (size_t i = static_cast<size_t>(begin); i < static_cast<size_t>(end); i = (i / kGroup + 1) * kGroup)
    starts.push_back(i);
  starts.push_back(static_cast<size_t>(end));
  const size_t groups = starts.size() - 1;
  const size_t window = static_cast<size_t>(threads) + 1;
  std::vector<std::vector<ImageDescription>> slots(window);
  ImagePrefetch prefetch(in, ds, d, static_cast<size_t>(begin), static_cast<size_t>(end - begin));
  OrderedParallel(
      groups, threads, window,
      [&](size_t g, int) {
        auto& slot = slots[g % window];
        slot.clear();
        for (size_t i = starts[g]; i < starts[g + 1]; ++i) slot.push_back(DescribeRead(in, i, ds, d, prefetch.Take(i)));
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
          out->Append(r.descriptors.data(), r.num_segments);
          if (with_tables) {
            IouTable t = r.iou.value_or(IouTable{});
            VPR_CHECK(t.size() == r.num_segments, "image '{}': IoU table of {} regions for {} descriptors",
                      (*in.names)[i], t.size(), r.num_segments);
            if (tables) tables->push_back(t);
            if (writer) pending_tables.push_back(std::move(t));
          }
          if (writer) writer->Add(r.descriptors.data(), r.num_segments);
          progress.Tick();
        }
        flush(/*only_if_full=*/true);
        slot.clear();
      });
  flush(/*only_if_full=*/false);
  progress.Finish();
}

// Describes images [begin, end) of a split: complete parts found in `dir` are loaded, and only the gaps between
// them are computed and written as parts (pieces of a sharded run write parts starting at their ranges, and a
// later run fills what a failed piece left out). With IoU tables (the database), a descriptor part counts only
// together with its table part; `tables` (if not null) receives the tables of the images in order.
SplitDescriptors DescribeSplit(const SplitInput& in, const Dataset& ds, const ImageDescriber& d, const fs::path& dir,
                               const std::string& prefix, int threads, int64_t part_bytes, ImageRange range = {},
                               std::vector<IouTable>* tables = nullptr) {
  const int64_t n = static_cast<int64_t>(in.names->size());
  const int64_t end = range.end < 0 ? n : std::min(range.end, n);
  const bool with_tables = d.options().iou_tables;
  std::vector<IouTable> own_tables;
  if (with_tables && !tables) tables = &own_tables;
  SplitDescriptors out;
  out.dim = d.out_dim();
  int64_t next = range.begin, reused = 0;
  while (next < end) {
    int64_t loaded = next;
    if (!dir.empty()) {
      const int64_t covered = with_tables ? LoadIouTablesFrom(dir, prefix, next, end, n, tables) : end;
      loaded = LoadDescriptorPartsFrom(dir, prefix, out.dim, next, covered, n, &out);
      // Descriptors without their tables (or the reverse) are recomputed from the first image lacking either.
      loaded = std::min(loaded, covered);
      TruncateImages(&out, loaded - range.begin);
      if (with_tables) tables->resize(static_cast<size_t>(loaded - range.begin));
    }
    reused += loaded - next;
    next = loaded;
    if (next >= end) break;
    const int64_t gap_end = dir.empty() ? end : NextPartStart(dir, prefix, next, end);
    DescribeImages(in, ds, d, dir, prefix, threads, part_bytes, next, gap_end, &out, with_tables ? tables : nullptr);
    next = gap_end;
  }
  if (reused > 0)
    LogInfo("{}: reusing descriptors of {} of {} images from '{}'", in.split, reused, end - range.begin, dir.string());
  return out;
}

// Database segments before the IoU filter: masks per image (read from the cache's index, not the masks), or
// the source's fixed count.
int64_t DatabaseSegments(const Run& r, const ImageDescriber& d) {
  const std::optional<int> fixed = d.FixedCount();
  if (fixed || !r.db_in.masks) return static_cast<int64_t>(fixed.value_or(1)) * static_cast<int64_t>(r.ds.db_images.size());
  int64_t total = 0;
  Progress progress("counting database segments", r.ds.db_images.size());
  for (const auto& name : r.ds.db_images) {
    total += static_cast<int64_t>(r.db_in.masks->CountMasks(name));
    progress.Tick();
  }
  return total;
}

// SPEC 1.4: database descriptors (float32) for the PCA fit: per image a random subset of
// int(S * min(1, max_samples / total)) segments, stopping after the image that reaches max_samples.
// Subsets come from a per-image seeded shuffle (PcaSampleRows); with ratio 1 all segments are taken in their
// natural order. With ratio < 1 only the sampled SuperSegments are aggregated (about 6% at Pitts30K).
std::vector<float> SamplePcaTraining(const Run& r, int64_t* n_samples, double* ratio_out) {
  const SplitInput& in = r.db_in;
  const PipelineConfig& cfg = r.cfg;
  const int64_t n = static_cast<int64_t>(in.names->size());
  DescribeOptions unfiltered = DescribeOptionsOf(r, false);
  unfiltered.iou_tables = false;  // the fit sees the database before the IoU filter (PipelineConfig::PcaKey)
  const ImageDescriber raw(unfiltered, *r.grid, r.vocab ? &*r.vocab : nullptr, nullptr, r.feature_dim);
  const int dim = raw.out_dim();
  const int64_t total = DatabaseSegments(r, raw);
  if (total == 0) ThrowInput("dataset '{}': the database has no segments to fit a PCA on", r.ds.name);
  const double ratio = std::min(1.0, static_cast<double>(cfg.pca.max_samples) / static_cast<double>(total));
  *ratio_out = ratio;
  std::vector<float> X;
  int64_t accumulated = 0;
  std::atomic<bool> stop{false};
  const size_t window = static_cast<size_t>(2 * r.threads);
  std::vector<std::vector<float>> slots(window);
  // Exact bound: with ratio < 1 the per-image int(S * ratio) sum to at most max_samples.
  X.reserve(static_cast<size_t>(std::min(total, cfg.pca.max_samples)) * dim);
  Progress progress("PCA training descriptors", static_cast<size_t>(n));
  ImagePrefetch prefetch(in, r.ds, raw, 0, static_cast<size_t>(n));
  OrderedParallel(
      static_cast<size_t>(n), r.threads, window,
      [&](size_t i, int) {
        slots[i % window].clear();
        if (stop) {
          prefetch.Drop(i);
          return;
        }
        const RowChooser sample = [&](int S) { return PcaSampleRows(S, ratio, cfg.pca.fit.seed, i); };
        const ImageDescription d = DescribeRead(in, i, r.ds, raw, prefetch.Take(i), ratio < 1.0 ? &sample : nullptr);
        // float32, as the reference fits on gd.to(torch.float32)
        slots[i % window].assign(d.raw.begin(), d.raw.end());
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

// ---------------- stage 3: PCA (SPEC 1.4 / step 7) ----------------

// A fitted PCA is reused when its files are there and their seals check out (pca.json is written first, the
// seal of pca.pkl last).
bool ReuseFittedPca(Run& r) {
  if (r.pca_dir.empty()) return false;
  const fs::path info = r.pca_dir / "pca.json", model = r.pca_dir / "pca.pkl";
  const std::optional<std::string> info_text = ReadSealedArtefact(info, "pca-info", ArtefactIdentity(info));
  if (!info_text || !UsableSealedFile(model, "pca-fit", ArtefactIdentity(model))) return false;
  try {
    r.pca_info = Json::parse(*info_text);
    r.pca = PcaModel::FromSklearn(LoadSklearnPca(r.pca_dir / "pca.pkl"));
    r.pca_info["reused"] = true;
    r.pca_info["path"] = (r.pca_dir / "pca.pkl").string();
    LogInfo("reusing the PCA fitted earlier ({})", (r.pca_dir / "pca.pkl").string());
    return true;
  } catch (const std::exception& e) {
    ReportUnusableArtefact(r.pca_dir / "pca.pkl", fmt::format("unreadable ({})", e.what()));
    r.pca.reset();
    return false;
  }
}

void FitPcaStage(Run& r) {
  const auto t0 = Clock::now();
  int64_t n_samples = 0;
  double ratio = 1.0;
  std::vector<float> X = SamplePcaTraining(r, &n_samples, &ratio);
  const double t_sample = Seconds(t0);
  const auto t1 = Clock::now();
  PcaFitOptions fo = r.cfg.pca.fit;
  fo.threads = r.threads;
  PcaFitReport report;
  {
    const ScopedBlasThreads blas_all(r.threads);  // one big fit: the solver blocks its products itself
    const int64_t dim = static_cast<int64_t>(X.size() / std::max<int64_t>(n_samples, 1));
    r.pca = FitPca(X.data(), n_samples, dim, fo, &report);
  }
  X = std::vector<float>();
  const double t_fit = Seconds(t1);
  r.pca_info = {{"source", "fit"},          {"samples", n_samples},       {"sampling_ratio", ratio},
                {"seed", r.cfg.pca.fit.seed}, {"solver", report.solver},  {"components", r.pca->n_components},
                {"sample_seconds", t_sample}, {"fit_seconds", t_fit}};
  if (!r.pca_dir.empty()) {
    const fs::path info = r.pca_dir / "pca.json", model = r.pca_dir / "pca.pkl";
    WriteSealedArtefact(info, "pca-info", ArtefactIdentity(info), r.pca_info.dump(2));
    SaveSklearnPca(model, r.pca->ToSklearn());
    SealFile(model, "pca-fit", ArtefactIdentity(model));
    r.pca_info["path"] = (r.pca_dir / "pca.pkl").string();
  }
  r.times["pca_sample"] = t_sample;
  r.times["pca_fit"] = t_fit;
}

void PcaStage(Run& r) {
  if (!r.cfg.pca.enabled) return;
  const auto t0 = Clock::now();
  const PcaConfig& p = r.cfg.pca;
  if (!r.inputs.pca_model.empty()) {
    r.pca = PcaModel::FromSklearn(LoadSklearnPca(r.inputs.pca_model));
    // The configuration string must describe the model that is applied.
    if (r.pca->n_components != p.fit.n_components || r.pca->whiten != p.fit.whiten)
      ThrowConfig("pca.model '{}' has {} components, whiten={}; set pca.components: {} and pca.whiten: {} to apply it",
                  r.inputs.pca_model.string(), r.pca->n_components, r.pca->whiten, r.pca->n_components, r.pca->whiten);
    r.pca_info = {{"source", "file"}, {"path", r.inputs.pca_model.string()}, {"components", r.pca->n_components}};
    r.times["pca_load"] = Seconds(t0);
  } else if (ReuseFittedPca(r)) {
    r.times["pca_load"] = Seconds(t0);
  } else {
    FitPcaStage(r);
  }
}

// ---------------- stage 4: describe both splits ----------------

// regions.source: precomputed: one L2-normalised global descriptor per image from the vprbench-global/1 file,
// matched to the dataset's image order by name (io/global_descriptors.h).
void PrecomputedStage(Run& r) {
  const auto t0 = Clock::now();
  const GlobalDescriptorFile f = ReadGlobalDescriptorFile(r.inputs.descriptors);
  const GlobalDescriptors db = MatchToImageOrder(f.db, r.ds.db_images, r.inputs.descriptors, "db");
  GlobalDescriptors fq = f.q;
  if (!r.ds.objects.empty()) {
    // Object-of-interest datasets query a subset of the query images (one entry per object): the file's other
    // query rows are not errors here.
    const std::set<std::string> used(r.ds.q_images.begin(), r.ds.q_images.end());
    GlobalDescriptors sub;
    sub.dim = fq.dim;
    for (int64_t i = 0; i < fq.count(); ++i)
      if (used.count(fq.names[i])) {
        sub.names.push_back(fq.names[i]);
        sub.data.insert(sub.data.end(), fq.row(i), fq.row(i) + fq.dim);
      }
    fq = std::move(sub);
  }
  const GlobalDescriptors q = MatchToImageOrder(fq, r.ds.q_images, r.inputs.descriptors, "q");
  for (const auto& [g, out] : {std::pair{&db, &r.out.db}, std::pair{&q, &r.out.q}}) {
    std::vector<float> rows = g->data;
    NormalizeRowsF(rows.data(), g->count(), g->dim);
    out->dim = g->dim;
    for (int64_t i = 0; i < g->count(); ++i) out->Append(rows.data() + i * g->dim, 1);
  }
  r.db_segments_before_filter = r.out.db.segments();
  r.precomputed_method = f.method;
  r.times["db_descriptors"] = Seconds(t0);
}

void DescribeStage(Run& r) {
  if (r.cfg.regions.source == RegionSourceKind::kPrecomputed) return PrecomputedStage(r);
  const PcaModel* pca = r.pca ? &*r.pca : nullptr;
  const Vocabulary* vocab = r.vocab ? &*r.vocab : nullptr;
  const ImageDescriber db(DescribeOptionsOf(r, false), *r.grid, vocab, pca, r.feature_dim);
  const ImageDescriber q(DescribeOptionsOf(r, true), *r.grid, vocab, pca, r.feature_dim);
  if (r.opt.until == RunOptions::Until::kDescriptors) {  // a piece of a sharded run: its ranges' parts only
    DescribeSplit(r.db_in, r.ds, db, r.key_dir, "db", r.threads, r.opt.part_bytes, r.opt.db_range);
    DescribeSplit(r.q_in, r.ds, q, r.key_dir, "q", r.threads, r.opt.part_bytes, r.opt.q_range);
    return;
  }
  auto t0 = Clock::now();
  r.out.db = DescribeSplit(r.db_in, r.ds, db, r.key_dir, "db", r.threads, r.opt.part_bytes, {}, &r.db_iou);
  r.db_segments_before_filter = r.out.db.segments();
  r.times["db_descriptors"] = Seconds(t0);
  t0 = Clock::now();
  r.out.q = DescribeSplit(r.q_in, r.ds, q, r.key_dir, "q", r.threads, r.opt.part_bytes);
  r.times["query_descriptors"] = Seconds(t0);
  if (r.out.db.segments() == 0) ThrowInput("dataset '{}': no database image has any segment", r.ds.name);
}

// ---------------- stage 4b: IoU filter (paper 5.5, database side) ----------------

// The cell's database rows: the unfiltered descriptors (shared by every psi) less the SuperSegments the filter
// drops, selected by the image's IoU table before the index is built.
void IouFilterStage(Run& r) {
  if (r.cfg.regions.source == RegionSourceKind::kPrecomputed || r.cfg.iou_filter.psi >= 1.0) return;
  const auto t0 = Clock::now();
  r.out.db = SelectIouKept(r.out.db, r.db_iou, r.cfg.iou_filter.psi);
  r.times["iou_filter"] = Seconds(t0);
  if (r.out.db.segments() == 0) ThrowInput("dataset '{}': the IoU filter left no database segment", r.ds.name);
}

// ---------------- stage 5: search (step 8) ----------------

void SearchStage(Run& r) {
  auto t0 = Clock::now();
  r.index = MakeIndex(r.cfg.index.spec, r.out.db.dim, r.threads);
  {
    Progress build(fmt::format("index build {}", r.index->name()), 1);  // a heartbeat line in logs
    r.index->Add(r.out.db.data.data(), r.out.db.segments());
  }
  if (!r.opt.keep_descriptors) r.out.db.data = std::vector<float>();  // the index holds its own copy
  r.times["index_build"] = Seconds(t0);
  const int k = r.cfg.index.search_k;
  if (const auto* ivf = dynamic_cast<const IvfGemmIndex*>(r.index.get()); ivf && ivf->options().recall > 0) {
    t0 = Clock::now();  // ivf-gemm:NLIST:recall=R chooses its NPROBE here, also when the matches are reused
    r.index_probe = ivf->ProbeFor(k);
    r.times["index_tune"] = Seconds(t0);
  }
  SegmentMatches& m = r.out.matches;
  m.rows = r.out.q.segments();
  m.k = k;
  // The matches depend on the database rows the IoU filter kept (the descriptors do not: they are unfiltered).
  const std::string iou = r.cfg.iou_filter.psi < 1.0 ? fmt::format(":iou{}", r.cfg.iou_filter.psi) : std::string();
  const std::string match_key = HexKey(r.index->name() + fmt::format(":k{}", k) + iou);
  const fs::path match_file = r.key_dir.empty() ? fs::path() : r.key_dir / fmt::format("matches-{}.bin", match_key);
  const fs::path match_time = r.key_dir.empty() ? fs::path() : r.key_dir / fmt::format("matches-{}.json", match_key);
  t0 = Clock::now();
  bool reused = false;
  const std::optional<std::string> time_text =
      match_file.empty() ? std::nullopt : ReadSealedArtefact(match_time, "search-time", ArtefactIdentity(match_time));
  if (time_text && LoadMatches(match_file, m.rows, k, &m.labels, &m.distances)) {
    try {
      r.search_seconds = Json::parse(*time_text).at("search_seconds").get<double>();
      reused = true;
    } catch (const std::exception&) {
    }
  }
  if (!reused) {
    SearchResult sr = SearchWithProgress(*r.index, r.out.q.data.data(), r.out.q.segments(), k);
    m.labels = std::move(sr.labels);
    m.distances = std::move(sr.distances);
    r.search_seconds = Seconds(t0);
    if (!match_file.empty()) {
      SaveMatches(match_file, m.rows, k, m.labels, m.distances);
      WriteSealedArtefact(match_time, "search-time", ArtefactIdentity(match_time),
                          Json{{"search_seconds", r.search_seconds}}.dump() + "\n");
    }
  }
  // The search time of the run that computed the matches (also when they were reused from the artefacts).
  r.times["search"] = r.search_seconds;
  if (reused) r.times["search_reused"] = true;
  if (!r.opt.keep_descriptors) r.out.q.data = std::vector<float>();
}

// ---------------- stage 6: rank (step 9) ----------------

bool UsesRevisitop(const Dataset& ds) { return ds.evaluation == "revisitop" && !ds.gt.labels.empty(); }

void RankStage(Run& r) {
  const auto t0 = Clock::now();
  RankingOptions ro = r.cfg.ranking;
  ro.top_k = EffectiveTopK(r.cfg);
  // Protocols with junk (ROxford/RParis) and mAP need the whole ranking of the retrieved images.
  if (r.ds.gt.has_junk() || UsesRevisitop(r.ds))
    ro.top_k = static_cast<int>(std::max<size_t>(ro.top_k, r.ds.db_images.size()));
  r.out.ranking = RankImages(r.out.matches, r.out.q.offsets, r.out.db.ImageOfSegment(), ro);
  r.times["rank"] = Seconds(t0);
  r.rank_top_k = ro.top_k;
}

// ---------------- stage 7: evaluate (step 10) ----------------

// revisitop's Easy/Medium/Hard mAP, mP@k and R@K over the full ranking.
Json RevisitopMetrics(const Run& r) {
  // revisitop's compute_map ranks every database image: images that no query segment retrieved follow the
  // retrieved ones in ascending index order (tied at score 0).
  std::vector<std::vector<int64_t>> full = r.out.ranking.images;
  std::vector<char> seen(r.ds.db_images.size());
  for (auto& row : full) {
    std::fill(seen.begin(), seen.end(), 0);
    for (int64_t i : row) seen[i] = 1;
    for (size_t i = 0; i < seen.size(); ++i)
      if (!seen[i]) row.push_back(static_cast<int64_t>(i));
  }
  Json out = Json::object();
  out["unretrieved"] = "appended in ascending database index";
  // revisitop's protocol whatever eval.junk / eval.easy_in_hard say (they apply to `recall`; docs/config.md).
  out["rules"] = "revisitop: junk removed; hard: easy images removed as junk";
  for (const auto protocol : {revisitop::Protocol::kEasy, revisitop::Protocol::kMedium, revisitop::Protocol::kHard}) {
    const revisitop::ProtocolResult pr = revisitop::Evaluate(full, r.ds.gt.labels, protocol, {1, 5, 10}, r.cfg.eval.recall_at);
    Json pj;
    pj["map"] = pr.map.map;
    for (size_t i = 0; i < pr.map.kappas.size(); ++i) pj["mp@" + std::to_string(pr.map.kappas[i])] = pr.map.mp[i];
    for (size_t i = 0; i < pr.ks.size(); ++i) pj["recall@" + std::to_string(pr.ks[i])] = pr.recall[i];
    pj["queries_evaluated"] = pr.map.num_evaluated;
    out[revisitop::ProtocolName(protocol)] = pj;
  }
  return out;
}

// The junk R@K removes: the dataset's, except that under the Hard protocol the easy images are misses, not
// junk, with eval.easy_in_hard: miss (the convention that fits table 2's RParis Hard column, docs/config.md).
std::vector<std::vector<int64_t>> RecallJunk(const Dataset& ds, const EvalConfig& e) {
  if (ds.gt.protocol != "hard" || ds.gt.labels.size() != ds.gt.junk.size() || e.easy_in_hard == EasyInHard::kJunk)
    return ds.gt.junk;
  std::vector<std::vector<int64_t>> junk(ds.gt.junk.size());
  for (size_t q = 0; q < junk.size(); ++q) junk[q] = ds.gt.labels[q].junk;
  return junk;
}

void EvaluateStage(Run& r) {
  const Dataset& ds = r.ds;
  RecallOptions& rec = r.recall_options;
  rec.ks = r.cfg.eval.recall_at;
  rec.queries_without_positives = r.cfg.eval.queries_without_positives == QueriesWithoutPositives::kAuto
                                      ? ds.queries_without_positives
                                      : std::string(EnumName(r.cfg.eval.queries_without_positives));
  // R@K with junk removed from the ranking (eval.junk: remove, docs/config.md): junk images are neither hits
  // nor misses. With eval.junk: miss they stay in the ranking and are simply not positives.
  std::vector<std::vector<int64_t>> ranked = r.out.ranking.images;
  if (ds.gt.has_junk() && r.cfg.eval.junk == JunkRule::kRemove) {
    const std::vector<std::vector<int64_t>> junk = RecallJunk(ds, r.cfg.eval);
    for (size_t q = 0; q < ranked.size(); ++q)
      std::erase_if(ranked[q], [&](int64_t i) { return std::find(junk[q].begin(), junk[q].end(), i) != junk[q].end(); });
  }
  r.out.recall = ComputeRecall(ranked, ds.gt.positives, rec);
  if (r.out.recall.denominator == 0)
    LogWarn("dataset '{}': no query counts for Recall@K (all {} queries lack positives and the convention is '{}'); "
            "the recall values are 0 by definition", ds.name, r.out.recall.num_queries, rec.queries_without_positives);
  if (UsesRevisitop(ds)) r.revisitop = RevisitopMetrics(r);
}

// ---------------- stage 8: result ----------------

Json DatasetJson(const Dataset& ds, const CacheFiles& files) {
  return {{"name", ds.name},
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
}

void ResultStage(Run& r) {
  const PipelineConfig& cfg = r.cfg;
  RunOutput& out = r.out;
  Json& j = out.result;
  j["vprbench_version"] = VPRBENCH_VERSION;
  j["config"] = cfg.CanonicalString();
  j["run_id"] = RunIdOf(r.identity, r.ds, cfg);
  j["config_id"] = HexKey(cfg.CanonicalString());
  j["dataset"] = DatasetJson(r.ds, r.files);
  j["options"] = cfg.ToJson();
  j["seeds"] = {{"pca", cfg.pca.fit.seed}};
  if (cfg.regions.source == RegionSourceKind::kLocal) j["seeds"]["regions"] = cfg.regions.seed;
  if (r.vocab) {
    j["vocabulary"] = {{"path", r.inputs.vocab_sources.empty() ? r.inputs.vocabulary.string() : r.built_vocabulary.string()},
                       {"clusters", r.vocab->num_clusters}, {"dim", r.vocab->dim}};
    if (!r.inputs.vocab_sources.empty()) {
      j["vocabulary"]["sources"] = Json::array();
      for (const auto& v : r.inputs.vocab_sources)
        j["vocabulary"]["sources"].push_back({{"features", v.features.string()}, {"images", v.images.size()},
                                              {"every", v.image_step}, {"map_rule", v.map_rule}});
      if (!r.vocab_info.is_null()) j["vocabulary"]["build"] = r.vocab_info;
      j["seeds"]["vocabulary"] = r.cfg.vocabulary_options.seed;
    }
  }
  else
    j["vocabulary"] = nullptr;
  j["pca"] = r.pca_info;
  if (cfg.regions.source == RegionSourceKind::kPrecomputed)
    j["precomputed"] = {{"path", r.inputs.descriptors.string()}, {"method", r.precomputed_method}};
  Json recall = Json::object();
  for (size_t i = 0; i < out.recall.ks.size(); ++i) recall[std::to_string(out.recall.ks[i])] = out.recall.recall[i];
  j["recall"] = recall;
  if (!r.revisitop.is_null()) {
    j["revisitop"] = r.revisitop;
    j["map"] = {{"easy", r.revisitop["easy"]["map"]}, {"medium", r.revisitop["medium"]["map"]},
                {"hard", r.revisitop["hard"]["map"]}};
  }
  j["recall_denominator"] = out.recall.denominator;
  j["queries_without_positives"] = r.recall_options.queries_without_positives;
  j["num_queries"] = out.recall.num_queries;
  j["segments"] = {{"database", out.db.segments()}, {"query", out.q.segments()},
                   {"database_before_iou_filter", r.db_segments_before_filter}};
  // Table 7's NumSegDb / NumSegIm.
  j["segments_per_image"] = {
      {"database", r.ds.db_images.empty() ? 0.0 : double(out.db.segments()) / double(r.ds.db_images.size())},
      {"query", r.ds.q_images.empty() ? 0.0 : double(out.q.segments()) / double(r.ds.q_images.size())}};
  if (r.local_count) j["regions_resolved"] = {{"count", *r.local_count}};
  j["descriptor_dim"] = out.db.dim;
  j["index"] = {{"spec", r.index->name()}, {"search_k", cfg.index.search_k}, {"storage_bytes", r.index->StorageBytes()}};
  if (const auto& p = r.index_probe) {  // so that a result says what was searched
    j["index"]["nprobe"] = p->nprobe;
    j["index"]["tuning"] = {{"sample_rows", p->sample_rows}, {"sample_recall", p->sample_recall}};
  }
  j["storage_bytes"] = r.index->StorageBytes();
  j["ranking"] = {{"sims_min", out.ranking.sims_min}, {"sims_max", out.ranking.sims_max}, {"top_k", r.rank_top_k}};
  j["time_s"] = r.times;
  j["retrieval_ms_per_query"] = r.ds.q_images.empty() ? 0.0 : 1000.0 * r.search_seconds / r.ds.q_images.size();
  j["threads"] = r.threads;
  j["warnings"] = TakeWarnings();
  j["predictions"] = out.ranking.images;
  j["first_hit"] = out.recall.first_hit;
  const std::time_t now = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  j["created_utc"] = buf;
  if (!r.opt.output.empty()) WriteSealedResult(r.opt.output, j);
}

// ---------------- memory estimate (--max-memory) ----------------

// Segments of a split (before the IoU filter) and the most of one image: mask counts from the cache's index, or
// the source's fixed count.
std::pair<int64_t, int64_t> SplitSegments(const SplitInput& in, std::optional<int> fixed) {
  const auto n = static_cast<int64_t>(in.names->size());
  if (fixed || !in.masks) return {n * fixed.value_or(1), fixed.value_or(1)};
  int64_t total = 0, most = 0;
  for (const auto& name : *in.names) {
    const auto c = static_cast<int64_t>(in.masks->CountMasks(name));
    total += c;
    most = std::max(most, c);
  }
  return {total, most};
}

std::string Count(int64_t n) {  // 1234567 -> "1,234,567"
  const std::string digits = std::to_string(n);
  std::string s;
  for (size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && (digits.size() - i) % 3 == 0 && digits[i - 1] != '-') s += ',';
    s += digits[i];
  }
  return s;
}

// After Preflight (and the vocabulary, when one is read from a file): the estimate's parts.
MemoryEstimate EstimateMemory(const Run& r) {
  MemoryEstimate m;
  const std::string kDescribe = "describe and search", kFit = "PCA fit";
  auto add = [&](const std::string& phase, const std::string& what, double bytes) { m.parts.push_back({phase, what, bytes}); };
  if (r.cfg.regions.source == RegionSourceKind::kPrecomputed) {
    std::error_code ec;
    const auto size = static_cast<double>(fs::file_size(r.inputs.descriptors, ec));
    add(kDescribe, fmt::format("precomputed descriptors '{}', read and normalised (2 x file)", r.inputs.descriptors.string()), 2 * size);
    add(kDescribe, "index copy (flat)", size);
    return m;
  }
  const int64_t D = r.feature_dim;
  const int64_t clusters = r.vocab ? r.vocab->num_clusters : r.cfg.vocabulary_options.clusters;
  const int64_t raw_dim = r.cfg.aggregation.UsesVocabulary() ? clusters * D : D;
  const int64_t out_dim = r.cfg.pca.enabled ? r.cfg.pca.fit.n_components : raw_dim;
  const std::optional<int> db_fixed = MakeRegionSource(r.cfg.DescribeFor(false).regions, *r.grid, r.local_count)->FixedCount();
  const std::optional<int> q_fixed = MakeRegionSource(r.cfg.DescribeFor(true).regions, *r.grid, r.local_count)->FixedCount();
  const auto [db, db_most] = SplitSegments(r.db_in, db_fixed);
  const auto [q, q_most] = SplitSegments(r.q_in, q_fixed);
  const bool fits = r.cfg.pca.enabled && r.inputs.pca_model.empty() && !(!r.pca_dir.empty() && PathExists(r.pca_dir / "pca.pkl.seal"));
  if (fits) {
    const int64_t n = std::min(db, r.cfg.pca.max_samples), k = r.cfg.pca.fit.n_components;
    add(kFit, fmt::format("training matrix {} x {} float32", Count(n), Count(raw_dim)), 4.0 * n * raw_dim);
    const int64_t small = std::min(n, raw_dim);
    const PcaFitOptions& fo = r.cfg.pca.fit;
    const PcaSolver solver = ResolvePcaSolver(fo, n, raw_dim);
    if (solver == PcaSolver::kExactGram || solver == PcaSolver::kExactCovariance) {
      add(kFit, fmt::format("exact solver {} x {} float64 (x2)", Count(small), Count(small)), 16.0 * small * small);
    } else if (solver == PcaSolver::kRandomized) {
      add(kFit, fmt::format("randomized solver ({} + {}) x {} float64 (x2)", Count(n), Count(raw_dim), Count(2 * k)),
          16.0 * (n + raw_dim) * 2 * k);
    } else {  // block-krylov (auto at scale): its float32 basis Q and B^T = X^T Q, (q + 1) b columns each
      const int64_t cols = (fo.krylov_depth + 1) * (k + RequestedOversamples(fo, solver));
      add(kFit, fmt::format("block-Krylov basis ({} + {}) x {} float32", Count(n), Count(raw_dim), Count(cols)),
          4.0 * (n + raw_dim) * cols);
    }
    add(kFit, fmt::format("components {} x {} float64", Count(k), Count(raw_dim)), 8.0 * k * raw_dim);
  }
  const int64_t window = static_cast<int64_t>(r.threads + 1) * static_cast<int64_t>(kGroup);
  add(kDescribe, fmt::format("describe workers {} images x {} segments x {} float64", window, Count(std::max(db_most, q_most)), Count(raw_dim)),
      8.0 * window * std::max(db_most, q_most) * raw_dim);
  add(kDescribe, fmt::format("database descriptors {} x {} float32", Count(db), Count(out_dim)), 4.0 * db * out_dim);
  add(kDescribe, fmt::format("index copy of them ({})", r.cfg.index.spec), 4.0 * db * out_dim);
  add(kDescribe, fmt::format("query descriptors {} x {} float32", Count(q), Count(out_dim)), 4.0 * q * out_dim);
  add(kDescribe, fmt::format("matches {} x {} (int64 + float32)", Count(q), r.cfg.index.search_k), 12.0 * q * r.cfg.index.search_k);
  if (r.pca) add(kDescribe, "PCA model", 8.0 * r.pca->n_components * r.pca->dim);
  return m;
}

}  // namespace

double MemoryEstimate::Phase(const std::string& phase) const {
  double sum = 0;
  for (const auto& p : parts) sum += p.phase == phase ? p.bytes : 0;
  return sum;
}

double MemoryEstimate::peak() const {
  double most = 0;
  for (const auto& p : parts) most = std::max(most, Phase(p.phase));
  return most;
}

std::string MemoryEstimate::Describe() const {
  std::vector<std::string> phases, out;
  for (const auto& p : parts)
    if (std::find(phases.begin(), phases.end(), p.phase) == phases.end()) phases.push_back(p.phase);
  for (const auto& ph : phases) {
    std::vector<std::string> items;
    for (const auto& p : parts)
      if (p.phase == ph) items.push_back(fmt::format("{} = {}", p.what, FormatBytes(p.bytes)));
    out.push_back(fmt::format("{} {} ({})", ph, FormatBytes(Phase(ph)), Join(items, ", ")));
  }
  return Join(out, "; ");
}

void CheckMemoryLimit(const MemoryEstimate& m, int64_t max_memory, const std::string& what) {
  if (max_memory <= 0 || m.peak() <= static_cast<double>(max_memory)) return;
  Throw("{} would need about {} of memory, more than --max-memory {}; not started. Estimate: {}. Lower the "
        "sizes (pca.components, pca.max_samples, regions, the dataset) or raise --max-memory",
        what, FormatBytes(m.peak()), FormatBytes(static_cast<double>(max_memory)), m.Describe());
}

MemoryEstimate EstimateRunMemory(const Dataset& ds, const PipelineConfig& cfg, const DatasetContext& ctx,
                                 const RunOptions& opt) {
  cfg.Check();
  Run r(ds, cfg, opt);
  r.threads = ResolveThreads(opt.threads);
  Preflight(r, ctx);
  if (r.inputs.vocab_sources.empty() && !r.inputs.vocabulary.empty()) r.vocab = Vocabulary::Load(r.inputs.vocabulary);
  const CellArtefacts dirs = CellArtefactDirs(ds, cfg, ctx, opt.work_dir);
  if (!opt.work_dir.empty()) r.pca_dir = dirs.pca;
  return EstimateMemory(r);
}

fs::path ResolveDatasetPath(const fs::path& p, const Dataset& ds) {
  if (p.is_absolute() || ds.root.empty()) return p;
  return ds.root / p;
}

ImageRange ShardRange(int64_t n, int index, int count) {
  const auto groups = static_cast<int64_t>((n + kGroup - 1) / kGroup);
  auto edge = [&](int i) { return std::min(n, groups * i / count * static_cast<int64_t>(kGroup)); };
  return {edge(index), edge(index + 1)};
}

std::string RunIdentity(const Dataset& dataset, const PipelineConfig& cfg, const DatasetContext& ctx) {
  std::optional<Dataset> sized;
  const Dataset& ds = WithMaskSize(dataset, cfg.backbone, &sized);
  return RunIdOf(DatasetIdentity(ds, ds.Caches(cfg.backbone), ResolveInputs(ds, cfg, ctx)), ds, cfg);
}

CellArtefacts CellArtefactDirs(const Dataset& dataset, const PipelineConfig& cfg, const DatasetContext& ctx,
                              const fs::path& work_dir) {
  std::optional<Dataset> sized;
  const Dataset& ds = WithMaskSize(dataset, cfg.backbone, &sized);
  const InputFiles in = ResolveInputs(ds, cfg, ctx);
  const std::string identity = DatasetIdentity(ds, ds.Caches(cfg.backbone), in);
  return {work_dir / ds.name / HexKey(identity + "#" + cfg.DescriptorKey()),
          work_dir / ds.name / ("pca-" + HexKey(identity + "#" + cfg.PcaKey())), in.vocabulary, in.pca_model,
          in.descriptors};
}

RunOutput RunPipeline(const Dataset& dataset, const PipelineConfig& cfg, const DatasetContext& ctx, const RunOptions& opt) {
  cfg.Check();
  // A backbone whose masks have their own resolution (caches.B.sam_size) sees the dataset at that mask size.
  std::optional<Dataset> sized;
  const Dataset& ds = WithMaskSize(dataset, cfg.backbone, &sized);
  const auto t_total = Clock::now();
  Run r(ds, cfg, opt);
  r.threads = ResolveThreads(opt.threads);
  Preflight(r, ctx);
  LoadVocabularyStage(r);
  ArtefactDirsStage(r);
  if (opt.max_memory > 0)
    CheckMemoryLimit(EstimateMemory(r), opt.max_memory, fmt::format("the run on dataset '{}' ({})", ds.name, cfg.CanonicalString()));
  const ScopedBlasThreads blas_one(1);  // BLAS runs single-threaded inside our per-image workers (util/blas.h)
  PcaStage(r);
  if (opt.until == RunOptions::Until::kPca) return std::move(r.out);
  DescribeStage(r);
  if (opt.until == RunOptions::Until::kDescriptors) return std::move(r.out);
  IouFilterStage(r);
  SearchStage(r);
  RankStage(r);
  EvaluateStage(r);
  r.times["total"] = Seconds(t_total);
  ResultStage(r);
  return std::move(r.out);
}

std::string FormatRecallLine(const nlohmann::ordered_json& r) {
  std::vector<std::string> parts;
  for (const auto& [k, v] : r.at("recall").items()) parts.push_back(fmt::format("R@{} {:.2f}", k, 100.0 * v.get<double>()));
  return Join(parts, "  ");
}

}  // namespace vpr
