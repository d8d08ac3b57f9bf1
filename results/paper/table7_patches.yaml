# The paper's numbers, transcribed from the LaTeX source as printed (schema: docs/report.md).
schema: "vprbench-paper-table/1"
id: "table7"
number: 7
supplementary: false
latex_label: "tab:patch_vs_seg_exp"
caption: "0.9\\columnwidth"
source: "revisit-anything-segvlad.tex"
layout: "rows = square patch sizes (setting patch=WxH) and SegVLAD (SAM segments); columns NumSegDb, NumSegIm, R@1/5; AmsterTime at 256x256"
notes:
  - "The ~ characters in the source cells are alignment spaces, not approximations."
metrics:
  NumSegDb: {unit: count, header: "NumSegDb (segments in the database)"}
  NumSegIm: {unit: count, header: "NumSegIm (segments per image)"}
  R@1: {unit: percent, header: "R@1 (left of R@1/5)"}
  R@5: {unit: percent, header: "R@5 (right of R@1/5)"}
entries:
  - {method: Patch, dataset: AmsterTime, setting: "patch=16x16", metric: NumSegDb, value: 315136}
  - {method: Patch, dataset: AmsterTime, setting: "patch=16x16", metric: NumSegIm, value: 256}
  - {method: Patch, dataset: AmsterTime, setting: "patch=16x16", metric: R@1, value: 35.7}
  - {method: Patch, dataset: AmsterTime, setting: "patch=16x16", metric: R@5, value: 62.1}
  - {method: Patch, dataset: AmsterTime, setting: "patch=32x32", metric: NumSegDb, value: 78784}
  - {method: Patch, dataset: AmsterTime, setting: "patch=32x32", metric: NumSegIm, value: 64}
  - {method: Patch, dataset: AmsterTime, setting: "patch=32x32", metric: R@1, value: 45.9}
  - {method: Patch, dataset: AmsterTime, setting: "patch=32x32", metric: R@5, value: 72.5}
  - {method: Patch, dataset: AmsterTime, setting: "patch=64x64", metric: NumSegDb, value: 19696}
  - {method: Patch, dataset: AmsterTime, setting: "patch=64x64", metric: NumSegIm, value: 16}
  - {method: Patch, dataset: AmsterTime, setting: "patch=64x64", metric: R@1, value: 52.0}
  - {method: Patch, dataset: AmsterTime, setting: "patch=64x64", metric: R@5, value: 75.1}
  - {method: Patch, dataset: AmsterTime, setting: "patch=128x128", metric: NumSegDb, value: 4924}
  - {method: Patch, dataset: AmsterTime, setting: "patch=128x128", metric: NumSegIm, value: 4}
  - {method: Patch, dataset: AmsterTime, setting: "patch=128x128", metric: R@1, value: 53.5}
  - {method: Patch, dataset: AmsterTime, setting: "patch=128x128", metric: R@5, value: 65.6}
  - {method: SegVLAD, dataset: AmsterTime, metric: NumSegDb, value: 129637}
  - {method: SegVLAD, dataset: AmsterTime, metric: NumSegIm, value: 105}
  - {method: SegVLAD, dataset: AmsterTime, metric: R@1, value: 56.8, mark: bold}
  - {method: SegVLAD, dataset: AmsterTime, metric: R@5, value: 77.7, mark: bold}
