# The paper's numbers, transcribed from the LaTeX source as printed (schema: docs/report.md).
schema: "vprbench-paper-table/1"
id: "table9"
number: 9
supplementary: true
latex_label: "tab:local"
caption: "Comparing R@1/5 and segmentation inference time on the Baidu dataset using different segmentation methods: SAM vs FastSAM."
source: "revisit-anything-segvlad.tex"
layout: "rows = retrieval scope (local features, SegVLAD segments, AnyLoc global); columns = datasets; each cell R@1/R@5"
notes:
  - "All use AnyLoc's DINOv2 encoder. Local: S features sampled uniformly at random per image, S = 130 (Baidu) and 100 (AmsterTime), supplementary section 9.1."
metrics:
  R@1: {unit: percent, header: "R@1 (left of R@1/5)"}
  R@5: {unit: percent, header: "R@5 (right of R@1/5)"}
entries:
  - {method: Local (Pixel/Point), dataset: Baidu, metric: R@1, value: 69.1}
  - {method: Local (Pixel/Point), dataset: Baidu, metric: R@5, value: 88.2}
  - {method: Local (Pixel/Point), dataset: AmsterTime, metric: R@1, value: 42.2}
  - {method: Local (Pixel/Point), dataset: AmsterTime, metric: R@5, value: 66.1}
  - {method: Segment (SegVLAD), dataset: Baidu, metric: R@1, value: 78.5, mark: bold}
  - {method: Segment (SegVLAD), dataset: Baidu, metric: R@5, value: 93.8, mark: bold}
  - {method: Segment (SegVLAD), dataset: AmsterTime, metric: R@1, value: 56.8, mark: bold}
  - {method: Segment (SegVLAD), dataset: AmsterTime, metric: R@5, value: 77.7, mark: bold}
  - {method: Global (AnyLoc), dataset: Baidu, metric: R@1, value: 75.2}
  - {method: Global (AnyLoc), dataset: Baidu, metric: R@5, value: 87.6}
  - {method: Global (AnyLoc), dataset: AmsterTime, metric: R@1, value: 50.3}
  - {method: Global (AnyLoc), dataset: AmsterTime, metric: R@5, value: 73.0}
