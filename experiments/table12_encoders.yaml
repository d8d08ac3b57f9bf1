# Paper supplementary table 12: the encoder swapped (RADIOv2 features instead of DINOv2) on AmsterTime. The
# `radio_v2` backbone entry of the descriptor names the RADIOv2 feature caches.
name: table12_encoders
description: RADIOv2 vs DINOv2 (paper supplementary table 12)
paper: results/paper/table12_encoders.yaml
datasets:
  - {dataset: amstertime, paper: AmsterTime}
methods:
  - {name: SegVLAD, backbone: radio_v2, paper: RADIO, label: "SegVLAD (RADIOv2)", setting: "backbone=RADIOv2"}
  - {name: SegVLAD-DINOv2, paper: SegVLAD, label: "SegVLAD (DINOv2)", setting: "backbone=DINOv2"}
  - {name: AnyLoc, regions: {source: global}, label: "AnyLoc (DINOv2)", setting: "backbone=DINOv2"}
report:
  rows: label
  group: none
  columns: [R@1, R@5]
