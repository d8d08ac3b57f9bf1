# The paper's numbers, transcribed from the LaTeX source as printed (schema: docs/report.md).
schema: "vprbench-paper-table/1"
id: "table3"
number: 3
supplementary: false
latex_label: "tab:result_table_2"
caption: "Recall@1/5 benchmark comparison on 'out-of-distribution' datasets."
source: "revisit-anything-segvlad.tex"
layout: "rows = methods; columns = datasets; each cell prints R@1/R@5"
notes:
  - "Baidu = Baidu Mall."
  - "The 17Places cell of SegVLAD-FineT (D) is printed as \\textbf{95.3/}97.8: only R@1 is bold."
  - "mark: best bold, second best underlined."
metrics:
  R@1: {unit: percent, header: "R@1 (left of R@1/5)"}
  R@5: {unit: percent, header: "R@5 (right of R@1/5)"}
entries:
  - {method: CosPlace, dataset: Baidu, metric: R@1, value: 41.6}
  - {method: CosPlace, dataset: Baidu, metric: R@5, value: 55.0}
  - {method: CosPlace, dataset: AmsterTime, metric: R@1, value: 47.7}
  - {method: CosPlace, dataset: AmsterTime, metric: R@5, value: 69.8}
  - {method: CosPlace, dataset: InsideOut, metric: R@1, value: 0.2}
  - {method: CosPlace, dataset: InsideOut, metric: R@5, value: 2.0}
  - {method: CosPlace, dataset: "17Places", metric: R@1, value: 81.3}
  - {method: CosPlace, dataset: "17Places", metric: R@5, value: 88.2}
  - {method: CosPlace, dataset: VPAir, metric: R@1, value: 4.6}
  - {method: CosPlace, dataset: VPAir, metric: R@5, value: 13.7}
  - {method: MixVPR, dataset: Baidu, metric: R@1, value: 64.4}
  - {method: MixVPR, dataset: Baidu, metric: R@5, value: 80.3}
  - {method: MixVPR, dataset: AmsterTime, metric: R@1, value: 40.2}
  - {method: MixVPR, dataset: AmsterTime, metric: R@5, value: 59.1}
  - {method: MixVPR, dataset: InsideOut, metric: R@1, value: 0.0}
  - {method: MixVPR, dataset: InsideOut, metric: R@5, value: 1.8}
  - {method: MixVPR, dataset: "17Places", metric: R@1, value: 85.2}
  - {method: MixVPR, dataset: "17Places", metric: R@5, value: 90.1}
  - {method: MixVPR, dataset: VPAir, metric: R@1, value: 6.8}
  - {method: MixVPR, dataset: VPAir, metric: R@5, value: 16.1}
  - {method: EigenPlaces, dataset: Baidu, metric: R@1, value: 56.5}
  - {method: EigenPlaces, dataset: Baidu, metric: R@5, value: 72.8}
  - {method: EigenPlaces, dataset: AmsterTime, metric: R@1, value: 48.9}
  - {method: EigenPlaces, dataset: AmsterTime, metric: R@5, value: 69.5}
  - {method: EigenPlaces, dataset: InsideOut, metric: R@1, value: 0.4}
  - {method: EigenPlaces, dataset: InsideOut, metric: R@5, value: 1.4}
  - {method: EigenPlaces, dataset: "17Places", metric: R@1, value: 83.0}
  - {method: EigenPlaces, dataset: "17Places", metric: R@5, value: 90.1}
  - {method: EigenPlaces, dataset: VPAir, metric: R@1, value: 6.5}
  - {method: EigenPlaces, dataset: VPAir, metric: R@5, value: 17.9}
  - {method: AnyLoc, dataset: Baidu, metric: R@1, value: 75.2}
  - {method: AnyLoc, dataset: Baidu, metric: R@5, value: 87.6}
  - {method: AnyLoc, dataset: AmsterTime, metric: R@1, value: 50.3}
  - {method: AnyLoc, dataset: AmsterTime, metric: R@5, value: 73.0}
  - {method: AnyLoc, dataset: InsideOut, metric: R@1, value: 2.4}
  - {method: AnyLoc, dataset: InsideOut, metric: R@5, value: 8.0}
  - {method: AnyLoc, dataset: "17Places", metric: R@1, value: 95.3, mark: bold}
  - {method: AnyLoc, dataset: "17Places", metric: R@5, value: 97.3}
  - {method: AnyLoc, dataset: VPAir, metric: R@1, value: 66.7}
  - {method: AnyLoc, dataset: VPAir, metric: R@5, value: 79.2}
  - {method: SALAD, dataset: Baidu, metric: R@1, value: 74.8}
  - {method: SALAD, dataset: Baidu, metric: R@5, value: 86.5}
  - {method: SALAD, dataset: AmsterTime, metric: R@1, value: 55.4}
  - {method: SALAD, dataset: AmsterTime, metric: R@5, value: 75.6}
  - {method: SALAD, dataset: InsideOut, metric: R@1, value: 0.6}
  - {method: SALAD, dataset: InsideOut, metric: R@5, value: 1.8}
  - {method: SALAD, dataset: "17Places", metric: R@1, value: 82.5}
  - {method: SALAD, dataset: "17Places", metric: R@5, value: 88.2}
  - {method: SALAD, dataset: VPAir, metric: R@1, value: 25.8}
  - {method: SALAD, dataset: VPAir, metric: R@5, value: 38.7}
  - {method: SegVLAD-PreT (D), dataset: Baidu, metric: R@1, value: 78.5, mark: underline}
  - {method: SegVLAD-PreT (D), dataset: Baidu, metric: R@5, value: 93.8, mark: underline}
  - {method: SegVLAD-PreT (D), dataset: AmsterTime, metric: R@1, value: 48.3}
  - {method: SegVLAD-PreT (D), dataset: AmsterTime, metric: R@5, value: 72.4}
  - {method: SegVLAD-PreT (D), dataset: InsideOut, metric: R@1, value: 4.2}
  - {method: SegVLAD-PreT (D), dataset: InsideOut, metric: R@5, value: 9.4}
  - {method: SegVLAD-PreT (D), dataset: "17Places", metric: R@1, value: 95.3, mark: bold}
  - {method: SegVLAD-PreT (D), dataset: "17Places", metric: R@5, value: 98.0, mark: underline}
  - {method: SegVLAD-PreT (D), dataset: VPAir, metric: R@1, value: 69.8, mark: bold}
  - {method: SegVLAD-PreT (D), dataset: VPAir, metric: R@5, value: 83.7, mark: bold}
  - {method: SegVLAD-PreT (M), dataset: Baidu, metric: R@1, value: 80.4, mark: bold}
  - {method: SegVLAD-PreT (M), dataset: Baidu, metric: R@5, value: 94.0, mark: bold}
  - {method: SegVLAD-PreT (M), dataset: AmsterTime, metric: R@1, value: 54.3}
  - {method: SegVLAD-PreT (M), dataset: AmsterTime, metric: R@5, value: 76.0}
  - {method: SegVLAD-PreT (M), dataset: InsideOut, metric: R@1, value: 3.2}
  - {method: SegVLAD-PreT (M), dataset: InsideOut, metric: R@5, value: 10.4}
  - {method: SegVLAD-PreT (M), dataset: "17Places", metric: R@1, value: 95.3, mark: bold}
  - {method: SegVLAD-PreT (M), dataset: "17Places", metric: R@5, value: 98.0, mark: underline}
  - {method: SegVLAD-PreT (M), dataset: VPAir, metric: R@1, value: 67.2, mark: underline}
  - {method: SegVLAD-PreT (M), dataset: VPAir, metric: R@5, value: 82.8, mark: underline}
  - {method: SegVLAD-FineT (D), dataset: Baidu, metric: R@1, value: 69.9}
  - {method: SegVLAD-FineT (D), dataset: Baidu, metric: R@5, value: 89.5}
  - {method: SegVLAD-FineT (D), dataset: AmsterTime, metric: R@1, value: 56.7, mark: underline}
  - {method: SegVLAD-FineT (D), dataset: AmsterTime, metric: R@5, value: 76.8, mark: underline}
  - {method: SegVLAD-FineT (D), dataset: InsideOut, metric: R@1, value: 7.0, mark: underline}
  - {method: SegVLAD-FineT (D), dataset: InsideOut, metric: R@5, value: 14.0, mark: underline}
  - {method: SegVLAD-FineT (D), dataset: "17Places", metric: R@1, value: 95.3, mark: bold}
  - {method: SegVLAD-FineT (D), dataset: "17Places", metric: R@5, value: 97.8}
  - {method: SegVLAD-FineT (D), dataset: VPAir, metric: R@1, value: 33.9}
  - {method: SegVLAD-FineT (D), dataset: VPAir, metric: R@5, value: 52.4}
  - {method: SegVLAD-FineT (M), dataset: Baidu, metric: R@1, value: 69.7}
  - {method: SegVLAD-FineT (M), dataset: Baidu, metric: R@5, value: 90.3}
  - {method: SegVLAD-FineT (M), dataset: AmsterTime, metric: R@1, value: 60.2, mark: bold}
  - {method: SegVLAD-FineT (M), dataset: AmsterTime, metric: R@5, value: 78.2, mark: bold}
  - {method: SegVLAD-FineT (M), dataset: InsideOut, metric: R@1, value: 7.2, mark: bold}
  - {method: SegVLAD-FineT (M), dataset: InsideOut, metric: R@5, value: 17.2, mark: bold}
  - {method: SegVLAD-FineT (M), dataset: "17Places", metric: R@1, value: 95.3, mark: bold}
  - {method: SegVLAD-FineT (M), dataset: "17Places", metric: R@5, value: 98.3, mark: bold}
  - {method: SegVLAD-FineT (M), dataset: VPAir, metric: R@1, value: 34.2}
  - {method: SegVLAD-FineT (M), dataset: VPAir, metric: R@5, value: 52.1}
