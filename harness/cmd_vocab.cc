// `vprbench vocab build --features FILE... --out c_centers.pt`: a VLAD vocabulary by cosine k-means
// (aggregate/vocab_build.h; SPEC 1.3): `--map` applies the map-vocabulary sampling rule to a dataset's own
// database features; several --features files make a domain vocabulary (with --every N per file).
#include <fmt/format.h>

#include <algorithm>
#include <memory>

#include "aggregate/vocab_build.h"
#include "commands.h"
#include "util/error.h"

namespace vpr::cli {

Command VocabCommand() {
  return {"vocab", "Build a VLAD vocabulary (cosine k-means) from DINO feature caches and write c_centers.pt",
          [](CLI::App& sub) -> std::function<int()> {
            struct Flags {
              std::vector<std::string> features;
              std::vector<int> every;
              bool map_rule = false;
              std::string out;
              VocabularyBuildOptions o;
            };
            auto f = std::make_shared<Flags>();
            sub.require_subcommand(1);
            CLI::App* b = sub.add_subcommand("build", "Fit the vocabulary and write it as a torch.save file");
            b->add_option("--features", f->features, "DINO feature cache(s) {dataset}_r_dino_{W}.h5 (database side)")
                ->required();
            b->add_option("--every", f->every,
                          "Use every N-th image of each --features file (one value for all, or one per file)");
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
              if (!f->every.empty() && f->every.size() != 1 && f->every.size() != f->features.size())
                ThrowConfig("--every was given {} times for {} --features files: give it once or once per file",
                            f->every.size(), f->features.size());
              std::vector<VocabularySource> sources;
              for (size_t i = 0; i < f->features.size(); ++i) {
                VocabularySource s;
                s.features = f->features[i];
                s.image_step = f->every.empty() ? 1 : f->every[f->every.size() == 1 ? 0 : i];
                s.map_rule = f->map_rule;
                sources.push_back(std::move(s));
              }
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
