# The paper's numbers, transcribed from the LaTeX source as printed (schema: docs/report.md).
schema: "vprbench-paper-table/1"
id: "table8"
number: 8
supplementary: true
latex_label: "tab:iou_table_at"
caption: "Storage (GB) and Retrieval Time (ms) analysis coupled with IOU based filtering of SuperSegments, compared to typical global descriptor based retrieval pipeline. Both global and segment based approaches use finetuned DINOv2 encoder."
source: "revisit-anything-segvlad.tex"
layout: "rows = SALAD and SegVLAD at IoU threshold psi (setting psi=X; SALAD prints psi as -); column Dim (dataset-independent, dataset \"\"); per dataset (AmsterTime, Pitts30K): N_Db, R@1/5, Storage, Time"
notes:
  - "Both methods use the finetuned DINOv2 encoder."
  - "Storage is printed in GB; the values match float64 descriptors counted in GiB (2^30 bytes), e.g. 871150 x 1024 x 8 B = 6.65 GiB, 1231 x 8448 x 8 B = 0.08 GiB, so the unit here is GiB."
  - "Time is the retrieval time per query in ms (excluding feature extraction, paper section 5.4)."
  - "Figure 8 (recall vs storage/retrieval time on AmsterTime) plots the AmsterTime half of this table; the LaTeX source has no data for the figure itself."
  - "The psi = 0.4 row is printed entirely in bold (mark: bold)."
metrics:
  Dim: {unit: count, header: "Dim"}
  N_db: {unit: count, header: "N_Db (database segments)"}
  R@1: {unit: percent, header: "R@1 (left of R@1/5)"}
  R@5: {unit: percent, header: "R@5 (right of R@1/5)"}
  Storage: {unit: GiB, header: "Storage (printed GB)"}
  Time: {unit: ms, header: "Time (ms per query)"}
entries:
  - {method: SALAD, dataset: "", metric: Dim, value: 8448}
  - {method: SALAD, dataset: AmsterTime, metric: N_db, value: 1231}
  - {method: SALAD, dataset: AmsterTime, metric: R@1, value: 55.4}
  - {method: SALAD, dataset: AmsterTime, metric: R@5, value: 75.6}
  - {method: SALAD, dataset: AmsterTime, metric: Storage, value: 0.08}
  - {method: SALAD, dataset: AmsterTime, metric: Time, value: 2.8}
  - {method: SALAD, dataset: Pitts30K, metric: N_db, value: 10000}
  - {method: SALAD, dataset: Pitts30K, metric: R@1, value: 92.6}
  - {method: SALAD, dataset: Pitts30K, metric: R@5, value: 96.5}
  - {method: SALAD, dataset: Pitts30K, metric: Storage, value: 0.62}
  - {method: SALAD, dataset: Pitts30K, metric: Time, value: 25.1}
  - {method: SegVLAD, dataset: "", setting: "psi=0.2", metric: Dim, value: 1024}
  - {method: SegVLAD, dataset: AmsterTime, setting: "psi=0.2", metric: N_db, value: 3886}
  - {method: SegVLAD, dataset: AmsterTime, setting: "psi=0.2", metric: R@1, value: 54.0}
  - {method: SegVLAD, dataset: AmsterTime, setting: "psi=0.2", metric: R@5, value: 69.2}
  - {method: SegVLAD, dataset: AmsterTime, setting: "psi=0.2", metric: Storage, value: 0.03}
  - {method: SegVLAD, dataset: AmsterTime, setting: "psi=0.2", metric: Time, value: 1.2}
  - {method: SegVLAD, dataset: Pitts30K, setting: "psi=0.2", metric: N_db, value: 25704}
  - {method: SegVLAD, dataset: Pitts30K, setting: "psi=0.2", metric: R@1, value: 91.8}
  - {method: SegVLAD, dataset: Pitts30K, setting: "psi=0.2", metric: R@5, value: 96.2}
  - {method: SegVLAD, dataset: Pitts30K, setting: "psi=0.2", metric: Storage, value: 0.19}
  - {method: SegVLAD, dataset: Pitts30K, setting: "psi=0.2", metric: Time, value: 8.0}
  - {method: SegVLAD, dataset: "", setting: "psi=0.4", metric: Dim, value: 1024, mark: bold}
  - {method: SegVLAD, dataset: AmsterTime, setting: "psi=0.4", metric: N_db, value: 6200, mark: bold}
  - {method: SegVLAD, dataset: AmsterTime, setting: "psi=0.4", metric: R@1, value: 58.9, mark: bold}
  - {method: SegVLAD, dataset: AmsterTime, setting: "psi=0.4", metric: R@5, value: 76.2, mark: bold}
  - {method: SegVLAD, dataset: AmsterTime, setting: "psi=0.4", metric: Storage, value: 0.05, mark: bold}
  - {method: SegVLAD, dataset: AmsterTime, setting: "psi=0.4", metric: Time, value: 3.1, mark: bold}
  - {method: SegVLAD, dataset: Pitts30K, setting: "psi=0.4", metric: N_db, value: 40507, mark: bold}
  - {method: SegVLAD, dataset: Pitts30K, setting: "psi=0.4", metric: R@1, value: 92.6, mark: bold}
  - {method: SegVLAD, dataset: Pitts30K, setting: "psi=0.4", metric: R@5, value: 96.7, mark: bold}
  - {method: SegVLAD, dataset: Pitts30K, setting: "psi=0.4", metric: Storage, value: 0.31, mark: bold}
  - {method: SegVLAD, dataset: Pitts30K, setting: "psi=0.4", metric: Time, value: 12.3, mark: bold}
  - {method: SegVLAD, dataset: "", setting: "psi=0.6", metric: Dim, value: 1024}
  - {method: SegVLAD, dataset: AmsterTime, setting: "psi=0.6", metric: N_db, value: 9986}
  - {method: SegVLAD, dataset: AmsterTime, setting: "psi=0.6", metric: R@1, value: 58.1}
  - {method: SegVLAD, dataset: AmsterTime, setting: "psi=0.6", metric: R@5, value: 77.3}
  - {method: SegVLAD, dataset: AmsterTime, setting: "psi=0.6", metric: Storage, value: 0.08}
  - {method: SegVLAD, dataset: AmsterTime, setting: "psi=0.6", metric: Time, value: 4.2}
  - {method: SegVLAD, dataset: Pitts30K, setting: "psi=0.6", metric: N_db, value: 65699}
  - {method: SegVLAD, dataset: Pitts30K, setting: "psi=0.6", metric: R@1, value: 92.8}
  - {method: SegVLAD, dataset: Pitts30K, setting: "psi=0.6", metric: R@5, value: 96.8}
  - {method: SegVLAD, dataset: Pitts30K, setting: "psi=0.6", metric: Storage, value: 0.51}
  - {method: SegVLAD, dataset: Pitts30K, setting: "psi=0.6", metric: Time, value: 19.2}
  - {method: SegVLAD, dataset: "", setting: "psi=0.8", metric: Dim, value: 1024}
  - {method: SegVLAD, dataset: AmsterTime, setting: "psi=0.8", metric: N_db, value: 23807}
  - {method: SegVLAD, dataset: AmsterTime, setting: "psi=0.8", metric: R@1, value: 58.2}
  - {method: SegVLAD, dataset: AmsterTime, setting: "psi=0.8", metric: R@5, value: 79.5}
  - {method: SegVLAD, dataset: AmsterTime, setting: "psi=0.8", metric: Storage, value: 0.18}
  - {method: SegVLAD, dataset: AmsterTime, setting: "psi=0.8", metric: Time, value: 9.3}
  - {method: SegVLAD, dataset: Pitts30K, setting: "psi=0.8", metric: N_db, value: 154854}
  - {method: SegVLAD, dataset: Pitts30K, setting: "psi=0.8", metric: R@1, value: 92.4}
  - {method: SegVLAD, dataset: Pitts30K, setting: "psi=0.8", metric: R@5, value: 96.8}
  - {method: SegVLAD, dataset: Pitts30K, setting: "psi=0.8", metric: Storage, value: 1.18}
  - {method: SegVLAD, dataset: Pitts30K, setting: "psi=0.8", metric: Time, value: 43.2}
  - {method: SegVLAD, dataset: "", setting: "psi=1.0", metric: Dim, value: 1024}
  - {method: SegVLAD, dataset: AmsterTime, setting: "psi=1.0", metric: N_db, value: 129637}
  - {method: SegVLAD, dataset: AmsterTime, setting: "psi=1.0", metric: R@1, value: 58.9}
  - {method: SegVLAD, dataset: AmsterTime, setting: "psi=1.0", metric: R@5, value: 79.3}
  - {method: SegVLAD, dataset: AmsterTime, setting: "psi=1.0", metric: Storage, value: 0.98}
  - {method: SegVLAD, dataset: AmsterTime, setting: "psi=1.0", metric: Time, value: 42.3}
  - {method: SegVLAD, dataset: Pitts30K, setting: "psi=1.0", metric: N_db, value: 871150}
  - {method: SegVLAD, dataset: Pitts30K, setting: "psi=1.0", metric: R@1, value: 93.2}
  - {method: SegVLAD, dataset: Pitts30K, setting: "psi=1.0", metric: R@5, value: 96.8}
  - {method: SegVLAD, dataset: Pitts30K, setting: "psi=1.0", metric: Storage, value: 6.65}
  - {method: SegVLAD, dataset: Pitts30K, setting: "psi=1.0", metric: Time, value: 251.1}
