# Supplementary figure (section 9.4): recall on 17Places against the localisation radius in frames (the
# positives of query i are reference frames i-r..i+r). The radius is a descriptor key, so the descriptors
# and search results are computed once and only the evaluation changes.
name: figure_17places_radius
description: Recall vs localisation radius on 17Places (supplementary figure)
datasets:
  - {dataset: 17places, paper: 17Places}
methods:
  - {name: SegVLAD}
  - {name: AnyLoc, regions: {source: global}}
sweep:
  dataset.ground_truth.window: [1, 2, 3, 5, 10, 15]
label: "{method} r={dataset.ground_truth.window}"
report:
  rows: dataset.ground_truth.window
  row_header: Radius (frames)
  group: method
  columns: [R@1, R@5, R@10]
  plots:
    - {kind: axis, x: dataset.ground_truth.window, recall_k: 1, name: r1_vs_radius}
    - {kind: axis, x: dataset.ground_truth.window, recall_k: 5, name: r5_vs_radius}
