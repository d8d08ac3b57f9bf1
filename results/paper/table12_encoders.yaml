# The paper's numbers, transcribed from the LaTeX source as printed (schema: docs/report.md).
schema: "vprbench-paper-table/1"
id: "table12"
number: 12
supplementary: true
latex_label: "tab:encoder_swap_diff"
caption: "Recall vs localization radius (in terms of frame separation) for 17 Places."
source: "revisit-anything-segvlad.tex"
layout: "rows = RADIO, SegVLAD on RADIOv2, AnyLoc, SegVLAD on DINOv2 (setting backbone=RADIOv2|DINOv2 for the two SegVLAD rows); columns Backbone, #Params, R@1/5; dataset AmsterTime"
notes:
  - "#Params is printed as 0.6B / 1.1B (value in parameters, printed kept)."
  - "The RADIOv2 SegVLAD values are printed in italics; the DINOv2 SegVLAD values in bold."
metrics:
  Backbone: {unit: text, header: "Backbone"}
  Params: {unit: count, header: "#Params"}
  R@1: {unit: percent, header: "R@1 (left of R@1/5)"}
  R@5: {unit: percent, header: "R@5 (right of R@1/5)"}
entries:
  - {method: RADIO, dataset: AmsterTime, metric: Backbone, text: RADIOv2 ViT-H/16}
  - {method: RADIO, dataset: AmsterTime, metric: Params, value: 600000000, printed: "0.6B"}
  - {method: RADIO, dataset: AmsterTime, metric: R@1, value: 47.8}
  - {method: RADIO, dataset: AmsterTime, metric: R@5, value: 72.1}
  - {method: SegVLAD, dataset: AmsterTime, setting: "backbone=RADIOv2", metric: Backbone, text: RADIOv2 ViT-H/16}
  - {method: SegVLAD, dataset: AmsterTime, setting: "backbone=RADIOv2", metric: Params, value: 600000000, printed: "0.6B"}
  - {method: SegVLAD, dataset: AmsterTime, setting: "backbone=RADIOv2", metric: R@1, value: 52.9, mark: italic}
  - {method: SegVLAD, dataset: AmsterTime, setting: "backbone=RADIOv2", metric: R@5, value: 74.9, mark: italic}
  - {method: AnyLoc, dataset: AmsterTime, metric: Backbone, text: DINOv2 ViT-G/14}
  - {method: AnyLoc, dataset: AmsterTime, metric: Params, value: 1100000000, printed: "1.1B"}
  - {method: AnyLoc, dataset: AmsterTime, metric: R@1, value: 50.3}
  - {method: AnyLoc, dataset: AmsterTime, metric: R@5, value: 73.0}
  - {method: SegVLAD, dataset: AmsterTime, setting: "backbone=DINOv2", metric: Backbone, text: DINOv2 ViT-G/14}
  - {method: SegVLAD, dataset: AmsterTime, setting: "backbone=DINOv2", metric: Params, value: 1100000000, printed: "1.1B"}
  - {method: SegVLAD, dataset: AmsterTime, setting: "backbone=DINOv2", metric: R@1, value: 56.8, mark: bold}
  - {method: SegVLAD, dataset: AmsterTime, setting: "backbone=DINOv2", metric: R@5, value: 77.7, mark: bold}
