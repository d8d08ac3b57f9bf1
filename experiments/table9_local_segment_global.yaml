# Paper supplementary table 9: local features (random patch features, as many per image as the dataset's
# average segments) vs segments (SegVLAD) vs global (AnyLoc) on Baidu and AmsterTime.
name: table9_local_segment_global
description: Local vs segment vs global (paper supplementary table 9)
paper: results/paper/table9_local_segment_global.yaml
datasets:
  - {dataset: baidu, paper: Baidu}
  - {dataset: amstertime, paper: AmsterTime}
methods:
  - {name: "Local (Pixel/Point)", regions: {source: local, count: auto, seed: 42}}
  - {name: "Segment (SegVLAD)"}
  - {name: "Global (AnyLoc)", regions: {source: global}}
report:
  rows: method
  group: dataset
  columns: [R@1, R@5]
