// `vprbench vocab build (--features FILE | --dataset NAME)... --out c_centers.pt`: a VLAD vocabulary by cosine
// k-means (aggregate/vocab_build.h; SPEC 1.3): `--map` applies the map-vocabulary sampling rule to a dataset's
// own database features; several sources make a domain vocabulary (with --every N per source).
#include <fmt/format.h>

#include <algorithm>
#include <memory>

#include "aggregate/vocab_build.h"
#include "commands.h"
#include "datasets/dataset.h"
#include "util/error.h"

namespace vpr::cli {

Command VocabCommand() {
  return {"vocab", "Build a VLAD vocabulary (cosine k-means) from DINO feature caches and write c_centers.pt",
          [](CLI::App& sub) -> std::function<int()> {
            struct Flags {
              std::vector<std::string> features, datasets;
              std::string data_root, backbone = "dinov2_vitg14";
              std::vector<int> every;
              bool map_rule = false;
              std::string out;
              VocabularyBuildOptions o;
            };
            auto f = std::make_shared<Flags>();
            sub.require_subcommand(1);
            CLI::App* b = sub.add_subcommand("build", "Fit the vocabulary and write it as a torch.save file");
            b->add_option("--features", f->features, "DINO feature cache(s) {dataset}_r_dino_{W}.h5 (database side)")
            ;
            b->add_option("--dataset", f->datasets,
                          "Dataset name(s) or descriptor(s): their database features and image lists (after --features)");
            b->add_option("--data-root", f->data_root, "Folder holding the datasets (default: $VPRBENCH_DATA)");
            b->add_option("--backbone", f->backbone, "Cache set of --dataset descriptors")->capture_default_str();
            b->add_option("--every", f->every,
                          "Use every N-th image of each source (one value for all, or one per source, in order)");
            b->add_flag("--map", f->map_rule,
                        "Map-vocabulary rule: > 2000 images -> a seeded 30% image sample and a [::2, ::2] subsample");
            b->add_option("--clusters", f->o.clusters, "Number of clusters C")->capture_default_str();
            b->add_option("--iterations", f->o.iterations, "k-means iterations")->capture_default_str();
            b->add_option("--max-samples", f->o.max_samples, "Seeded sample of at most this many rows (0 = all)")
                ->capture_default_str();
            b->add_option("--seed", f->o.seed, "Seed of the image sample, row sample and initial centres")
                ->capture_default_str();
            b->add_option("--threads", f->o.threads, "Worker threads (0 = automatic; the result does not depend on it)");
            b->add_option("--out", f->out, "Output c_centers.pt")->required();
            return [f] {
              std::vector<VocabularySource> sources;
              for (const auto& file : f->features) sources.push_back({file, {}, 1, f->map_rule});
              if (!f->datasets.empty()) {
                const DatasetContext ctx = MakeDatasetContext(f->data_root);
                for (const auto& name : f->datasets) {
                  const Dataset ds = LoadDataset(YAML::Node(name), ctx);
                  sources.push_back({ds.Caches(f->backbone).db_features, ds.db_images, 1, f->map_rule});
                }
              }
              if (sources.empty()) ThrowConfig("vocab build: give at least one --features file or --dataset");
              if (!f->every.empty() && f->every.size() != 1 && f->every.size() != sources.size())
                ThrowConfig("--every was given {} times for {} sources: give it once or once per source",
                            f->every.size(), sources.size());
              for (size_t i = 0; i < sources.size() && !f->every.empty(); ++i)
                sources[i].image_step = f->every[f->every.size() == 1 ? 0 : i];
              KMeansResult fit;
              const Vocabulary v = BuildVocabulary(sources, f->o, &fit);
              SaveVocabulary(v, f->out);
              int64_t smallest = fit.sizes.empty() ? 0 : *std::min_element(fit.sizes.begin(), fit.sizes.end());
              fmt::print("{}: [{}, {}] after {} iterations (smallest cluster {} rows)\n", f->out, v.num_clusters, v.dim,
                         fit.iterations, smallest);
              return 0;
            };
          }};
}

}  // namespace vpr::cli
