# The paper's numbers, transcribed from the LaTeX source as printed (schema: docs/report.md).
schema: "vprbench-paper-table/1"
id: "table11"
number: 11
supplementary: true
latex_label: "tab:hardVLAD_vs_softVLAD"
caption: "Using Different feature extractor on AmsterTime."
source: "revisit-anything-segvlad.tex"
layout: "rows = VLAD assignment (HardVLAD, SoftVLAD = NetVLAD soft assignment); columns = datasets; each cell R@1/R@5"
notes:
  - "SoftVLAD on Pitts30K R@1 is printed as 93 (no decimal)."
aliases:
  method: {vlad-hard: HardVLAD, vlad-soft: SoftVLAD}
metrics:
  R@1: {unit: percent, header: "R@1 (left of R@1/5)"}
  R@5: {unit: percent, header: "R@5 (right of R@1/5)"}
entries:
  - {method: HardVLAD, dataset: AmsterTime, metric: R@1, value: 58.9}
  - {method: HardVLAD, dataset: AmsterTime, metric: R@5, value: 79.3, mark: bold}
  - {method: HardVLAD, dataset: Pitts30K, metric: R@1, value: 93.2, mark: bold}
  - {method: HardVLAD, dataset: Pitts30K, metric: R@5, value: 96.8}
  - {method: SoftVLAD, dataset: AmsterTime, metric: R@1, value: 60.2, mark: bold}
  - {method: SoftVLAD, dataset: AmsterTime, metric: R@5, value: 78.8}
  - {method: SoftVLAD, dataset: Pitts30K, metric: R@1, value: 93}
  - {method: SoftVLAD, dataset: Pitts30K, metric: R@5, value: 96.9, mark: bold}
