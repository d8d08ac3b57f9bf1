// `vprbench datasets list` and `vprbench datasets check NAME` (SPEC section 3, docs/adding-a-dataset.md).
#include <cstdio>
#include <memory>

#include "commands.h"
#include "datasets/check.h"
#include "datasets/dataset.h"
#include "util/strings.h"
#include "viz/image_check.h"

namespace vpr::cli {
namespace {

struct DatasetsArgs {
  std::string data_root, datasets_dir, vocab_root;
  bool adapters = false;
  std::string name;
  std::vector<std::string> backbones;
  bool deep = false, images = false;
};

void AddContextOptions(CLI::App* app, DatasetsArgs& a) {
  app->add_option("--data-root", a.data_root, "Folder holding the datasets (default: $VPRBENCH_DATA)");
  app->add_option("--datasets-dir", a.datasets_dir,
                  "Folder of dataset descriptors (default: $VPRBENCH_DATASETS, else the source tree's datasets/)");
  app->add_option("--vocab-root", a.vocab_root,
                  "Folder of NAME/c_centers.pt vocabularies (default: $VPRBENCH_VOCAB_ROOT, else "
                  "<data root>/cache/vocabulary/dinov2_vitg14/l31_value_c32)");
}

int List(const DatasetsArgs& a) {
  const DatasetContext ctx = MakeDatasetContext(a.data_root, a.datasets_dir, a.vocab_root);
  if (a.adapters) {
    for (const auto& [name, summary] : KnownAdapters()) std::printf("%-13s %s\n", name.c_str(), summary.c_str());
    return 0;
  }
  std::printf("descriptors: %s\ndata root:   %s\n\n", ctx.descriptors_dir.c_str(),
              ctx.data_root.empty() ? "(not set: --data-root or $VPRBENCH_DATA)" : ctx.data_root.c_str());
  std::printf("%-15s %-12s %-7s %7s %7s  %-34s %s\n", "NAME", "ADAPTER", "FOUND", "DB", "QUERIES", "CACHES", "STATUS");
  for (const auto& name : KnownDatasets(ctx)) {
    const ProbeResult p = ProbeDataset(name, ctx);
    const std::string caches = p.backbones_complete.empty() ? "-" : Join(p.backbones_complete, ",");
    std::printf("%-15s %-12s %-7s %7s %7s  %-34s %s\n", p.name.c_str(), p.adapter.c_str(), p.found ? "yes" : "no",
                p.found ? std::to_string(p.num_db).c_str() : "-", p.found ? std::to_string(p.num_q).c_str() : "-",
                caches.c_str(), p.status.c_str());
  }
  return 0;
}

int Check(const DatasetsArgs& a) {
  const DatasetContext ctx = MakeDatasetContext(a.data_root, a.datasets_dir, a.vocab_root);
  CheckOptions o;
  o.backbones = a.backbones;
  o.deep = a.deep;
  CheckReport r = CheckDataset(YAML::Node(a.name), ctx, o);
  if (a.images && r.loaded) {
    const Dataset ds = LoadDataset(YAML::Node(a.name), ctx);
    for (auto& issue : viz::CheckImageFiles(ds, o.max_listed)) r.issues.push_back(std::move(issue));
  }
  std::fputs(r.Text().c_str(), stdout);
  return r.ok() ? 0 : 1;
}

}  // namespace

Command DatasetsCommand() {
  return {"datasets", "List the known datasets and check one (images, caches, ground truth)",
          [](CLI::App& sub) -> std::function<int()> {
            auto a = std::make_shared<DatasetsArgs>();
            sub.require_subcommand(1);
            CLI::App* list = sub.add_subcommand("list", "Every known dataset and whether its files are under the data root");
            AddContextOptions(list, *a);
            list->add_flag("--adapters", a->adapters, "List the ground-truth adapters instead");
            CLI::App* check = sub.add_subcommand(
                "check", "Validate a dataset: counts, image files, caches, ground truth, vocabularies (exit 1 on errors)");
            AddContextOptions(check, *a);
            check->add_option("name", a->name, "Dataset name or alias, or a descriptor .yaml")->required();
            check->add_option("--backbone", a->backbones,
                              "Backbone whose caches must be complete (repeatable; default: report every backbone)");
            check->add_flag("--deep", a->deep, "Check the mask size and feature shape of every image");
            check->add_flag("--images", a->images,
                            "Decode every listed image file (db_dir / q_dir) and check its size against image_size");
            return [a, list, check]() -> int {
              if (list->parsed()) return List(*a);
              if (check->parsed()) return Check(*a);
              return 1;
            };
          }};
}

}  // namespace vpr::cli
