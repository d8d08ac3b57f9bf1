# Paper figure 8: recall vs index storage and vs retrieval time per query for IoU psi 0.2 .. 1.0 on
# AmsterTime (the AmsterTime half of supplementary table 8), our curve beside the paper's points.
name: figure8_iou_storage_time
description: Recall vs storage / time under IoU filtering on AmsterTime (paper figure 8)
paper: results/paper/table8_iou_filtering.yaml
datasets:
  - {dataset: amstertime, paper: AmsterTime}
methods:
  - {name: SegVLAD}
sweep:
  iou_filter.psi: [0.2, 0.4, 0.6, 0.8, 1.0]
label: "SegVLAD psi={iou_filter.psi}"
report:
  rows: label
  row_header: Method
  group: none
  setting: "psi={iou_filter.psi}"
  columns: [R@1, R@5, storage, time]
  plots:
    - {kind: storage, along: iou_filter.psi, recall_k: 1, paper_points: AmsterTime, name: figure8_storage}
    - {kind: time, along: iou_filter.psi, recall_k: 1, paper_points: AmsterTime, name: figure8_time}
    - {kind: storage, along: iou_filter.psi, recall_k: 5, name: figure8_storage_r5}
