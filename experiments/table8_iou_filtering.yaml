# Paper supplementary table 8 (and figure 8): IoU filtering of database SuperSegments (section 5.5) with
# psi = 0.2 .. 1.0 on AmsterTime and Pitts30K: database size, R@1/R@5, index storage and retrieval time per
# query. The descriptors do not depend on psi (database-side filter), so they are computed once per dataset.
name: table8_iou_filtering
description: Storage and time vs IoU psi (paper supplementary table 8, figure 8)
paper: results/paper/table8_iou_filtering.yaml
datasets:
  - {dataset: amstertime, paper: AmsterTime}
  - {dataset: pitts30k, paper: Pitts30K}
methods:
  - {name: SegVLAD}
sweep:
  iou_filter.psi: [0.2, 0.4, 0.6, 0.8, 1.0]
label: "SegVLAD psi={iou_filter.psi}"
limitations:
  - "the SALAD row needs its global descriptors (regions.source: precomputed): not listed yet"
report:
  rows: label
  row_header: Method
  group: dataset
  setting: "psi={iou_filter.psi}"
  columns:
    - {column: "db_segments:int=N_db", paper: N_db}
    - R@1
    - R@5
    - {column: "storage:GiB3=Storage (GiB)", paper: Storage}
    - {column: "time:ms2=Time (ms)", paper: Time}
  plots:
    - {kind: storage, along: iou_filter.psi, recall_k: 1, paper_points: AmsterTime}
    - {kind: time, along: iou_filter.psi, recall_k: 1, paper_points: AmsterTime}
