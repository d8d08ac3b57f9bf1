#include "datasets/check.h"

#include <algorithm>
#include <set>
#include <unordered_set>

#include "io/caches.h"
#include "util/error.h"
#include "util/fs.h"
#include "util/strings.h"

namespace vpr {
namespace {

struct Reporter {
  CheckReport& r;
  size_t max_listed;
  void Add(Severity s, std::string m) { r.issues.push_back({s, std::move(m)}); }
  std::string List(const std::vector<std::string>& names) const {
    std::vector<std::string> shown(names.begin(), names.begin() + std::min(names.size(), max_listed));
    for (auto& s : shown) s = "'" + s + "'";
    return Join(shown, ", ") + (names.size() > max_listed ? ", ..." : "");
  }
};

std::vector<std::string> Missing(const std::vector<std::string>& want, const std::vector<std::string>& have) {
  const std::unordered_set<std::string> h(have.begin(), have.end());
  std::vector<std::string> out;
  for (const auto& w : want)
    if (!h.count(w)) out.push_back(w);
  return out;
}

std::vector<std::string> Unique(const std::vector<std::string>& v) {
  std::vector<std::string> out;
  std::unordered_set<std::string> seen;
  for (const auto& s : v)
    if (seen.insert(s).second) out.push_back(s);
  return out;
}

void CheckCount(Reporter& rep, const char* side, size_t n, const std::optional<int64_t>& expected) {
  if (!expected) {
    rep.Add(Severity::kInfo, fmt::format("{}: {} images (no expected count in the descriptor)", side, n));
  } else if (static_cast<int64_t>(n) == *expected) {
    rep.Add(Severity::kOk, fmt::format("{}: {} images, as expected", side, n));
  } else {
    rep.Add(Severity::kError, fmt::format("{}: {} images, expected {} (SPEC section 3)", side, n, *expected));
  }
}

void CheckFolder(Reporter& rep, const char* side, const fs::path& dir, const std::vector<std::string>& images) {
  if (dir.empty()) {
    rep.Add(Severity::kInfo, fmt::format("{} image files not checked: no image folder known (set {}_dir)", side,
                                         std::string(side) == "database" ? "db" : "q"));
    return;
  }
  if (!IsDirectory(dir)) {
    rep.Add(Severity::kError, fmt::format("{} image folder {} does not exist", side, dir.string()));
    return;
  }
  std::vector<std::string> missing;
  for (const auto& im : Unique(images))
    if (!PathExists(dir / im)) missing.push_back(im);
  if (missing.empty())
    rep.Add(Severity::kOk, fmt::format("{} image files: all {} present in {}", side, Unique(images).size(), dir.string()));
  else
    rep.Add(Severity::kError, fmt::format("{} image files: {} of {} missing from {} ({})", side, missing.size(),
                                          Unique(images).size(), dir.string(), rep.List(missing)));
}

int ExpectedDim(const std::string& backbone) {
  if (backbone == "dinov2_vitg14") return 1536;
  if (backbone == "dinov2_vitb14_nv") return 768;
  return 0;
}

// Returns the cache's image names when readable (for the ground-truth coverage check).
std::optional<std::vector<std::string>> CheckMasks(Reporter& rep, const Dataset& ds, const fs::path& f,
                                                   const std::vector<std::string>& images, const char* side,
                                                   bool deep) {
  try {
    const MaskCache m(f);
    const std::vector<std::string> names = m.ImageNames();
    const auto missing = Missing(Unique(images), names), extra = Missing(names, images);
    if (!missing.empty())
      rep.Add(Severity::kError, fmt::format("{}: {} of {} {} images are not in the cache ({})", f.filename().string(),
                                            missing.size(), Unique(images).size(), side, rep.List(missing)));
    if (!extra.empty())
      rep.Add(Severity::kWarning, fmt::format("{}: {} images in the cache are not {} images of the dataset ({})",
                                              f.filename().string(), extra.size(), side, rep.List(extra)));
    std::vector<std::string> empty, bad_size;
    size_t checked = 0;
    for (const auto& im : Unique(images)) {
      if (!m.Has(im)) continue;
      if (m.CountMasks(im) == 0) {
        empty.push_back(im);
        continue;
      }
      if (checked == 0 || deep) {
        try {
          m.Read(im, false, ds.sam_height, ds.sam_width);
        } catch (const Error& e) {
          bad_size.push_back(im + ": " + e.what());
        }
        ++checked;
      }
    }
    if (!empty.empty())
      rep.Add(Severity::kWarning, fmt::format("{}: {} {} images have no masks ({})", f.filename().string(),
                                              empty.size(), side, rep.List(empty)));
    if (!bad_size.empty())
      rep.Add(Severity::kError, fmt::format("{}: masks are not {}x{} (W x H) for {} images: {}", f.filename().string(),
                                            ds.sam_width, ds.sam_height, bad_size.size(), bad_size[0]));
    if (missing.empty() && bad_size.empty())
      rep.Add(Severity::kOk, fmt::format("{}: {} images, masks {}x{}{}", f.filename().string(), names.size(),
                                         ds.sam_width, ds.sam_height, deep ? " (every image)" : " (first image)"));
    return names;
  } catch (const Error& e) {
    rep.Add(Severity::kError, fmt::format("{}: cannot be read: {}", f.string(), e.what()));
    return std::nullopt;
  }
}

void CheckFeatures(Reporter& rep, const Dataset& ds, const fs::path& f, const CacheFiles& c,
                   const std::vector<std::string>& images, const char* side, const std::string& backbone, bool deep) {
  try {
    const FeatureCache fc(f, c.features_dataset);
    const std::vector<std::string> names = fc.ImageNames();
    const auto missing = Missing(Unique(images), names);
    if (!missing.empty())
      rep.Add(Severity::kError, fmt::format("{}: {} of {} {} images are not in the cache ({})", f.filename().string(),
                                            missing.size(), Unique(images).size(), side, rep.List(missing)));
    const int64_t h = ds.image_height / 14, w = ds.image_width / 14, dim = ExpectedDim(backbone);
    std::vector<std::string> bad;
    size_t checked = 0;
    for (const auto& im : Unique(images)) {
      if (!fc.Has(im) || (checked > 0 && !deep)) continue;
      ++checked;
      const auto s = fc.Shape(im);
      if (s[1] != h || s[2] != w || (dim > 0 && s[0] != dim))
        bad.push_back(fmt::format("'{}' is [1, {}, {}, {}]", im, s[0], s[1], s[2]));
    }
    if (!bad.empty())
      rep.Add(Severity::kError,
              fmt::format("{}: expected [1, {}, {}, {}] ({}x{} input / 14) but {} images differ, e.g. {}",
                          f.filename().string(), dim > 0 ? std::to_string(dim) : "D", h, w, ds.image_width,
                          ds.image_height, bad.size(), bad[0]));
    if (missing.empty() && bad.empty())
      rep.Add(Severity::kOk, fmt::format("{}: {} images, [1, {}, {}, {}]{}", f.filename().string(), names.size(),
                                         dim > 0 ? std::to_string(dim) : "D", h, w,
                                         deep ? " (every image)" : " (first image)"));
  } catch (const Error& e) {
    rep.Add(Severity::kError, fmt::format("{}: cannot be read: {}", f.string(), e.what()));
  }
}

}  // namespace

std::string SeverityName(Severity s) {
  switch (s) {
    case Severity::kOk: return "ok";
    case Severity::kInfo: return "info";
    case Severity::kWarning: return "warn";
    case Severity::kError: return "error";
  }
  return "?";
}

size_t CheckReport::Count(Severity s) const {
  return static_cast<size_t>(std::count_if(issues.begin(), issues.end(), [&](const auto& i) { return i.severity == s; }));
}

std::string CheckReport::Text() const {
  std::string out;
  for (const auto& i : issues) out += fmt::format("[{}] {}\n", SeverityName(i.severity), i.message);
  out += fmt::format("{}: {} errors, {} warnings\n", dataset, Count(Severity::kError), Count(Severity::kWarning));
  return out;
}

CheckReport CheckLoadedDataset(const Dataset& ds, const DatasetContext& ctx, const CheckOptions& o) {
  CheckReport r;
  r.dataset = ds.name;
  r.loaded = true;
  Reporter rep{r, o.max_listed};
  rep.Add(Severity::kOk, fmt::format("descriptor {} (adapter {}), root {}",
                                     ds.descriptor.empty() ? "inline" : ds.descriptor.string(), ds.adapter,
                                     ds.root.string()));
  CheckCount(rep, "database", ds.db_images.size(), ds.expected_db);
  CheckCount(rep, ds.objects.empty() ? "queries" : "object queries", ds.q_images.size(), ds.expected_queries);
  CheckFolder(rep, "database", ds.db_dir, ds.db_images);
  CheckFolder(rep, "query", ds.q_dir, ds.q_images);

  // Ground truth.
  const size_t with = ds.gt.num_with_positives(), nq = ds.gt.num_queries();
  rep.Add(Severity::kOk, "ground truth: " + ds.gt.Describe() + " (source: " + ds.gt.source + ")");
  if (with == 0) rep.Add(Severity::kError, "ground truth: no query has a positive");
  else if (with < nq)
    rep.Add(ds.queries_without_positives == "skip" ? Severity::kInfo : Severity::kWarning,
            fmt::format("ground truth: {} queries have no positives; Recall@K {} them (queries_without_positives: {})",
                        nq - with, ds.queries_without_positives == "skip" ? "skips" : "counts as misses",
                        ds.queries_without_positives));
  std::vector<bool> used(ds.db_images.size(), false);
  size_t npos = 0, maxpos = 0;
  for (const auto& p : ds.gt.positives) {
    npos += p.size();
    maxpos = std::max(maxpos, p.size());
    for (int64_t d : p) used[static_cast<size_t>(d)] = true;
  }
  rep.Add(Severity::kInfo, fmt::format("ground truth: {:.2f} positives per query on average (max {}); {} of {} "
                                       "database images are a positive of some query",
                                       nq ? static_cast<double>(npos) / nq : 0.0, maxpos,
                                       std::count(used.begin(), used.end(), true), ds.db_images.size()));

  // Caches.
  std::vector<std::string> backbones = o.backbones;
  const bool explicit_backbones = !backbones.empty();
  if (backbones.empty()) {
    // The pre-trained backbone (the paper's default) first, then the others by name.
    if (ds.caches.count("dinov2_vitg14")) backbones.push_back("dinov2_vitg14");
    for (const auto& [b, c] : ds.caches)
      if (b != "dinov2_vitg14") backbones.push_back(b);
  }
  size_t complete = 0;
  for (const auto& b : backbones) {
    auto it = ds.caches.find(b);
    if (it == ds.caches.end()) {
      rep.Add(Severity::kError, fmt::format("backbone {}: not in the descriptor's caches", b));
      continue;
    }
    const CacheFiles& c = it->second;
    std::vector<std::string> absent;
    for (const auto& f : {c.db_masks, c.q_masks, c.db_features, c.q_features})
      if (!PathExists(f)) absent.push_back(f.string());
    if (!absent.empty()) {
      rep.Add(explicit_backbones ? Severity::kError : Severity::kWarning,
              fmt::format("backbone {}: {} of 4 cache files missing: {}", b, absent.size(), Join(absent, ", ")));
    } else {
      ++complete;
    }
    // Masks of a backbone with its own sam_size (caches.B.sam_size) are checked at that size.
    std::optional<Dataset> sized;
    const Dataset* dm = &ds;
    try {
      dm = &WithMaskSize(ds, b, &sized);
    } catch (const ConfigError& e) {
      rep.Add(Severity::kError, fmt::format("backbone {}: {}", b, e.what()));
    }
    std::optional<std::vector<std::string>> db_cache;
    if (PathExists(c.db_masks)) db_cache = CheckMasks(rep, *dm, c.db_masks, ds.db_images, "database", o.deep);
    if (PathExists(c.q_masks)) CheckMasks(rep, *dm, c.q_masks, ds.q_images, "query", o.deep);
    if (PathExists(c.db_features)) CheckFeatures(rep, ds, c.db_features, c, ds.db_images, "database", b, o.deep);
    if (PathExists(c.q_features)) CheckFeatures(rep, ds, c.q_features, c, ds.q_images, "query", b, o.deep);
    if (db_cache) {
      // Positives that cannot be retrieved because their image is not in the database cache.
      const std::unordered_set<std::string> have(db_cache->begin(), db_cache->end());
      size_t lost = 0, queries_hit = 0;
      for (const auto& p : ds.gt.positives) {
        size_t l = 0;
        for (int64_t d : p) l += !have.count(ds.db_images[static_cast<size_t>(d)]);
        lost += l;
        queries_hit += l > 0;
      }
      if (lost)
        rep.Add(Severity::kError, fmt::format("backbone {}: {} ground-truth positives ({} queries) are database "
                                              "images missing from {}", b, lost, queries_hit,
                                              c.db_masks.filename().string()));
    }
    for (const char* which : {"domain", "map"}) {
      try {
        const fs::path v = ResolveVocabulary(ds, which, b, ctx);
        if (PathExists(v))
          rep.Add(Severity::kOk, fmt::format("backbone {}: {} vocabulary {}", b, which, v.string()));
        else
          rep.Add(Severity::kWarning, fmt::format("backbone {}: {} vocabulary {} does not exist", b, which, v.string()));
      } catch (const ConfigError& e) {
        rep.Add(Severity::kInfo, fmt::format("backbone {}: {}", b, e.what()));
      }
    }
    for (const auto& [what, p] : {std::pair{"domain", c.pca_domain}, std::pair{"map", c.pca_map}})
      if (!p.empty() && !PathExists(p))
        rep.Add(Severity::kInfo, fmt::format("backbone {}: no PCA pickle for the {} vocabulary ({}); the harness "
                                             "fits its own", b, what, p.string()));
  }
  if (!explicit_backbones && complete == 0 && !backbones.empty())
    rep.Add(Severity::kError, "caches: no backbone has all four cache files");
  return r;
}

CheckReport CheckDataset(const YAML::Node& node, const DatasetContext& ctx, const CheckOptions& o) {
  try {
    const Dataset ds = LoadDataset(node, ctx);
    return CheckLoadedDataset(ds, ctx, o);
  } catch (const Error& e) {
    CheckReport r;
    r.dataset = node.IsScalar() ? node.as<std::string>() : "inline dataset";
    r.issues.push_back({Severity::kError, std::string("cannot load: ") + e.what()});
    return r;
  }
}

ProbeResult ProbeDataset(const std::string& name, const DatasetContext& ctx) {
  ProbeResult p;
  p.name = name;
  try {
    fs::path file;
    const YAML::Node d = ResolveDescriptor(YAML::Node(name), ctx, &file);
    p.adapter = d["adapter"] ? d["adapter"].as<std::string>() : "";
    const std::string root = d["root"] ? d["root"].as<std::string>() : name;
    p.root = fs::path(root).is_absolute() || ctx.data_root.empty() ? fs::path(root) : ctx.data_root / root;
    if (ctx.data_root.empty() && !fs::path(root).is_absolute()) {
      p.status = "data root not set";
      return p;
    }
    if (!IsDirectory(p.root)) {
      p.status = "root " + p.root.string() + " not found";
      return p;
    }
    const Dataset ds = LoadDataset(YAML::Node(name), ctx);
    p.found = true;
    p.num_db = ds.db_images.size();
    p.num_q = ds.q_images.size();
    for (const auto& [b, c] : ds.caches)
      if (PathExists(c.db_masks) && PathExists(c.q_masks) && PathExists(c.db_features) && PathExists(c.q_features))
        p.backbones_complete.push_back(b);
    p.status = "ok";
  } catch (const Error& e) {
    p.status = e.what();
  }
  return p;
}

}  // namespace vpr
