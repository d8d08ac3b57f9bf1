#include "experiment/config.h"

#include <algorithm>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <type_traits>

#include "search/index.h"
#include "util/error.h"
#include "util/strings.h"

namespace vpr {
namespace {

using Json = nlohmann::ordered_json;

// ---------------- value codecs: text (canonical string, help), YAML and JSON of one member type ----------------

template <typename T>
struct IsOptional : std::false_type {};
template <typename T>
struct IsOptional<std::optional<T>> : std::true_type {};

template <typename T>
std::string ToText(const T& v) {
  if constexpr (std::is_enum_v<T>) {
    return std::string(EnumName(v));
  } else if constexpr (std::is_same_v<T, bool>) {
    return v ? "true" : "false";
  } else if constexpr (std::is_same_v<T, std::string>) {
    return v;
  } else if constexpr (std::is_same_v<T, std::vector<int>>) {
    std::vector<std::string> parts;
    for (int k : v) parts.push_back(std::to_string(k));
    return Join(parts, ",");
  } else if constexpr (std::is_same_v<T, std::vector<std::string>>) {
    return Join(v, ",");
  } else if constexpr (IsOptional<T>::value) {
    return v ? ToText(*v) : "auto";
  } else {
    return fmt::format("{}", v);  // integers; doubles in the shortest form that reads back exactly
  }
}

template <typename T>
T FromText(const std::string& s, const std::string& key) {
  if constexpr (std::is_enum_v<T>) {
    return ParseEnum<T>(s, key);
  } else if constexpr (std::is_same_v<T, bool>) {
    if (s == "true") return true;
    if (s == "false") return false;
    ThrowConfig("{}: '{}' is not true or false", key, s);
  } else if constexpr (std::is_same_v<T, std::string>) {
    return s;
  } else if constexpr (std::is_same_v<T, std::vector<int>>) {
    std::vector<int> out;
    for (const std::string& k : Split(s, ',')) out.push_back(static_cast<int>(ParseInt(k, key)));
    return out;
  } else if constexpr (std::is_same_v<T, std::vector<std::string>>) {
    return s.empty() ? std::vector<std::string>() : Split(s, ',');
  } else if constexpr (IsOptional<T>::value) {
    if (s == "auto") return std::nullopt;
    return FromText<typename T::value_type>(s, key);
  } else if constexpr (std::is_floating_point_v<T>) {
    return static_cast<T>(ParseDouble(s, key));
  } else if constexpr (std::is_same_v<T, uint64_t>) {
    try {
      size_t used = 0;
      const unsigned long long v = std::stoull(s, &used);
      if (used == s.size() && !s.empty() && s[0] != '-') return v;
    } catch (const std::exception&) {
    }
    ThrowConfig("{}: '{}' is not a non-negative integer", key, s);
  } else {
    const long long v = ParseInt(s, key);
    if (v < std::numeric_limits<T>::min() || v > std::numeric_limits<T>::max())
      ThrowConfig("{}: {} is out of range", key, v);
    return static_cast<T>(v);
  }
}

template <typename T>
T FromYamlNode(const YAML::Node& n, const std::string& key) {
  try {
    if constexpr (std::is_enum_v<T>) {
      return ParseEnum<T>(n.as<std::string>(), key);
    } else if constexpr (IsOptional<T>::value) {
      if (n.IsScalar() && n.Scalar() == "auto") return std::nullopt;
      return n.as<typename T::value_type>();
    } else {
      return n.as<T>();
    }
  } catch (const YAML::Exception&) {
    ThrowConfig("{}: cannot read '{}' as the expected type", key, YAML::Dump(n));
  }
}

template <typename T>
YAML::Node ToYamlNode(const T& v) {
  if constexpr (std::is_enum_v<T>) {
    return YAML::Node(std::string(EnumName(v)));
  } else if constexpr (IsOptional<T>::value) {
    return v ? YAML::Node(*v) : YAML::Node(std::string("auto"));
  } else {
    return YAML::Node(v);
  }
}

template <typename T>
Json ToJsonValue(const T& v) {
  if constexpr (std::is_enum_v<T>) {
    return std::string(EnumName(v));
  } else if constexpr (IsOptional<T>::value) {
    return v ? Json(*v) : Json("auto");
  } else {
    return v;
  }
}

// ---------------- the field table ----------------

using Pred = std::function<bool(const PipelineConfig&)>;

struct FieldSpec {
  std::string prefix;      // canonical token prefix ("s" for a seed: "s42")
  std::string true_text;   // bool fields: canonical tokens; "" = no token (the flag is left out)
  std::string false_text;
  std::string empty_text;  // string fields: the token of the empty string
  Pred applies;            // default: always
  std::function<void(PipelineConfig&)> dependent_default;  // default: the member of Defaults(source)
  FieldSpec& Prefix(std::string p) { prefix = std::move(p); return *this; }
  FieldSpec& Flags(std::string t, std::string f) { true_text = std::move(t); false_text = std::move(f); return *this; }
  FieldSpec& Empty(std::string e) { empty_text = std::move(e); return *this; }
  FieldSpec& Applies(Pred p) { applies = std::move(p); return *this; }
  FieldSpec& Default(std::function<void(PipelineConfig&)> d) { dependent_default = std::move(d); return *this; }
};
FieldSpec Spec() { return {}; }

template <typename Ref>
ConfigField Field(std::string key, std::string group, std::string meaning, Ref ref, FieldSpec spec = {}) {
  using T = std::remove_reference_t<decltype(ref(std::declval<PipelineConfig&>()))>;
  auto get = [ref](const PipelineConfig& c) -> const T& { return ref(const_cast<PipelineConfig&>(c)); };
  ConfigField f;
  f.key = key;
  f.group = std::move(group);
  f.meaning = std::move(meaning);
  f.applies = spec.applies ? spec.applies : Pred([](const PipelineConfig&) { return true; });
  if (spec.dependent_default)
    f.set_default = spec.dependent_default;
  else
    f.set_default = [ref](PipelineConfig& c) {
      PipelineConfig d = PipelineConfig::Defaults(c.regions.source);
      ref(c) = ref(d);
    };
  f.text = [get, spec](const PipelineConfig& c) {
    const T& v = get(c);
    if constexpr (std::is_same_v<T, bool>) {
      if (!spec.true_text.empty() || !spec.false_text.empty()) return v ? spec.true_text : spec.false_text;
    }
    if constexpr (std::is_same_v<T, std::string>) {
      if (v.empty() && !spec.empty_text.empty()) return spec.prefix + spec.empty_text;
    }
    return spec.prefix + ToText(v);
  };
  f.parse_text = [ref, spec, key](PipelineConfig& c, const std::string& token) {
    if constexpr (std::is_same_v<T, bool>) {
      if (!spec.true_text.empty() || !spec.false_text.empty()) {
        if (token == spec.true_text) ref(c) = true;
        else if (token == spec.false_text) ref(c) = false;
        else ThrowConfig("config string: {} token '{}' is not '{}' or '{}'", key, token, spec.true_text, spec.false_text);
        return;
      }
    }
    if (!StartsWith(token, spec.prefix))
      ThrowConfig("config string: {} token '{}' does not start with '{}'", key, token, spec.prefix);
    const std::string value = token.substr(spec.prefix.size());
    if constexpr (std::is_same_v<T, std::string>) {
      if (!spec.empty_text.empty() && value == spec.empty_text) {
        ref(c).clear();
        return;
      }
    }
    ref(c) = FromText<T>(value, key);
  };
  // A bool whose true or false state has no token: absent unless the next token is the other state's.
  f.absent = [ref, spec](PipelineConfig& c, const std::string* next) {
    if constexpr (std::is_same_v<T, bool>) {
      if (spec.true_text.empty() != spec.false_text.empty()) {
        const bool tokenless = spec.true_text.empty();
        const std::string& other = tokenless ? spec.false_text : spec.true_text;
        if (next && *next == other) return false;
        ref(c) = tokenless;
        return true;
      }
    }
    (void)c;
    (void)next;
    (void)ref;  // used only by the bool instantiation (clang's -Wunused-lambda-capture otherwise)
    (void)spec;
    return false;
  };
  f.value_text = [get](const PipelineConfig& c) { return ToText(get(c)); };
  f.from_yaml = [ref, key](PipelineConfig& c, const YAML::Node& n) { ref(c) = FromYamlNode<T>(n, key); };
  f.to_yaml = [get](const PipelineConfig& c) { return ToYamlNode(get(c)); };
  f.to_json = [get](const PipelineConfig& c) { return ToJsonValue(get(c)); };
  f.equal = [get](const PipelineConfig& a, const PipelineConfig& b) { return get(a) == get(b); };
  return f;
}

#define VPR_REF(member) [](PipelineConfig& c) -> auto& { return c.member; }

bool Is(const PipelineConfig& c, RegionSourceKind k) { return c.regions.source == k; }
bool PcaFits(const PipelineConfig& c) { return c.pca.enabled && c.pca.model.empty(); }
// Sources with one region per image or no neighbourhood of their own: order 0, and (global) no PCA.
bool OrderZeroByDefault(RegionSourceKind k) {
  return k == RegionSourceKind::kGlobal || k == RegionSourceKind::kPatches || k == RegionSourceKind::kLocal ||
         k == RegionSourceKind::kPrecomputed;
}
bool NoPcaByDefault(RegionSourceKind k) { return k == RegionSourceKind::kGlobal || k == RegionSourceKind::kPrecomputed; }

std::vector<ConfigField> BuildFields() {
  std::vector<ConfigField> f;
  // Descriptor groups (the artefact key) ...
  f.push_back(Field("backbone", "", "which caches of the dataset to read (dinov2_vitb14_nv = fine-tuned, _dinoNV_ files)",
                    VPR_REF(backbone)));
  f.push_back(Field("vocabulary", "vocab", "domain, map (the dataset descriptor's vocabulary names), a path to a c_centers.pt, or build-map / build-domain (cosine k-means, SPEC 1.3)",
                    VPR_REF(vocabulary),
                    Spec().Applies([](const PipelineConfig& c) {
                       return c.aggregation.UsesVocabulary() && !Is(c, RegionSourceKind::kPrecomputed);
                     })));
  f.push_back(Field("regions.source", "regions", "where the regions come from: " + EnumChoices<RegionSourceKind>(),
                    VPR_REF(regions.source)));
  f.push_back(Field("regions.query_crop", "regions",
                    "sam: revisitop queries cut to their gnd box as far as whole-image caches allow (each mask clipped to the box, empty masks dropped)",
                    VPR_REF(regions.query_crop), Spec().Flags("crop", "").Applies([](const PipelineConfig& c) {
                      return Is(c, RegionSourceKind::kSam);
                    })));
  f.push_back(Field("regions.patch_size", "regions", "patches: square side in pixels at image resolution (table 7)",
                    VPR_REF(regions.patch_size), Spec().Prefix("P").Applies([](const PipelineConfig& c) {
                      return Is(c, RegionSourceKind::kPatches);
                    })));
  f.push_back(Field("regions.count", "regions", "local: grid cells per image, or auto = the dataset's mean SAM segments per image (supp. table 9)",
                    VPR_REF(regions.count), Spec().Prefix("n").Applies([](const PipelineConfig& c) {
                      return Is(c, RegionSourceKind::kLocal);
                    })));
  f.push_back(Field("regions.seed", "regions", "local: seed of the random cells", VPR_REF(regions.seed),
                    Spec().Prefix("s").Applies([](const PipelineConfig& c) { return Is(c, RegionSourceKind::kLocal); })));
  f.push_back(Field("regions.object_query", "regions", "object: database side of table 4: segvlad (SuperSegments) or segment-to-global",
                    VPR_REF(regions.object_query),
                    Spec().Applies([](const PipelineConfig& c) { return Is(c, RegionSourceKind::kObject); })));
  f.push_back(Field("regions.descriptors", "regions", "precomputed: HDF5 file of global descriptors (SPEC 1.5), relative to the dataset root",
                    VPR_REF(regions.descriptors),
                    Spec().Applies([](const PipelineConfig& c) { return Is(c, RegionSourceKind::kPrecomputed); })));
  f.push_back(Field("regions.order", "order", "SuperSegment order o (paper eq. 1): binarise(A^o M); 0 = segments alone",
                    VPR_REF(regions.order), Spec().Default([](PipelineConfig& c) {
                      c.regions.order = OrderZeroByDefault(c.regions.source) ? 0 : 3;
                    })));
  f.push_back(Field("regions.small_image_rule", "small",
                    "images with < 4 masks: code (the released code's rule) or corrected (all masks mutually adjacent)",
                    VPR_REF(regions.small_image_rule), Spec().Applies([](const PipelineConfig& c) {
                      return (Is(c, RegionSourceKind::kSam) || Is(c, RegionSourceKind::kObject)) && c.regions.order > 0;
                    })));
  f.push_back(Field("aggregation", "agg", "how a region's features become one descriptor: " + EnumChoices<Aggregation>(),
                    VPR_REF(aggregation.method),
                    Spec().Applies([](const PipelineConfig& c) { return !Is(c, RegionSourceKind::kPrecomputed); })));
  auto soft = [](const PipelineConfig& c) {
    return !Is(c, RegionSourceKind::kPrecomputed) && c.aggregation.method == Aggregation::kVladSoft;
  };
  f.push_back(Field("aggregation_options.temperature", "agg", "vlad-soft: softmax temperature", VPR_REF(aggregation.temperature),
                    Spec().Prefix("t").Applies(soft)));
  f.push_back(Field("aggregation_options.soft_definition", "agg", "vlad-soft: anyloc (cosine to normalised centres) or netvlad",
                    VPR_REF(aggregation.soft_definition), Spec().Applies(soft)));
  f.push_back(Field("aggregation_options.p", "agg", "gem: exponent p (1 = average, large p -> max)", VPR_REF(aggregation.p),
                    Spec().Prefix("p").Applies([](const PipelineConfig& c) {
                      return !Is(c, RegionSourceKind::kPrecomputed) && c.aggregation.method == Aggregation::kGem;
                    })));
  f.push_back(Field("aggregation_options.gem_negatives", "agg",
                    "gem over signed features: signed (sign(x)|x|^p, p = 1 is the average) or clamp (max(x, 1e-6)^p)",
                    VPR_REF(aggregation.gem_negatives), Spec().Applies([](const PipelineConfig& c) {
                      return !Is(c, RegionSourceKind::kPrecomputed) && c.aggregation.method == Aggregation::kGem;
                    })));
  f.push_back(Field("aggregation_options.nearest_grid", "agg",
                    "sap on sam: masks onto the feature grid by the nearest resize of the paper's SAP code (thin masks may miss every patch; such SuperSegments are dropped) instead of SegVLAD's any-pixel rule",
                    VPR_REF(aggregation.nearest_grid), Spec().Flags("nearest", "").Applies([](const PipelineConfig& c) {
                      return Is(c, RegionSourceKind::kSam) && c.aggregation.method == Aggregation::kSap;
                    })));
  auto builds = [](const PipelineConfig& c) {
    return c.aggregation.UsesVocabulary() && !Is(c, RegionSourceKind::kPrecomputed) && c.BuildsVocabulary();
  };
  f.push_back(Field("vocabulary_options.clusters", "vocab", "build-*: clusters C", VPR_REF(vocabulary_options.clusters),
                    Spec().Prefix("c").Applies(builds)));
  f.push_back(Field("vocabulary_options.iterations", "vocab", "build-*: k-means iterations",
                    VPR_REF(vocabulary_options.iterations), Spec().Prefix("i").Applies(builds)));
  f.push_back(Field("vocabulary_options.max_samples", "vocab", "build-*: seeded sample of at most this many rows (0 = all)",
                    VPR_REF(vocabulary_options.max_samples), Spec().Prefix("m").Applies(builds)));
  f.push_back(Field("vocabulary_options.seed", "vocab", "build-*: seed of the image sample, row sample and initial centres",
                    VPR_REF(vocabulary_options.seed), Spec().Prefix("s").Applies(builds)));
  f.push_back(Field("vocabulary_options.domain", "vocab", "build-domain: dataset names (NAME@N: every N-th database image)",
                    VPR_REF(vocabulary_options.domain), Spec().Prefix("d").Applies([builds](const PipelineConfig& c) {
                      return builds(c) && c.vocabulary == "build-domain";
                    })));
  f.push_back(Field("iou_filter.psi", "iou", "paper 5.5: drop a database SuperSegment whose IoU with a larger kept one exceeds psi; 1 = off",
                    VPR_REF(iou_filter.psi)));
  f.push_back(Field("pca.enabled", "pca", "whitened PCA + L2 normalisation of the descriptors", VPR_REF(pca.enabled),
                    Spec().Flags("", "off").Default([](PipelineConfig& c) {
                       c.pca.enabled = !NoPcaByDefault(c.regions.source);
                     })));
  auto pca_on = [](const PipelineConfig& c) { return c.pca.enabled; };
  f.push_back(Field("pca.components", "pca", "number of components", VPR_REF(pca.fit.n_components), Spec().Applies(pca_on)));
  f.push_back(Field("pca.whiten", "pca", "divide by the square root of the explained variance", VPR_REF(pca.fit.whiten),
                    Spec().Flags("w", "nw").Applies(pca_on)));
  f.push_back(Field("pca.model", "pca", "a scikit-learn PCA pickle to apply (relative to the dataset root); empty = fit on the database",
                    VPR_REF(pca.model), Spec().Empty("fit").Applies(pca_on)));
  f.push_back(Field("pca.seed", "pca", "seed of the database segment sampling (SPEC 1.4) and of the randomized solvers",
                    VPR_REF(pca.fit.seed), Spec().Prefix("s").Applies(PcaFits)));
  f.push_back(Field("pca.max_samples", "pca", "per image int(S * min(1, max_samples / total)) segments, stop once reached",
                    VPR_REF(pca.max_samples), Spec().Prefix("m").Applies(PcaFits)));
  f.push_back(Field("pca.solver", "pca", "fit solver: " + EnumChoices<PcaSolver>(), VPR_REF(pca.fit.solver),
                    Spec().Applies(PcaFits)));
  f.push_back(Field("pca.power_iterations", "pca", "randomized solver: subspace-iteration passes", VPR_REF(pca.fit.power_iterations),
                    Spec().Prefix("q").Applies(PcaFits)));
  f.push_back(Field("pca.oversamples", "pca", "randomized / block-krylov solvers: extra columns, -1 = max(10, components) / 10",
                    VPR_REF(pca.fit.oversamples), Spec().Prefix("o").Applies(PcaFits)));
  f.push_back(Field("pca.exact_max_dim", "pca", "auto solver: exact when min(samples, dim) <= this, else block-krylov",
                    VPR_REF(pca.fit.exact_max_dim), Spec().Prefix("x").Applies(PcaFits)));
  f.push_back(Field("pca.precision", "pca", "transform arithmetic: float64 (the reference's, exact parity) or float32 (about 2x faster)",
                    VPR_REF(pca.precision), Spec().Applies(pca_on)));
  f.push_back(Field("pca.factorised", "pca",
                    "vlad-hard: project the per-cluster residuals (fast, within 1e-6 in float64) or direct: form the VLADs, then PCA",
                    VPR_REF(pca.factorised), Spec().Flags("", "direct").Applies([](const PipelineConfig& c) {
                      return c.pca.enabled && c.aggregation.method == Aggregation::kVladHard;
                    })));
  // ... retrieval groups.
  f.push_back(Field("index.spec", "index", "exact flat L2 (faiss IndexFlatL2 semantics), or ivf-gemm:NLIST:NPROBE, flann-kdtree:T:C, flann-kmeans:B:I:C, faiss-flat, "
                    "ivf-flat:NLIST:NPROBE, ivf-pq:NLIST:M:NBITS:NPROBE:RERANK, hnsw:M:EFC:EFS",
                    VPR_REF(index.spec)));
  f.push_back(Field("index.search_k", "index", "matches searched per query segment (the code searches 200)",
                    VPR_REF(index.search_k), Spec().Prefix("k")));
  f.push_back(Field("ranking.method", "rank", "segment -> image ranking: simw (eq. 5), maxseg, count, maxsim (paper 5.3.2)",
                    VPR_REF(ranking.method)));
  f.push_back(Field("ranking.normalization", "rank", "simw weights' min-max over the whole run (global, the code) or per query image",
                    VPR_REF(ranking.normalization)));
  f.push_back(Field("ranking.segments_per_query", "rank", "K': matches of each query segment that vote",
                    VPR_REF(ranking.segments_per_query)));
  f.push_back(Field("ranking.ties", "rank", "equal votes in maxseg/count: numpy (argsort as the code) or index",
                    VPR_REF(ranking.ties)));
  f.push_back(Field("ranking.top_k", "top", "images kept per query (raised to the largest Recall@K asked)", VPR_REF(ranking.top_k)));
  f.push_back(Field("eval.queries_without_positives", "recall",
                    "skip (SegVLAD code: not in the denominator), all (VG convention), auto = the dataset's",
                    VPR_REF(eval.queries_without_positives)));
  f.push_back(Field("eval.recall_at", "recall", "the K of Recall@K", VPR_REF(eval.recall_at)));
  f.push_back(Field("eval.junk", "junk", "R@K with junk images (ROxford/RParis): remove them from the ranking, or count them as misses",
                    VPR_REF(eval.junk)));
  f.push_back(Field("eval.easy_in_hard", "junk", "the Hard protocol's easy images: junk or miss (reproduces table 2's RParis Hard)",
                    VPR_REF(eval.easy_in_hard), Spec().Prefix("easy-")));
  return f;
}

#undef VPR_REF

// The canonical string's groups in order; the descriptor key is the groups up to and including "pca".
const std::vector<std::string>& Groups() {
  // A field's `applies` may look only at fields of earlier groups (the parser reads them first): the
  // vocabulary follows the aggregation that uses it.
  static const std::vector<std::string> g = {"",    "regions", "order", "small", "agg",    "vocab", "iou",
                                             "pca", "index",   "rank",  "top",   "recall", "junk"};
  return g;
}

std::string RenderGroups(const PipelineConfig& c, size_t first, size_t last,
                         const std::function<bool(const ConfigField&)>& include = nullptr) {
  std::vector<std::string> parts;
  for (size_t gi = first; gi < last; ++gi) {
    const std::string& g = Groups()[gi];
    std::vector<std::string> tokens;
    for (const ConfigField& f : ConfigFields())
      if (f.group == g && f.applies(c) && (!include || include(f))) {
        const std::string t = f.text(c);
        if (!t.empty()) tokens.push_back(t);
      }
    const std::string body = tokens.empty() ? "-" : Join(tokens, ":");
    parts.push_back(g.empty() ? body : g + "=" + body);
  }
  return Join(parts, "|");
}

void CheckText(const std::string& key, const std::string& v, bool colon_ok) {
  if (v.find('|') != std::string::npos || (!colon_ok && v.find(':') != std::string::npos))
    ThrowConfig("{}: '{}' may not contain '|'{}", key, v, colon_ok ? "" : " or ':'");
}

}  // namespace

const std::vector<ConfigField>& ConfigFields() {
  static const std::vector<ConfigField> fields = BuildFields();
  return fields;
}

PipelineConfig PipelineConfig::Defaults(RegionSourceKind source) {
  PipelineConfig c;
  c.regions.source = source;
  c.regions.order = OrderZeroByDefault(source) ? 0 : 3;
  c.pca.enabled = !NoPcaByDefault(source);
  return c;
}

// ---------------- Check ----------------

void PipelineConfig::Check() const {
  if (backbone.empty()) ThrowConfig("backbone: must not be empty");
  CheckText("backbone", backbone, false);
  if (vocabulary.empty()) ThrowConfig("vocabulary: must not be empty (domain, map, or a path)");
  CheckText("vocabulary", vocabulary, false);
  for (const std::string& d : vocabulary_options.domain) CheckText("vocabulary_options.domain", d, false);
  if (vocabulary == "build-domain" && vocabulary_options.domain.empty())
    ThrowConfig("vocabulary_options.domain: build-domain needs at least one dataset");
  if (vocabulary_options.clusters < 1) ThrowConfig("vocabulary_options.clusters: {} must be >= 1", vocabulary_options.clusters);
  if (vocabulary_options.iterations < 1)
    ThrowConfig("vocabulary_options.iterations: {} must be >= 1", vocabulary_options.iterations);
  if (vocabulary_options.max_samples < 0)
    ThrowConfig("vocabulary_options.max_samples: {} must be >= 0", vocabulary_options.max_samples);
  CheckText("pca.model", pca.model, false);
  CheckText("regions.descriptors", regions.descriptors, false);
  if (pca.model == "fit") ThrowConfig("pca.model: 'fit' is reserved (leave the key out to fit a PCA)");
  // Regions.
  const RegionOptions& r = regions;
  if (!RegionSourceAvailable(r.source))
    ThrowConfig("regions.source: '{}' is not implemented in this build", EnumName(r.source));
  if (r.order < 0 || r.order > 16) ThrowConfig("regions.order: {} must be in [0, 16]", r.order);
  if ((r.source == RegionSourceKind::kGlobal || r.source == RegionSourceKind::kPrecomputed) && r.order != 0)
    ThrowConfig("regions.order: {} has no meaning with regions.source = {} (one region, no neighbours): use 0", r.order,
                EnumName(r.source));
  if (r.query_crop && r.source != RegionSourceKind::kSam)
    ThrowConfig("regions.query_crop: crops the SAM masks of revisitop queries; it needs regions.source = sam, not {}",
                EnumName(r.source));
  if (r.patch_size < 1) ThrowConfig("regions.patch_size: {} must be >= 1 pixel", r.patch_size);
  if (r.count && *r.count < 1) ThrowConfig("regions.count: {} must be >= 1 (or auto)", *r.count);
  if (r.source == RegionSourceKind::kPrecomputed && pca.enabled)
    ThrowConfig("pca.enabled: precomputed descriptors are evaluated as they are (set pca: false)");
  if (r.source == RegionSourceKind::kPrecomputed && r.descriptors.empty())
    ThrowConfig("regions.descriptors: a file is needed with regions.source = precomputed");
  // Aggregation.
  if (!AggregationAvailable(aggregation.method))
    ThrowConfig("aggregation: '{}' is not implemented in this build", EnumName(aggregation.method));
  if (!(aggregation.temperature > 0)) ThrowConfig("aggregation_options.temperature: {} must be > 0", aggregation.temperature);
  if (!(aggregation.p > 0)) ThrowConfig("aggregation_options.p: {} must be > 0", aggregation.p);
  if (!(iou_filter.psi >= 0 && iou_filter.psi <= 1)) ThrowConfig("iou_filter.psi: {} must be in [0, 1]", iou_filter.psi);
  if (aggregation.nearest_grid && !(aggregation.method == Aggregation::kSap && r.source == RegionSourceKind::kSam))
    ThrowConfig("aggregation_options.nearest_grid: the nearest mask-to-grid rule is SAP's on SAM segments; it needs "
                "aggregation = sap and regions.source = sam (not {} on {})", EnumName(aggregation.method), EnumName(r.source));
  if (aggregation.method == Aggregation::kGap && r.source != RegionSourceKind::kGlobal)
    ThrowConfig("aggregation: gap pools the whole image; use it with regions.source = global (sap pools regions)");
  if (aggregation.method == Aggregation::kSapMask && r.source == RegionSourceKind::kLocal)
    ThrowConfig("aggregation: sap-mask needs pixel masks, which regions.source = local does not have");
  if (r.source == RegionSourceKind::kLocal && r.order != 0)
    ThrowConfig("regions.order: {} has no meaning with regions.source = local (random cells have no adjacency): use 0",
                r.order);
  // PCA.
  if (pca.enabled) {
    if (pca.fit.n_components < 1) ThrowConfig("pca.components: {} must be >= 1", pca.fit.n_components);
    if (pca.max_samples < 1) ThrowConfig("pca.max_samples: {} must be >= 1", pca.max_samples);
    pca.fit.Check();
  }
  // Index, ranking, evaluation.
  if (index.spec.empty()) ThrowConfig("index.spec: must not be empty");
  CheckText("index.spec", index.spec, true);
  if (index.search_k < 1) ThrowConfig("index.search_k: {} must be >= 1", index.search_k);
  ranking.Check();
  if (eval.recall_at.empty()) ThrowConfig("eval.recall_at: at least one K is needed");
  for (int k : eval.recall_at)
    if (k < 1) ThrowConfig("eval.recall_at: K = {} must be >= 1", k);
  try {
    // Parse the spec now, not after hours of descriptors, at the dimension the index will have when it is known
    // (a PCA fitted here: its components; a PCA model or none: known only once read, so dimension-free checks).
    const bool fitted = pca.enabled && pca.model.empty();
    CheckIndexSpec(index.spec, fitted ? static_cast<int>(std::min<int64_t>(pca.fit.n_components, 1 << 30)) : 0);
  } catch (const ConfigError& e) {
    ThrowConfig("index.spec: {}", e.what());
  }
  if (ranking.segments_per_query > index.search_k)
    ThrowConfig("ranking.segments_per_query = {} exceeds index.search_k = {}", ranking.segments_per_query,
                index.search_k);
}

int EffectiveTopK(const PipelineConfig& c) {
  return std::max(c.ranking.top_k, *std::max_element(c.eval.recall_at.begin(), c.eval.recall_at.end()));
}

DescribeOptions PipelineConfig::DescribeFor(bool query) const {
  DescribeOptions d;
  d.regions = regions;
  d.aggregation = aggregation;
  d.precision = pca.precision;
  d.factorised = pca.factorised;
  if (regions.source == RegionSourceKind::kObject && !query) {
    // Table 4: the database is described like any SegVLAD database, or globally (Segment-to-Global).
    if (regions.object_query == ObjectQuery::kSegmentToGlobal) {
      d.regions.source = RegionSourceKind::kGlobal;
      d.regions.order = 0;
    } else {
      d.regions.source = RegionSourceKind::kSam;
    }
  }
  d.iou_tables = !query;  // the IoU filter (database side) runs per cell on these tables
  return d;
}

// ---------------- canonical string ----------------

std::string PipelineConfig::CanonicalString() const { return RenderGroups(*this, 0, Groups().size()); }

std::string PipelineConfig::DescriptorKey() const {
  // Everything that changes the per-segment descriptors (not the IoU filter, which selects database rows per
  // cell before the index is built, nor search, ranking or evaluation).
  const auto& g = Groups();
  const size_t iou = std::find(g.begin(), g.end(), "iou") - g.begin();
  return RenderGroups(*this, 0, iou) + "|" + RenderGroups(*this, iou + 1, iou + 2);
}

std::string PipelineConfig::PcaKey() const {
  // The fit depends on the descriptors before PCA (not on the IoU filter, which comes after) and on the fit
  // options, not on the transform's precision.
  const auto& g = Groups();
  const size_t vocab = std::find(g.begin(), g.end(), "vocab") - g.begin();
  return RenderGroups(*this, 0, vocab + 1) + "|pcafit=" +
         RenderGroups(*this, vocab + 2, vocab + 3, [](const ConfigField& f) {
           return f.key != "pca.precision" && f.key != "pca.factorised";
         })
             .substr(4);
}

PipelineConfig PipelineConfig::Normalized() const {
  PipelineConfig c = *this;
  for (const ConfigField& f : ConfigFields())
    if (!f.applies(c)) f.set_default(c);
  return c;
}

PipelineConfig PipelineConfig::FromCanonicalString(const std::string& s) {
  const std::vector<std::string> parts = Split(s, '|');
  const auto& groups = Groups();
  if (parts.size() != groups.size())
    ThrowConfig("config string '{}' has {} fields, expected {}", s, parts.size(), groups.size());
  PipelineConfig c;
  std::set<std::string> seen;
  for (size_t gi = 0; gi < groups.size(); ++gi) {
    const std::string& g = groups[gi];
    std::string body = parts[gi];
    if (!g.empty()) {
      if (!StartsWith(body, g + "="))
        ThrowConfig("config string field {} is '{}', expected '{}=...'", gi, body, g);
      body = body.substr(g.size() + 1);
    }
    std::vector<std::string> tokens = body == "-" ? std::vector<std::string>() : Split(body, ':');
    std::vector<const ConfigField*> fields;
    for (const ConfigField& f : ConfigFields())
      if (f.group == g) fields.push_back(&f);
    size_t t = 0;
    for (size_t fi = 0; fi < fields.size(); ++fi) {
      const ConfigField& f = *fields[fi];
      if (!f.applies(c)) continue;
      seen.insert(f.key);
      if (f.absent(c, t < tokens.size() ? &tokens[t] : nullptr)) continue;  // a flag in its token-less state
      if (t >= tokens.size()) ThrowConfig("config string '{}': group '{}' lacks a value for {}", s, g, f.key);
      // index.spec and vocabulary may contain ':': they take every token the group's later fields leave over.
      if (f.key == "index.spec") {
        size_t later = 0;
        for (size_t fj = fi + 1; fj < fields.size(); ++fj) later += fields[fj]->applies(c) ? 1 : 0;
        if (tokens.size() < t + 1 + later) ThrowConfig("config string '{}': group '{}' has too few values", s, g);
        std::vector<std::string> mine(tokens.begin() + t, tokens.end() - later);
        f.parse_text(c, Join(mine, ":"));
        t += mine.size();
        continue;
      }
      f.parse_text(c, tokens[t++]);
    }
    if (t != tokens.size())
      ThrowConfig("config string '{}': group '{}' has {} values, {} expected", s, g.empty() ? "backbone" : g,
                  tokens.size(), t);
  }
  for (const ConfigField& f : ConfigFields())
    if (!seen.count(f.key)) f.set_default(c);
  c.Check();
  return c;
}

// ---------------- YAML and JSON ----------------

namespace {

// "regions.order" -> {"regions", "order"}; "backbone" -> {"backbone", ""}.
std::pair<std::string, std::string> SplitKey(const std::string& key) {
  const size_t dot = key.find('.');
  if (dot == std::string::npos) return {key, ""};
  return {key.substr(0, dot), key.substr(dot + 1)};
}

void RejectUnknown(const YAML::Node& node, const std::string& where, const std::vector<std::string>& known) {
  if (!node.IsMap()) ThrowConfig("{}: expected a mapping", where.empty() ? "pipeline" : where);
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    if (std::find(known.begin(), known.end(), key) == known.end())
      ThrowConfig("{}{}: unknown key (known keys: {})", where.empty() ? "" : where + ".", key, Join(known, ", "));
  }
}

}  // namespace

PipelineConfig PipelineConfig::FromYaml(const YAML::Node& node) {
  PipelineConfig c;
  if (!node || node.IsNull()) return c;
  // Known keys per section, in table order.
  std::vector<std::string> top;
  std::map<std::string, std::vector<std::string>> sections;
  for (const ConfigField& f : ConfigFields()) {
    const auto [head, tail] = SplitKey(f.key);
    if (std::find(top.begin(), top.end(), head) == top.end()) top.push_back(head);
    if (!tail.empty()) sections[head].push_back(tail);
  }
  RejectUnknown(node, "", top);
  for (const auto& [name, keys] : sections) {
    const YAML::Node n = node[name];
    if (!n || n.IsMap()) {
      if (n) RejectUnknown(n, name, keys);
      continue;
    }
    // `pca: false`: a scalar section sets its `enabled` key.
    if (!n.IsScalar() || std::find(keys.begin(), keys.end(), "enabled") == keys.end())
      ThrowConfig("{}: expected a mapping (keys: {})", name, Join(keys, ", "));
  }
  std::set<std::string> given;
  for (const ConfigField& f : ConfigFields()) {
    const auto [head, tail] = SplitKey(f.key);
    const YAML::Node n = node[head];
    if (!n) continue;
    const bool scalar_section = !tail.empty() && n.IsScalar() && tail == "enabled";  // `pca: false`
    if (!tail.empty() && !scalar_section) {
      if (!n.IsMap()) continue;  // `pca: false` leaves the section's other keys at their defaults
      const YAML::Node v = n[tail];
      if (!v) continue;
      f.from_yaml(c, v);
    } else {
      f.from_yaml(c, n);
    }
    given.insert(f.key);
  }
  // Keys not given take their defaults given the keys that were (regions.source: global -> order 0, no PCA).
  for (const ConfigField& f : ConfigFields())
    if (!given.count(f.key)) f.set_default(c);
  c.Check();
  return c;
}

YAML::Node PipelineConfig::ToYaml() const {
  YAML::Node n;
  for (const ConfigField& f : ConfigFields()) {
    const auto [head, tail] = SplitKey(f.key);
    if (tail.empty()) n[head] = f.to_yaml(*this);
    else n[head][tail] = f.to_yaml(*this);
  }
  return n;
}

nlohmann::ordered_json PipelineConfig::ToJson() const {
  Json j = Json::object();
  for (const ConfigField& f : ConfigFields()) {
    const auto [head, tail] = SplitKey(f.key);
    if (tail.empty()) j[head] = f.to_json(*this);
    else j[head][tail] = f.to_json(*this);
  }
  return j;
}

std::string ConfigKeysHelp() {
  const PipelineConfig d;
  std::string out = "Pipeline keys (YAML `pipeline:` or --set KEY=VALUE), with their defaults:\n";
  for (const ConfigField& f : ConfigFields()) {
    std::string def = f.value_text(d);
    if (def.empty()) def = "(empty)";
    if (f.key == "regions.order") def += " (0 with global/patches/local/precomputed)";
    if (f.key == "pca.enabled") def += " (false with global/precomputed)";
    out += fmt::format("  {:<36} {:<14} {}\n", f.key, def, f.meaning);
  }
  return out;
}

}  // namespace vpr
