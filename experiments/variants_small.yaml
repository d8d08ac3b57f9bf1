# Every region source, aggregation and ranking method of issue 6 in one run, on the synthetic `small` world:
#   vprbench synth --preset small --variants --out DATA
#   vprbench run experiments/variants_small.yaml --data-root DATA
# The dataset is the world's object-of-interest descriptor (dataset_ooi.yaml: database = the database images,
# one query per annotated object, over the same caches), so that table 4's object queries run beside the
# other sources: cells without `regions.source: object` use the whole query image holding each object.
name: variants_small
description: region sources x aggregations x ranking methods on synthetic data (issue 6)
dataset: dataset_ooi.yaml       # beside this file, else under the data root (--data-root)
pipeline:
  vocabulary: domain
  pca: {components: 128}        # small world: D = 128, C*D = 4096, ~3,500 database segments
  eval: {recall_at: [1, 5, 10]}
variants:
  # ranking methods (table 6) on SegVLAD order 3
  - label: SegVLAD o3 simw
  - label: SegVLAD o3 maxseg
    ranking: {method: maxseg}
  - label: SegVLAD o3 count
    ranking: {method: count}
  - label: SegVLAD o3 maxsim
    ranking: {method: maxsim}
  - label: SegVLAD o0
    regions: {order: 0}
  # region sources
  - label: patches P32
    regions: {source: patches, patch_size: 32}
  - label: patches P64
    regions: {source: patches, patch_size: 64}
  - label: local auto
    regions: {source: local}
  - label: global (AnyLoc, Global-to-Global)
    regions: {source: global}
  - label: object SegVLAD o3
    regions: {source: object}
  - label: object SegVLAD o0
    regions: {source: object, order: 0}
  - label: object Segment-to-Global
    regions: {source: object, order: 0, object_query: segment-to-global}
    pca: false
  - label: precomputed (synth-gap)
    regions: {source: precomputed, descriptors: global_descriptors.h5}
  # aggregations (order 1, no PCA: pooled descriptors are D = 128)
  - label: vlad-hard o1
    regions: {order: 1}
  - label: vlad-soft o1 T=10
    regions: {order: 1}
    aggregation: vlad-soft
    aggregation_options: {temperature: 10}
  - label: sap o1
    regions: {order: 1}
    aggregation: sap
    pca: false
  - label: sap o1 nearest grid
    regions: {order: 1}
    aggregation: sap
    aggregation_options: {nearest_grid: true}
    pca: false
  - label: sap-mask o1
    regions: {order: 1}
    aggregation: sap-mask
    pca: false
  - label: gem o1 p=3
    regions: {order: 1}
    aggregation: gem
    pca: false
  - label: gap (global)
    regions: {source: global}
    aggregation: gap
  # IoU filtering of database SuperSegments (paper 5.5)
  - label: SegVLAD o3 IoU psi=0.6
    iou_filter: {psi: 0.6}
