# The paper's numbers, transcribed from the LaTeX source as printed (schema: docs/report.md).
schema: "vprbench-paper-table/1"
id: "table1"
number: 1
supplementary: false
latex_label: "tab:dataset_overview"
caption: "An overview of the datasets in terms of the number of images (Ref/Qry), segments (Ref/Qry) and resolution used for image processing."
source: "revisit-anything-segvlad.tex"
layout: "rows = datasets (method is empty); columns Num. Images (Ref/Qry), Num. Segments (Ref/Qry), Avg. Seg./Image (Ref/Qry), Resolution"
notes:
  - "Numbered 1 as in SPEC section 4; in this LaTeX source the table sits in the supplementary (section on datasets)."
  - "Segment counts are printed rounded with K/k/M suffixes; value is the printed number times 1e3/1e6 and printed keeps the text."
  - "MSLS rows are transcribed as printed (CPH 6315/242, SF 12556/498); SPEC section 3 notes that the SegVLAD code README has the two cities the other way round."
  - "Resolution is printed as H x W."
  - "Printed dataset names: MSLS CPH, MSLS SF, SF-XL (Val)."
metrics:
  db_images: {unit: count, header: "Num. Images (Ref)"}
  query_images: {unit: count, header: "Num. Images (Qry)"}
  db_segments: {unit: count, header: "Num. Segments (Ref)"}
  query_segments: {unit: count, header: "Num. Segments (Qry)"}
  avg_segments_db: {unit: count, header: "Avg. Seg./Image (Ref)"}
  avg_segments_query: {unit: count, header: "Avg. Seg./Image (Qry)"}
  resolution: {unit: text, header: "Resolution (H x W)"}
entries:
  - {method: "", dataset: Baidu, metric: db_images, value: 689}
  - {method: "", dataset: Baidu, metric: query_images, value: 2292}
  - {method: "", dataset: Baidu, metric: db_segments, value: 92000, printed: "92K"}
  - {method: "", dataset: Baidu, metric: query_segments, value: 295000, printed: "295K"}
  - {method: "", dataset: Baidu, metric: avg_segments_db, value: 134}
  - {method: "", dataset: Baidu, metric: avg_segments_query, value: 129}
  - {method: "", dataset: Baidu, metric: resolution, text: "480x640"}
  - {method: "", dataset: AmsterTime, metric: db_images, value: 1231}
  - {method: "", dataset: AmsterTime, metric: query_images, value: 1231}
  - {method: "", dataset: AmsterTime, metric: db_segments, value: 129000, printed: "129K"}
  - {method: "", dataset: AmsterTime, metric: query_segments, value: 119000, printed: "119K"}
  - {method: "", dataset: AmsterTime, metric: avg_segments_db, value: 105}
  - {method: "", dataset: AmsterTime, metric: avg_segments_query, value: 96}
  - {method: "", dataset: AmsterTime, metric: resolution, text: "256x256"}
  - {method: "", dataset: Pitts30K, metric: db_images, value: 10000, printed: "10K"}
  - {method: "", dataset: Pitts30K, metric: query_images, value: 6816}
  - {method: "", dataset: Pitts30K, metric: db_segments, value: 873000, printed: "873K"}
  - {method: "", dataset: Pitts30K, metric: query_segments, value: 592000, printed: "592K"}
  - {method: "", dataset: Pitts30K, metric: avg_segments_db, value: 87}
  - {method: "", dataset: Pitts30K, metric: avg_segments_query, value: 86}
  - {method: "", dataset: Pitts30K, metric: resolution, text: "480x640"}
  - {method: "", dataset: MSLS-CPH, metric: db_images, value: 6315}
  - {method: "", dataset: MSLS-CPH, metric: query_images, value: 242}
  - {method: "", dataset: MSLS-CPH, metric: db_segments, value: 578000, printed: "578k"}
  - {method: "", dataset: MSLS-CPH, metric: query_segments, value: 23000, printed: "23k"}
  - {method: "", dataset: MSLS-CPH, metric: avg_segments_db, value: 91}
  - {method: "", dataset: MSLS-CPH, metric: avg_segments_query, value: 96}
  - {method: "", dataset: MSLS-CPH, metric: resolution, text: "480x640"}
  - {method: "", dataset: MSLS-SF, metric: db_images, value: 12556}
  - {method: "", dataset: MSLS-SF, metric: query_images, value: 498}
  - {method: "", dataset: MSLS-SF, metric: db_segments, value: 1100000, printed: "1.1M"}
  - {method: "", dataset: MSLS-SF, metric: query_segments, value: 43000, printed: "43k"}
  - {method: "", dataset: MSLS-SF, metric: avg_segments_db, value: 89}
  - {method: "", dataset: MSLS-SF, metric: avg_segments_query, value: 87}
  - {method: "", dataset: MSLS-SF, metric: resolution, text: "480x640"}
  - {method: "", dataset: SF-XL-Val, metric: db_images, value: 8015}
  - {method: "", dataset: SF-XL-Val, metric: query_images, value: 7993}
  - {method: "", dataset: SF-XL-Val, metric: db_segments, value: 648000, printed: "648k"}
  - {method: "", dataset: SF-XL-Val, metric: query_segments, value: 646000, printed: "646k"}
  - {method: "", dataset: SF-XL-Val, metric: avg_segments_db, value: 81}
  - {method: "", dataset: SF-XL-Val, metric: avg_segments_query, value: 81}
  - {method: "", dataset: SF-XL-Val, metric: resolution, text: "512x512"}
  - {method: "", dataset: InsideOut, metric: db_images, value: 10886}
  - {method: "", dataset: InsideOut, metric: query_images, value: 500}
  - {method: "", dataset: InsideOut, metric: db_segments, value: 821000, printed: "821k"}
  - {method: "", dataset: InsideOut, metric: query_segments, value: 52000, printed: "52k"}
  - {method: "", dataset: InsideOut, metric: avg_segments_db, value: 75}
  - {method: "", dataset: InsideOut, metric: avg_segments_query, value: 106}
  - {method: "", dataset: InsideOut, metric: resolution, text: "480x640"}
  - {method: "", dataset: "17Places", metric: db_images, value: 406}
  - {method: "", dataset: "17Places", metric: query_images, value: 406}
  - {method: "", dataset: "17Places", metric: db_segments, value: 34000, printed: "34k"}
  - {method: "", dataset: "17Places", metric: query_segments, value: 34000, printed: "34k"}
  - {method: "", dataset: "17Places", metric: avg_segments_db, value: 84}
  - {method: "", dataset: "17Places", metric: avg_segments_query, value: 86}
  - {method: "", dataset: "17Places", metric: resolution, text: "480x640"}
