# Quickstart (`make demo`): SegVLAD SuperSegments of order 0-3 against the AnyLoc global VLAD on Pitts30K.
# `make demo` runs it on the Pitts30K stand-in world (`--stand-in`: a seeded synthetic world read through the
# same VG-style radius ground truth); with the real caches under --data-root it runs on Pitts30K itself.
name: quickstart
description: SegVLAD orders 0-3 vs AnyLoc global VLAD
datasets:
  - {dataset: pitts30k, paper: Pitts30K}
base:
  vocabulary: domain
  ranking: {top_k: 25}            # Recall@K curves up to K = 25
  eval: {recall_at: [1, 5, 10]}
methods:
  - name: SegVLAD
sweep:
  regions.order: [0, 1, 2, 3]
include:
  - label: AnyLoc global VLAD
    regions.source: global
label: "{method} o{regions.order}"
tolerance: 0.0                    # deterministic: any drop fails the gate
report:
  rows: label
  group: dataset
  columns: [R@1, R@5, R@10, db_segments, storage, time]
  plots:
    - {kind: storage, recall_k: 1}
    - {kind: time, recall_k: 1}
    - {kind: axis, x: regions.order, recall_k: 1}
    - {kind: recall_at_k, max_k: 25}
