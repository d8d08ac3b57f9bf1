# The paper's numbers, transcribed from the LaTeX source as printed (schema: docs/report.md).
schema: "vprbench-paper-table/1"
id: "table10"
number: 10
supplementary: true
latex_label: "tab:result_table_Fast"
caption: "Comparing R@1/5 and segmentation inference time on the Baidu dataset using different segmentation methods: SAM vs FastSAM."
source: "revisit-anything-segvlad.tex"
layout: "rows = AnyLoc, SegVLAD with SAM, SegVLAD with FastSAM at two resolutions (setting resolution=HxW); columns Scope, Backbone, Seg. Time (s), Resolution, R@1/5; dataset Baidu Mall"
notes:
  - "Resolution is printed as HxW ($\\times$); AnyLoc prints - for Seg. Time and Resolution (value null)."
  - "All three SegVLAD rows are printed in bold."
metrics:
  Scope: {unit: text, header: "Scope"}
  Backbone: {unit: text, header: "Backbone"}
  SegTime: {unit: s, header: "Seg. Time (s)"}
  Resolution: {unit: text, header: "Resolution (H x W)"}
  R@1: {unit: percent, header: "R@1 (left of R@1/5)"}
  R@5: {unit: percent, header: "R@5 (right of R@1/5)"}
entries:
  - {method: AnyLoc, dataset: Baidu, metric: Scope, text: Global}
  - {method: AnyLoc, dataset: Baidu, metric: Backbone, text: DINOv2}
  - {method: AnyLoc, dataset: Baidu, metric: SegTime, value: null, printed: "-"}
  - {method: AnyLoc, dataset: Baidu, metric: Resolution, value: null, printed: "-"}
  - {method: AnyLoc, dataset: Baidu, metric: R@1, value: 75.2}
  - {method: AnyLoc, dataset: Baidu, metric: R@5, value: 87.6}
  - {method: SegVLAD with SAM, dataset: Baidu, metric: Scope, text: Segment}
  - {method: SegVLAD with SAM, dataset: Baidu, metric: Backbone, text: DINOv2}
  - {method: SegVLAD with SAM, dataset: Baidu, metric: SegTime, value: 3.5}
  - {method: SegVLAD with SAM, dataset: Baidu, metric: Resolution, text: "240x320"}
  - {method: SegVLAD with SAM, dataset: Baidu, metric: R@1, value: 78.5, mark: bold}
  - {method: SegVLAD with SAM, dataset: Baidu, metric: R@5, value: 93.8, mark: bold}
  - {method: SegVLAD with FastSAM, dataset: Baidu, setting: "resolution=240x320", metric: Scope, text: Segment}
  - {method: SegVLAD with FastSAM, dataset: Baidu, setting: "resolution=240x320", metric: Backbone, text: DINOv2}
  - {method: SegVLAD with FastSAM, dataset: Baidu, setting: "resolution=240x320", metric: SegTime, value: 0.28}
  - {method: SegVLAD with FastSAM, dataset: Baidu, setting: "resolution=240x320", metric: Resolution, text: "240x320"}
  - {method: SegVLAD with FastSAM, dataset: Baidu, setting: "resolution=240x320", metric: R@1, value: 76.2, mark: bold}
  - {method: SegVLAD with FastSAM, dataset: Baidu, setting: "resolution=240x320", metric: R@5, value: 91.9, mark: bold}
  - {method: SegVLAD with FastSAM, dataset: Baidu, setting: "resolution=480x640", metric: Scope, text: Segment}
  - {method: SegVLAD with FastSAM, dataset: Baidu, setting: "resolution=480x640", metric: Backbone, text: DINOv2}
  - {method: SegVLAD with FastSAM, dataset: Baidu, setting: "resolution=480x640", metric: SegTime, value: 0.32}
  - {method: SegVLAD with FastSAM, dataset: Baidu, setting: "resolution=480x640", metric: Resolution, text: "480x640"}
  - {method: SegVLAD with FastSAM, dataset: Baidu, setting: "resolution=480x640", metric: R@1, value: 77.5, mark: bold}
  - {method: SegVLAD with FastSAM, dataset: Baidu, setting: "resolution=480x640", metric: R@5, value: 93.6, mark: bold}
