#include "synth/options.h"

#include <algorithm>

#include "util/error.h"
#include "util/strings.h"

namespace vpr::synth {

namespace {
int EdgeImagesPerSplit(const SynthOptions& o) { return (o.edge_cases ? 5 : 0) + (o.with_collinear ? 1 : 0); }

void CheckProbability(const char* key, double p) {
  if (!(p >= 0.0 && p <= 1.0)) ThrowConfig("synth option {} = {} must be a probability in [0, 1]", key, p);
}
}  // namespace

int SynthOptions::NumWithoutPositives() const {
  if (paired_queries) return 0;
  if (queries_without_positives >= 0) return queries_without_positives;
  return queries >= 5 ? std::max(1, queries / 30) : 0;
}

void SynthOptions::Check() const {
  const std::string n = DatasetName();
  if (n.empty() || !std::all_of(n.begin(), n.end(), [](char c) {
        return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
      }))
    ThrowConfig("synth option name = '{}' must be non-empty and use only letters, digits, '_' and '-' (it becomes "
                "part of file names and of the '@'-separated VG image names)", n);
  if (width < 28 || width > 8192) ThrowConfig("synth option width = {} must be in [28, 8192] (W//14 >= 2 patches)", width);
  if (height < 28 || height > 8192)
    ThrowConfig("synth option height = {} must be in [28, 8192] (H//14 >= 2 patches)", height);
  if (SamWidth() < 4 || SamWidth() > width)
    ThrowConfig("synth option sam_width = {} must be in [4, width = {}]", SamWidth(), width);
  if (SamHeight() < 4 || SamHeight() > height)
    ThrowConfig("synth option sam_height = {} must be in [4, height = {}]", SamHeight(), height);
  if (dim < 2 || dim > 65536) ThrowConfig("synth option dim = {} must be in [2, 65536]", dim);
  if (db < 1) ThrowConfig("synth option db = {} must be >= 1", db);
  if (queries < 1) ThrowConfig("synth option queries = {} must be >= 1", queries);
  if (db_per_place < 1) ThrowConfig("synth option db_per_place = {} must be >= 1", db_per_place);
  if (paired_queries && (queries != db || queries_without_positives > 0))
    ThrowConfig("synth option paired_queries needs queries = db (got {} and {}) and no queries without positives",
                queries, db);
  if (queries_without_positives < -1 || NumWithoutPositives() >= queries)
    ThrowConfig("synth option queries_without_positives = {} must be -1 (auto) or in [0, queries - 1 = {}]",
                queries_without_positives, queries - 1);
  const int edge = EdgeImagesPerSplit(*this);
  if (db < edge)
    ThrowConfig("synth options edge_cases/with_collinear need {} database images but db = {} (use --no-edge-cases "
                "or more --db)", edge, db);
  if (queries - NumWithoutPositives() < edge)
    ThrowConfig("synth options edge_cases/with_collinear need {} queries with positives but queries = {} of which {} "
                "have none (use --no-edge-cases or more --queries)", edge, queries, NumWithoutPositives());
  if (!(masks_per_image >= 1 && masks_per_image <= 1000))
    ThrowConfig("synth option masks_per_image = {} must be in [1, 1000]", masks_per_image);
  if (min_mask_px < 1 || min_mask_px > SamWidth() * SamHeight() / 16)
    ThrowConfig("synth option min_mask_px = {} must be in [1, sam area / 16 = {}]", min_mask_px,
                SamWidth() * SamHeight() / 16);
  CheckProbability("p_drop", p_drop);
  CheckProbability("p_part", p_part);
  CheckProbability("p_merge", p_merge);
  CheckProbability("p_split_background", p_split_background);
  CheckProbability("p_shared_object", p_shared_object);
  CheckProbability("p_shared_facade", p_shared_facade);
  if (classes < 5) ThrowConfig("synth option classes = {} must be >= 5 (sky, ground, 2 facade, >= 1 object class)", classes);
  if (shared_objects < 1 || shared_facades < 1 || ground_tiles < 1)
    ThrowConfig("synth options shared_objects = {}, shared_facades = {}, ground_tiles = {} must all be >= 1",
                shared_objects, shared_facades, ground_tiles);
  if (unique_classes < 0 || unique_classes > classes)
    ThrowConfig("synth option unique_classes = {} must be in [0, classes = {}]", unique_classes, classes);
  if (places_per_theme < 1) ThrowConfig("synth option places_per_theme = {} must be >= 1", places_per_theme);
  if (!(shared_object_scale > 0 && shared_object_scale <= 10 && unique_object_scale > 0 && unique_object_scale <= 10))
    ThrowConfig("synth options shared_object_scale = {}, unique_object_scale = {} must be in (0, 10]",
                shared_object_scale, unique_object_scale);
  if (!(proto_spread >= 0 && proto_spread <= 10)) ThrowConfig("synth option proto_spread = {} must be in [0, 10]", proto_spread);
  if (!(instance_spread >= 0 && instance_spread <= 10))
    ThrowConfig("synth option instance_spread = {} must be in [0, 10]", instance_spread);
  if (!(sigma_image >= 0 && sigma_image <= 10)) ThrowConfig("synth option sigma_image = {} must be in [0, 10]", sigma_image);
  if (!(sigma_patch >= 0 && sigma_patch <= 10)) ThrowConfig("synth option sigma_patch = {} must be in [0, 10]", sigma_patch);
  if (!(transients_per_view >= 0 && transients_per_view <= 1000))
    ThrowConfig("synth option transients_per_view = {} must be in [0, 1000]", transients_per_view);
  if (!(transient_scale > 0 && transient_scale <= 10))
    ThrowConfig("synth option transient_scale = {} must be in (0, 10]", transient_scale);
  if (!(window_stride > 0 && window_stride <= 4))
    ThrowConfig("synth option window_stride = {} must be in (0, 4] (database window spacing / W)", window_stride);
  if (!(query_shift_min >= 0 && query_shift_min <= query_shift_max && query_shift_max <= 2))
    ThrowConfig("synth options query_shift_min = {}, query_shift_max = {} must satisfy 0 <= min <= max <= 2",
                query_shift_min, query_shift_max);
  if (clusters < 2) ThrowConfig("synth option clusters = {} must be >= 2", clusters);
  if (kmeans_iterations < 1) ThrowConfig("synth option kmeans_iterations = {} must be >= 1", kmeans_iterations);
  if (vocab_sample < clusters)
    ThrowConfig("synth option vocab_sample = {} must be >= clusters = {}", vocab_sample, clusters);
  if (static_cast<int64_t>(db) * GridH() * GridW() < clusters)
    ThrowConfig("synth: {} database images x {} patches give fewer patches than clusters = {}", db,
                GridH() * GridW(), clusters);
  if (!(label_margin >= 0 && label_margin <= 0.05))
    ThrowConfig("synth option label_margin = {} must be in [0, 0.05]", label_margin);
  if (degeneracy_check_max_masks < 0)
    ThrowConfig("synth option degeneracy_check_max_masks = {} must be >= 0", degeneracy_check_max_masks);
  if (threads < 0) ThrowConfig("synth option threads = {} must be >= 0 (0 = automatic)", threads);
}

std::vector<std::string> SynthOptions::PresetNames() { return {"tiny", "small", "pitts30k"}; }

SynthOptions SynthOptions::Preset(const std::string& preset) {
  SynthOptions o;
  o.preset = preset;
  if (preset == "tiny") {
    // The parity fixture's shapes: 224x168 -> 12x16 grid, SAM 112x84, D = 64, 8 places x 5 db, 30 queries.
    // Seed 5: a world on which segment retrieval clearly beats whole-image retrieval, as on the fixture
    // (SegVLAD order 0 / 1 R@1 0.66 / 0.59 vs global VLAD 0.38, weighted Borda, no PCA); over seeds the
    // advantage is smaller and the 29-query recall varies by about +-0.1.
    o.seed = 5;
    return o;
  }
  if (preset == "small") {
    o.width = 448;
    o.height = 336;  // grid 24 x 32, SAM 224 x 168
    o.dim = 128;
    o.db = 100;
    o.queries = 50;
    o.masks_per_image = 35;
    o.min_mask_px = 20;
    return o;
  }
  if (preset == "pitts30k") {
    // Pitts30K's shapes (SPEC 1.1, 1.2, 3): 640x480 -> [1, 1536, 34, 45], SAM 320x240, ~87 masks per image.
    // Counts are small by default: one image's masks are ~6.7 MB uncompressed.
    o.width = 640;
    o.height = 480;
    o.dim = 1536;
    o.db = 20;
    o.queries = 10;
    o.masks_per_image = 87;
    o.min_mask_px = 30;
    o.edge_cases = false;
    return o;
  }
  ThrowConfig("unknown synth preset '{}' (known: {})", preset, Join(PresetNames(), ", "));
}

}  // namespace vpr::synth
