# The paper's numbers, transcribed from the LaTeX source as printed (schema: docs/report.md).
schema: "vprbench-paper-table/1"
id: "table6"
number: 6
supplementary: false
latex_label: "tab:recall_methods"
caption: "Recall@1/5 comparison between different methods for ranking images based on segment-level retrieval."
source: "revisit-anything-segvlad.tex"
layout: "rows = segment-to-image ranking methods; columns = datasets; each cell R@1/R@5"
notes:
  - "Printed method names: Max Seg, Max Sim, Ours (bold italic). Ours = similarity-weighted frequency ranking (paper section 3.4 / 5.3.2)."
aliases:
  method: {simw: Ours, similarity-weighted: Ours, maxseg: MaxSeg, maxsim: MaxSim}
metrics:
  R@1: {unit: percent, header: "R@1 (left of R@1/5)"}
  R@5: {unit: percent, header: "R@5 (right of R@1/5)"}
entries:
  - {method: MaxSeg, dataset: Baidu, metric: R@1, value: 78.5, mark: bold}
  - {method: MaxSeg, dataset: Baidu, metric: R@5, value: 93.9, mark: bold}
  - {method: MaxSeg, dataset: AmsterTime, metric: R@1, value: 53.9}
  - {method: MaxSeg, dataset: AmsterTime, metric: R@5, value: 70.4}
  - {method: MaxSim, dataset: Baidu, metric: R@1, value: 65.2}
  - {method: MaxSim, dataset: Baidu, metric: R@5, value: 92.7}
  - {method: MaxSim, dataset: AmsterTime, metric: R@1, value: 34.4}
  - {method: MaxSim, dataset: AmsterTime, metric: R@5, value: 62.4}
  - {method: Ours, dataset: Baidu, metric: R@1, value: 78.5, mark: bold}
  - {method: Ours, dataset: Baidu, metric: R@5, value: 93.8}
  - {method: Ours, dataset: AmsterTime, metric: R@1, value: 54.4, mark: bold}
  - {method: Ours, dataset: AmsterTime, metric: R@5, value: 76.3, mark: bold}
