#include "experiment/stand_in.h"

#include <unistd.h>

#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "io/caches.h"
#include "io/pickle.h"
#include "synth/images.h"
#include "synth/synth.h"
#include "synth/world.h"
#include "util/error.h"
#include "util/fs.h"
#include "util/log.h"
#include "util/strings.h"

namespace vpr {

std::string StandInFamily(const std::string& adapter) {
  static const std::map<std::string, std::string> family = {
      {"vg", "radius"},          {"pitts30k", "radius"}, {"sfxl", "radius"},        {"msls", "radius"},
      {"insideout", "radius"},   {"baidu", "radius"},    {"coordinates", "radius"}, {"positives", "radius"},
      {"amstertime", "pairs"},   {"index-pairs", "pairs"}, {"17places", "window"},  {"vpair", "window"},
      {"frame-window", "window"}, {"revisitop", "revisitop"}, {"ooi", "ooi"}};
  const auto it = family.find(adapter);
  if (it == family.end()) ThrowConfig("no stand-in world for adapter '{}'", adapter);
  return it->second;
}

namespace {

synth::SynthOptions StandInSynthOptions(const YAML::Node& n, bool paired) {
  synth::SynthOptions o = synth::SynthOptions::Preset(n && n["preset"] ? n["preset"].as<std::string>() : "tiny");
  o.name = "standin";
  if (n && n.IsMap()) {
    for (const auto& kv : n) {
      const std::string k = kv.first.as<std::string>();
      try {
        if (k == "preset") continue;
        else if (k == "seed") o.seed = kv.second.as<uint64_t>();
        else if (k == "db") o.db = kv.second.as<int>();
        else if (k == "queries") o.queries = kv.second.as<int>();
        else if (k == "dim") o.dim = kv.second.as<int>();
        else if (k == "masks_per_image") o.masks_per_image = kv.second.as<double>();
        else if (k == "db_per_place") o.db_per_place = kv.second.as<int>();
        else ThrowConfig("stand_in.{}: unknown key (known: preset, seed, db, queries, dim, masks_per_image, db_per_place)", k);
      } catch (const YAML::Exception&) {
        ThrowConfig("stand_in.{}: '{}' is not a number", k, kv.second.Scalar());
      }
    }
  }
  if (paired) {
    o.paired_queries = true;
    o.queries = o.db;
    o.queries_without_positives = 0;
    o.edge_cases = false;  // the edge-case images need queries without positives
  }
  o.threads = 1;
  return o;
}

std::string OptionsKey(const synth::SynthOptions& o) {
  return HexKey(fmt::format("standin-v1|{}|{}|{}|{}|{}|{}|{}|{}", o.preset, o.seed, o.db, o.queries, o.dim,
                            o.masks_per_image, o.db_per_place, o.paired_queries));
}

struct WorldFiles {
  fs::path dir;
  synth::World world;
  synth::SynthPaths paths;
};

// The world in dir/world-<key>/, generated under a temporary name and renamed into place (a concurrent or
// killed generation leaves nothing half-written behind).
WorldFiles EnsureWorld(const synth::SynthOptions& o, const fs::path& root) {
  WorldFiles w;
  w.dir = root / ("world-" + OptionsKey(o));
  w.world = synth::BuildWorld(o);
  w.paths = synth::SynthLayout(o, w.dir);
  if (PathExists(w.dir / "done")) {
    // Worlds written before synth drew pictures get them now (the caches are untouched).
    if (!PathExists(w.dir / "images-done")) {
      synth::WriteViewImages(w.world, w.dir, o.threads);
      WriteFileAtomic(w.dir / "images-done", "ok\n");
    }
    return w;
  }
  const fs::path tmp = root / fmt::format(".world-{}.{}", OptionsKey(o), getpid());
  fs::remove_all(tmp);
  LogInfo("stand-in: writing a synthetic world ({} db / {} query images, seed {}) to {}", o.db, o.queries, o.seed,
          w.dir.string());
  synth::WriteSynthWorld(w.world, tmp);
  WriteFileAtomic(tmp / "images-done", "ok\n");
  WriteFileAtomic(tmp / "done", "ok\n");
  std::error_code ec;
  fs::rename(tmp, w.dir, ec);
  if (ec) fs::remove_all(tmp);  // another process won the race: its world is identical
  return w;
}

std::vector<std::string> Names(const std::vector<synth::View>& views, bool by_serial) {
  std::vector<const synth::View*> v;
  for (const auto& x : views) v.push_back(&x);
  if (by_serial) std::sort(v.begin(), v.end(), [](auto* a, auto* b) { return a->serial < b->serial; });
  std::vector<std::string> out;
  for (auto* x : v) out.push_back(x->name);
  return out;
}

void WriteList(const fs::path& p, const std::vector<std::string>& names) { WriteFileAtomic(p, Join(names, "\n") + "\n"); }

// The masks of `src` at `factor` times their resolution (nearest upsampling), written once beside it under a
// temporary name and renamed into place: the stand-in of a masks cache at another resolution (supplementary
// table 10's FastSAM 480x640 row).
fs::path EnsureUpsampledMasks(const fs::path& src, int factor) {
  const fs::path dst = src.parent_path() / fmt::format("{}_x{}.h5", src.stem().string(), factor);
  if (PathExists(dst)) return dst;
  const fs::path tmp = src.parent_path() / fmt::format(".{}_x{}.{}.h5", src.stem().string(), factor, getpid());
  {
    const MaskCache in(src);
    MaskCacheWriter out(tmp);
    for (const auto& name : in.ImageNames()) {
      const ImageMasks m = in.Read(name);
      const int H = m.height * factor, W = m.width * factor;
      std::vector<uint8_t> bits(m.count() * static_cast<size_t>(H) * W);
      for (size_t s = 0; s < m.count(); ++s)
        for (int r = 0; r < H; ++r)
          for (int c = 0; c < W; ++c)
            bits[(s * H + r) * W + c] = m.mask(s)[static_cast<size_t>(r / factor) * m.width + c / factor];
      out.Add(name, H, W, bits);
    }
    out.Close();
  }
  std::error_code ec;
  fs::rename(tmp, dst, ec);
  if (ec) fs::remove(tmp, ec);  // another process won the race: its file is identical
  return dst;
}

}  // namespace

fs::path WriteStandIn(const YAML::Node& real, const DatasetContext& ctx, const StandInOptions& opt) {
  const YAML::Node desc = ResolveDescriptor(real, ctx);
  const std::string name = desc["name"].as<std::string>();
  const std::string adapter = desc["adapter"] ? desc["adapter"].as<std::string>() : "vg";
  const std::string family = StandInFamily(adapter);
  const bool paired = family == "pairs" || family == "window";
  EnsureDir(opt.dir);
  const synth::SynthOptions so = StandInSynthOptions(opt.synth, paired);
  const WorldFiles w = EnsureWorld(so, fs::absolute(opt.dir));
  const fs::path ds_dir = fs::absolute(opt.dir) / fmt::format("{}-{}", name, OptionsKey(so));
  EnsureDir(ds_dir);
  const YAML::Node gt_real = desc["ground_truth"];

  YAML::Node d;
  d["name"] = name;
  d["description"] = fmt::format("STAND-IN for {} ({} protocol): synthetic world seed {}, {} db / {} queries", name,
                                 family, so.seed, so.db, so.queries);
  d["root"] = ds_dir.string();
  d["image_size"].push_back(so.width);
  d["image_size"].push_back(so.height);
  d["sam_size"].push_back(so.SamWidth());
  d["sam_size"].push_back(so.SamHeight());
  YAML::Node files;
  files["db_masks"] = w.paths.db_masks.string();
  files["q_masks"] = w.paths.q_masks.string();
  files["db_features"] = w.paths.db_features.string();
  files["q_features"] = w.paths.q_features.string();
  d["caches"]["dinov2_vitg14"] = files;
  // Every other backbone the experiments name reads the same world (a stand-in has one encoder).
  for (const char* b : {"dinov2_vitb14_nv", "radio_v2", "fastsam"}) d["caches"][b] = YAML::Clone(files);
  d["db_dir"] = synth::DatabaseImageDir(w.dir).string();  // the false-colour pictures (synth/images.h)
  d["q_dir"] = synth::QueryImageDir(w.dir).string();
  // A mask source at twice the SAM resolution (table 10's FastSAM 480x640 row): the world's masks upsampled.
  YAML::Node hi = YAML::Clone(files);
  hi["db_masks"] = EnsureUpsampledMasks(w.paths.db_masks, 2).string();
  hi["q_masks"] = EnsureUpsampledMasks(w.paths.q_masks, 2).string();
  hi["sam_size"].push_back(2 * so.SamWidth());
  hi["sam_size"].push_back(2 * so.SamHeight());
  d["caches"]["fastsam_480"] = hi;
  d["vocabulary"]["domain"] = w.paths.vocabulary.string();
  d["vocabulary"]["map"] = w.paths.vocabulary.string();
  d["queries_without_positives"] =
      desc["queries_without_positives"] ? desc["queries_without_positives"].as<std::string>() : "skip";
  const std::vector<std::string> db_serial = Names(w.world.db, true), q_serial = Names(w.world.queries, true);
  const std::vector<std::string> db_sorted = Names(w.world.db, false), q_sorted = Names(w.world.queries, false);
  if (family == "radius") {
    d["adapter"] = "vg";
    d["db_images"] = "cache";
    d["q_images"] = "cache";
    d["ground_truth"]["radius"] = synth::kPositiveRadius;
  } else if (family == "pairs" || family == "window") {
    // Frames in generation order: database view i and the query shifted from it are frame i.
    WriteList(ds_dir / "db.txt", db_serial);
    WriteList(ds_dir / "q.txt", q_serial);
    d["db_images"] = "db.txt";
    d["q_images"] = "q.txt";
    if (family == "pairs") {
      d["adapter"] = "index-pairs";
    } else {
      d["adapter"] = "frame-window";
      int window = adapter == "vpair" ? 3 : 15;
      if (gt_real && gt_real["window"]) window = gt_real["window"].as<int>();
      d["ground_truth"]["window"] = window;
    }
  } else if (family == "revisitop") {
    // revisitop's gnd: per query easy = the first positive, hard = the other positives, junk = none.
    std::map<std::string, int64_t> db_index;
    for (size_t i = 0; i < db_sorted.size(); ++i) db_index[db_sorted[i]] = static_cast<int64_t>(i);
    std::vector<py::ValuePtr> gnd;
    for (size_t qi = 0; qi < w.world.queries.size(); ++qi) {
      std::vector<int64_t> easy, hard;
      const auto& pos = w.world.positives[qi];
      for (size_t k = 0; k < pos.size(); ++k) (k == 0 ? easy : hard).push_back(pos[k]);
      auto arr = [](const std::vector<int64_t>& v) {
        return py::Value::Array(py::NdArray::FromInt64s({static_cast<int64_t>(v.size())}, v));
      };
      gnd.push_back(py::Value::Dict({{py::Value::Str("easy"), arr(easy)},
                                     {py::Value::Str("hard"), arr(hard)},
                                     {py::Value::Str("junk"), arr({})},
                                     {py::Value::Str("bbx"), py::Value::List({py::Value::Float(0), py::Value::Float(0),
                                                                             py::Value::Float(so.width),
                                                                             py::Value::Float(so.height)})}}));
    }
    auto stems = [](const std::vector<std::string>& v) {
      std::vector<py::ValuePtr> o;
      for (const auto& s : v) o.push_back(py::Value::Str(s.substr(0, s.size() - 4)));  // without ".jpg"
      return py::Value::List(o);
    };
    SavePickle(ds_dir / "gnd_standin.pkl", *py::Value::Dict({{py::Value::Str("gnd"), py::Value::List(gnd)},
                                                             {py::Value::Str("imlist"), stems(db_sorted)},
                                                             {py::Value::Str("qimlist"), stems(q_sorted)}}));
    d["adapter"] = "revisitop";
    d["db_images"] = "cache";
    d["q_images"] = "cache";
    d["ground_truth"]["gnd"] = "gnd_standin.pkl";
    d["ground_truth"]["protocol"] = gt_real && gt_real["protocol"] ? gt_real["protocol"].as<std::string>() : "medium";
  } else {  // ooi
    nlohmann::ordered_json a;
    a["format"] = "vprbench-ooi/1";
    a["coordinates"] = "image";
    a["objects"] = nlohmann::ordered_json::array();
    for (size_t q = 0; q < q_sorted.size(); ++q) {
      // The central half of the query image: the place-specific objects are there more often than the sky.
      nlohmann::ordered_json o;
      o["id"] = fmt::format("object-{}", q);
      o["image"] = q_sorted[q];
      o["box"] = {so.width / 4, so.height / 4, 3 * so.width / 4, 3 * so.height / 4};
      std::vector<int64_t> pos;
      for (size_t i = 0; i < w.world.queries.size(); ++i)
        if (w.world.queries[i].name == q_sorted[q]) pos = w.world.positives[i];
      o["positives"] = pos;
      a["objects"].push_back(o);
    }
    WriteFileAtomic(ds_dir / "ooi_annotations.json", a.dump(1) + "\n");
    WriteList(ds_dir / "db.txt", db_sorted);
    d["adapter"] = "ooi";
    d["db_images"] = "db.txt";
    d["ground_truth"]["annotations"] = "ooi_annotations.json";
  }
  const fs::path out = ds_dir / (name + ".yaml");
  YAML::Emitter e;
  e << d;
  WriteFileAtomic(out, std::string("# Written by vprbench run --stand-in: a synthetic stand-in, not the real dataset.\n") +
                           e.c_str() + "\n");
  return out;
}

}  // namespace vpr
