# Paper supplementary table 10: SAM vs FastSAM masks (cache files of another mask source) at two SAM
# resolutions on Baidu. The `fastsam` backbone entry of the descriptor names the FastSAM caches; the
# resolution is a descriptor key (dataset.sam_size).
name: table10_sam_fastsam
description: SAM vs FastSAM on Baidu (paper supplementary table 10)
paper: results/paper/table10_sam_fastsam.yaml
datasets:
  - {dataset: baidu, paper: Baidu}
methods:
  - {name: AnyLoc, regions: {source: global}, label: AnyLoc}
  - {name: "SegVLAD with SAM", label: "SegVLAD with SAM", setting: "resolution=240x320"}
  - {name: "SegVLAD with FastSAM", backbone: fastsam, label: "SegVLAD with FastSAM", setting: "resolution=240x320"}
report:
  rows: label
  group: none
  columns: [R@1, R@5]
