// `vprbench synth --preset NAME --out DIR`: a seeded synthetic dataset in the original SegVLAD cache layout.
#include <fmt/format.h>

#include <memory>
#include <optional>

#include "commands.h"
#include "synth/synth.h"
#include "synth/variants.h"
#include "util/strings.h"

namespace vpr::cli {

Command SynthCommand() {
  return {"synth", "Write a seeded synthetic dataset (masks, features, vocabulary, ground truth) in the SegVLAD cache layout",
          [](CLI::App& sub) -> std::function<int()> {
            struct Flags {
              std::string preset = "tiny", out, name;
              std::optional<uint64_t> seed;
              std::optional<int> db, queries, dim, threads, without_positives;
              std::optional<double> masks_per_image;
              bool no_edge_cases = false, with_collinear = false, variants = false, no_images = false;
            };
            auto f = std::make_shared<Flags>();
            sub.add_option("--preset", f->preset, "Preset: " + Join(synth::SynthOptions::PresetNames(), ", "))
                ->capture_default_str();
            sub.add_option("--out", f->out, "Output folder (created; files of the layout are overwritten)")->required();
            sub.add_option("--seed", f->seed, "Random seed (default: the preset's, tiny 5, others 1); everything is a function of it");
            sub.add_option("--name", f->name, "Dataset name (file prefix; default synth<preset>)");
            sub.add_option("--db", f->db, "Number of database images");
            sub.add_option("--queries", f->queries, "Number of query images");
            sub.add_option("--queries-without-positives", f->without_positives,
                           "Queries of a place absent from the database (default: max(1, queries/30) if queries >= 5)");
            sub.add_option("--dim", f->dim, "Feature dimension D");
            sub.add_option("--masks-per-image", f->masks_per_image, "Target mean number of masks per image");
            sub.add_flag("--no-edge-cases", f->no_edge_cases, "Omit the 1/2/3/4-mask and duplicate-centroid images");
            sub.add_flag("--no-images", f->no_images,
                         "Do not write the false-colour JPEG renders of the views (images/db, images/queries)");
            sub.add_flag("--with-collinear", f->with_collinear,
                         "Add a database and a query image whose mask centroids are collinear (vertical stripes)");
            sub.add_flag("--variants", f->variants,
                         "Also write what the pipeline variants need: ooi_annotations.json + dataset_ooi.yaml (objects "
                         "of interest) and global_descriptors.h5 (precomputed global descriptors)");
            sub.add_option("--threads", f->threads, "Worker threads (0 = automatic; outputs do not depend on it)");
            return [f] {
              synth::SynthOptions o = synth::SynthOptions::Preset(f->preset);
              if (!f->name.empty()) o.name = f->name;
              if (f->seed) o.seed = *f->seed;
              if (f->db) o.db = *f->db;
              if (f->queries) o.queries = *f->queries;
              if (f->without_positives) o.queries_without_positives = *f->without_positives;
              if (f->dim) o.dim = *f->dim;
              if (f->masks_per_image) o.masks_per_image = *f->masks_per_image;
              if (f->no_edge_cases) o.edge_cases = false;
              if (f->with_collinear) o.with_collinear = true;
              if (f->no_images) o.images = false;
              if (f->threads) o.threads = *f->threads;
              o.Check();
              const synth::SynthSummary s = synth::WriteSynthDataset(o, f->out);
              if (f->variants) synth::WriteSynthVariantFiles(synth::BuildWorld(o), f->out);
              fmt::print("{}\n", s.paths.dataset_yaml.string());
              return 0;
            };
          }};
}

}  // namespace vpr::cli
