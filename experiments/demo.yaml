# `make demo`: SegVLAD (SuperSegments of order 0-3) against the AnyLoc global VLAD on the synthetic `tiny`
# world written by `vprbench synth --preset tiny` (places made of objects that repeat across places, so that
# whole-image matching is confused while segments still match).
name: demo
description: SegVLAD orders 0-3 vs AnyLoc global VLAD on synthetic data
dataset: dataset.yaml          # relative: beside this file, else under the data root (--data-root)
pipeline:
  vocabulary: domain
  pca: {components: 32}        # the tiny world has D = 64, C*D = 2048
  eval: {recall_at: [1, 5, 10]}
variants:
  - label: AnyLoc global VLAD
    regions: {source: global, order: 0}
    pca: {enabled: false}
  - label: SegVLAD o0
    regions: {order: 0}
  - label: SegVLAD o1
    regions: {order: 1}
  - label: SegVLAD o2
    regions: {order: 2}
  - label: SegVLAD o3
    regions: {order: 3}
  - label: SegVLAD o3 no PCA
    regions: {order: 3}
    pca: {enabled: false}
