# Paper supplementary table 10: SAM vs FastSAM masks (cache files of another mask source) at two SAM
# resolutions on Baidu. The `fastsam` backbone entry of the descriptor names the FastSAM caches; the
# resolution is the dataset's sam_size, or the backbone's own (`caches.fastsam_480.sam_size: [640, 480]`).
name: table10_sam_fastsam
description: SAM vs FastSAM on Baidu (paper supplementary table 10)
paper: results/paper/table10_sam_fastsam.yaml
datasets:
  - {dataset: baidu, paper: Baidu}
methods:
  - {name: AnyLoc, regions: {source: global}, label: AnyLoc}
  - {name: "SegVLAD with SAM", label: "SegVLAD with SAM", setting: "resolution=240x320"}
  - {name: "SegVLAD with FastSAM", backbone: fastsam, label: "SegVLAD with FastSAM", setting: "resolution=240x320"}
  # The second FastSAM row: masks at 480x640 (the `fastsam_480` caches name their own sam_size).
  - {name: "SegVLAD with FastSAM 480x640", paper: "SegVLAD with FastSAM", backbone: fastsam_480, label: "SegVLAD with FastSAM 480x640", setting: "resolution=480x640"}
report:
  rows: label
  group: none
  columns: [R@1, R@5]
