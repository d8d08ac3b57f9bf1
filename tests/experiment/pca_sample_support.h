// The PCA training sample of SPEC 1.4 the slow way: every SuperSegment of every database image aggregated
// (DescribeRaw), the rows PcaSampleRows picks taken afterwards, and the PCA fitted on them. Tests hold the
// pipeline, which aggregates only the picked rows, to it bit for bit.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>

#include "aggregate/pca.h"
#include "describe/describer.h"
#include "describe/pca_sample.h"
#include "experiment/pipeline.h"
#include "io/caches.h"
#include "io/sklearn_pca.h"
#include "util/blas.h"

namespace vpr::test {

// The sampled matrix (float32) of SamplePcaTraining, with `n_samples` rows and the ratio used.
inline std::vector<float> FullPathPcaSample(const Dataset& ds, const PipelineConfig& cfg, const fs::path& vocabulary,
                                            int64_t* n_samples, double* ratio) {
  const CacheFiles& files = ds.caches.at(cfg.backbone);
  const MaskCache masks(files.db_masks);
  const FeatureCache features(files.db_features);
  const Vocabulary vocab = Vocabulary::Load(vocabulary);
  const GridMapping grid(ds.image_width, ds.image_height, ds.sam_width, ds.sam_height);
  DescribeOptions o = cfg.DescribeFor(false);
  o.iou_tables = false;
  const ImageDescriber d(o, grid, &vocab, nullptr, vocab.dim);
  int64_t total = 0;
  for (const auto& name : ds.db_images) total += static_cast<int64_t>(masks.CountMasks(name));
  *ratio = std::min(1.0, static_cast<double>(cfg.pca.max_samples) / static_cast<double>(total));
  std::vector<float> X;
  *n_samples = 0;
  for (size_t i = 0; i < ds.db_images.size() && *n_samples < cfg.pca.max_samples; ++i) {
    const ImageMasks m = masks.Read(ds.db_images[i], false, ds.sam_height, ds.sam_width);
    const FeatureGrid f = features.Read(ds.db_images[i], grid.grid_h(), grid.grid_w(), vocab.dim);
    const ImageDescription all = d.DescribeRaw(MasksInput(m, static_cast<int64_t>(i)), f, false);
    for (int s : PcaSampleRows(all.num_segments, *ratio, cfg.pca.fit.seed, i)) {
      const double* row = all.raw.data() + static_cast<size_t>(s) * d.raw_dim();
      X.insert(X.end(), row, row + d.raw_dim());
      ++*n_samples;
    }
  }
  return X;
}

// RunPipeline (one thread, fitting its PCA in `work`) and FitPca on FullPathPcaSample give the same PCA, bit for
// bit, sampled at a ratio below 1.
inline void ExpectPipelinePcaFromFullPath(const Dataset& ds, const PipelineConfig& cfg, const DatasetContext& ctx,
                                          const fs::path& work) {
  RunOptions ro;
  ro.threads = 1;
  ro.work_dir = work;
  ro.until = RunOptions::Until::kPca;
  RunPipeline(ds, cfg, ctx, ro);
  const CellArtefacts dirs = CellArtefactDirs(ds, cfg, ctx, work);
  const SklearnPca fast = LoadSklearnPca(dirs.pca / "pca.pkl");
  int64_t n = 0;
  double ratio = 1;
  const fs::path vocabulary = dirs.vocabulary.empty() ? ResolveDatasetPath(cfg.vocabulary, ds) : dirs.vocabulary;
  std::vector<float> X = FullPathPcaSample(ds, cfg, vocabulary, &n, &ratio);
  ASSERT_LT(ratio, 1.0) << "the test is about sampling below ratio 1";
  ASSERT_GT(n, cfg.pca.fit.n_components);
  PcaFitOptions fo = cfg.pca.fit;
  fo.threads = 1;
  const ScopedBlasThreads one(1);
  const SklearnPca full = FitPca(X.data(), n, static_cast<int64_t>(X.size()) / n, fo).ToSklearn();
  EXPECT_EQ(fast.n_samples, n);
  EXPECT_EQ(fast.mean, full.mean);
  EXPECT_EQ(fast.components, full.components);
  EXPECT_EQ(fast.explained_variance, full.explained_variance);
}

}  // namespace vpr::test
