# The paper's numbers, transcribed from the LaTeX source as printed (schema: docs/report.md).
schema: "vprbench-paper-table/1"
id: "table5"
number: 5
supplementary: false
latex_label: "tab:recall_at_order"
caption: "Recall@1/5 comparison between different methods for ranking images based on segment-level retrieval."
source: "revisit-anything-segvlad.tex"
layout: "rows = neighbourhood order 0..3 (setting order=N); columns = aggregation (SegVLAD = hard VLAD, SAP = segment average pooling); each cell R@1/R@5; dataset Baidu Mall"
notes:
  - "SAP upsamples features to the SAM mask resolution (paper section 5.3.1)."
aliases:
  method: {vlad-hard: SegVLAD, sap: SAP}
metrics:
  R@1: {unit: percent, header: "R@1 (left of R@1/5)"}
  R@5: {unit: percent, header: "R@5 (right of R@1/5)"}
entries:
  - {method: SegVLAD, dataset: Baidu, setting: "order=0", metric: R@1, value: 73.1}
  - {method: SegVLAD, dataset: Baidu, setting: "order=0", metric: R@5, value: 89.9}
  - {method: SAP, dataset: Baidu, setting: "order=0", metric: R@1, value: 74.6, mark: bold}
  - {method: SAP, dataset: Baidu, setting: "order=0", metric: R@5, value: 91.1, mark: bold}
  - {method: SegVLAD, dataset: Baidu, setting: "order=1", metric: R@1, value: 77.4}
  - {method: SegVLAD, dataset: Baidu, setting: "order=1", metric: R@5, value: 91.7}
  - {method: SAP, dataset: Baidu, setting: "order=1", metric: R@1, value: 65.6}
  - {method: SAP, dataset: Baidu, setting: "order=1", metric: R@5, value: 87.2}
  - {method: SegVLAD, dataset: Baidu, setting: "order=2", metric: R@1, value: 76.3}
  - {method: SegVLAD, dataset: Baidu, setting: "order=2", metric: R@5, value: 92.4}
  - {method: SAP, dataset: Baidu, setting: "order=2", metric: R@1, value: 53.2}
  - {method: SAP, dataset: Baidu, setting: "order=2", metric: R@5, value: 81.3}
  - {method: SegVLAD, dataset: Baidu, setting: "order=3", metric: R@1, value: 77.7, mark: bold}
  - {method: SegVLAD, dataset: Baidu, setting: "order=3", metric: R@5, value: 92.6, mark: bold}
  - {method: SAP, dataset: Baidu, setting: "order=3", metric: R@1, value: 49.8}
  - {method: SAP, dataset: Baidu, setting: "order=3", metric: R@5, value: 78.0}
