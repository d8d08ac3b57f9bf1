# The paper's numbers, transcribed from the LaTeX source as printed (schema: docs/report.md).
schema: "vprbench-paper-table/1"
id: "table4"
number: 4
supplementary: false
latex_label: "tab:ooi_table"
caption: "Recall@1 results for various approaches on Object-Instance Retrieval Task"
source: "revisit-anything-segvlad.tex"
layout: "one row of R@1 values; columns = methods"
notes:
  - "Dataset Baidu-OOI: 220 object-of-interest queries against the Baidu Mall query images as the database (paper section 5.2)."
  - "SegVLAD NoNbrAgg = SegVLAD without neighbourhood aggregation (order 0)."
metrics:
  R@1: {unit: percent, header: "R@1"}
entries:
  - {method: SegVLAD NoNbrAgg, dataset: Baidu-OOI, metric: R@1, value: 64.1}
  - {method: SegVLAD, dataset: Baidu-OOI, metric: R@1, value: 92.7, mark: bold}
  - {method: Segment-to-Global, dataset: Baidu-OOI, metric: R@1, value: 30.0}
  - {method: Global-to-Global, dataset: Baidu-OOI, metric: R@1, value: 86.4}
