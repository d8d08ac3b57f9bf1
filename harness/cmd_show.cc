// `vprbench show RESULT.json --out DIR` (qualitative pictures of chosen queries) and
// `vprbench show --segments IMAGE --dataset DS --order 0..3 --out FILE` (a base segment and its SuperSegments);
// docs/pictures.md.
#include <fmt/format.h>

#include <memory>

#include "commands.h"
#include "util/error.h"
#include "util/strings.h"
#include "viz/draw.h"
#include "viz/segments_picture.h"
#include "viz/show.h"

namespace vpr::cli {

namespace {

struct ShowFlags {
  std::string result, out, queries, segments, order = "0..3", backbone = "dinov2_vitg14", dataset;
  int segment = -1;
  viz::ShowOptions show;
  viz::RecomputeOptions recompute;
};

int RunSegments(const ShowFlags& f) {
  if (f.dataset.empty()) ThrowConfig("show --segments needs --dataset NAME_OR_YAML (the dataset holding the image)");
  viz::SegmentsPictureOptions o;
  viz::ParseOrderRange(f.order, &o);
  o.segment = f.segment;
  o.tile_height = f.show.tile_height;
  const DatasetContext ctx = MakeDatasetContext(f.recompute.data_root, f.recompute.datasets_dir, f.recompute.vocab_root);
  const Dataset ds = EndsWith(f.dataset, ".yaml") || EndsWith(f.dataset, ".yml") ? LoadDatasetFile(f.dataset, ctx)
                                                                               : LoadDataset(YAML::Node(f.dataset), ctx);
  const viz::SegmentsPicture pic = viz::DatasetSegmentsPicture(ds, f.backbone, f.segments, o);
  const fs::path out = EndsWith(f.out, ".png") ? fs::path(f.out)
                                               : fs::path(f.out) / ("segments-" + fs::path(f.segments).stem().string() + ".png");
  viz::WritePng(out, pic.image);
  fmt::print("{}\n", out.string());
  return 0;
}

int RunShow(ShowFlags f) {
  if (!f.segments.empty()) return RunSegments(f);
  if (f.result.empty()) ThrowConfig("show: give a RESULT.json (or --segments IMAGE --dataset DS)");
  for (const auto& q : Split(f.queries, ','))
    if (!Trim(q).empty()) f.show.queries.push_back(ParseInt(Trim(q), "show --queries"));
  for (const auto& p : viz::WriteShowPictures(f.result, f.show, f.recompute, f.out)) fmt::print("{}\n", p.string());
  return 0;
}

}  // namespace

Command ShowCommand() {
  return {"show", "Qualitative pictures: a query, its top-K and the matched SuperSegments; or one image's SuperSegments",
          [](CLI::App& sub) -> std::function<int()> {
            auto f = std::make_shared<ShowFlags>();
            sub.add_option("result", f->result, "A result JSON written by `vprbench run`");
            sub.add_option("--out", f->out, "Output folder (with --segments: a .png file or a folder)")->required();
            sub.add_option("--queries", f->queries, "Comma-separated 0-based query indices, e.g. 3,17");
            sub.add_option("--best", f->show.best, "The N queries whose first positive ranks highest");
            sub.add_option("--worst", f->show.worst, "The N queries whose first positive ranks lowest (misses first)");
            sub.add_option("--disagree", f->show.disagree,
                           "Another result on the same dataset: the queries one gets right at R@1 and the other wrong");
            sub.add_option("--top", f->show.top_k, "Database images shown per query")->capture_default_str();
            sub.add_option("--pair-images", f->show.pair_images, "Top database images whose matched SuperSegments are drawn")
                ->capture_default_str();
            sub.add_option("--pairs", f->show.pairs, "Matched SuperSegment pairs drawn per database image")->capture_default_str();
            sub.add_option("--tile-height", f->show.tile_height, "Height of each image in the picture (pixels)")
                ->capture_default_str();
            sub.add_option("--segments", f->segments, "An image name (cache key): draw one base segment and its SuperSegments");
            sub.add_option("--order", f->order, "With --segments: the orders drawn, e.g. 0..3")->capture_default_str();
            sub.add_option("--segment", f->segment, "With --segments: the base segment (mask index; default: chosen)");
            sub.add_option("--backbone", f->backbone, "With --segments: whose masks cache")->capture_default_str();
            sub.add_option("--dataset", f->dataset,
                           "With --segments: dataset name or descriptor; with a result: use this descriptor instead of "
                           "the one the result records");
            sub.add_option("--data-root", f->recompute.data_root, "Data root (default: as the result ran, else $VPRBENCH_DATA)");
            sub.add_option("--datasets-dir", f->recompute.datasets_dir, "Folder of dataset descriptors");
            sub.add_option("--vocab-root", f->recompute.vocab_root, "Vocabulary root");
            sub.add_option("--work-dir", f->recompute.work_dir, "Artefacts to reuse (default: the work/ folder next to the result)");
            sub.add_option("--threads", f->recompute.threads, "Threads for recomputing the matches (0 = all cores)");
            return [f] {
              ShowFlags copy = *f;
              if (!copy.dataset.empty() && copy.segments.empty()) copy.recompute.dataset = copy.dataset;
              return RunShow(copy);
            };
          }};
}

}  // namespace vpr::cli
