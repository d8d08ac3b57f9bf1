# Paper table 1 (dataset overview): images, segments and average segments per image of each dataset, from
# the SAM masks (order 0 SuperSegments = the masks themselves; no PCA, as only the counts are reported).
name: table1_datasets
description: Dataset overview (paper table 1)
paper: results/paper/table1_datasets.yaml
datasets:
  - {dataset: baidu, paper: Baidu}
  - {dataset: amstertime, paper: AmsterTime}
  - {dataset: pitts30k, paper: Pitts30K}
  - {dataset: msls_cph, paper: MSLS-CPH}
  - {dataset: msls_sf, paper: MSLS-SF}
  - {dataset: sfxl, paper: SF-XL-Val}
  - {dataset: insideout, paper: InsideOut}
  - {dataset: 17places, paper: 17Places}
base:
  regions: {order: 0}
  pca: {enabled: false}
label: "{dataset}"
report:
  rows: dataset
  group: none
  row_header: Dataset
  columns:
    - {column: "db_images=Ref", paper: db_images}
    - {column: "query_images=Qry", paper: query_images}
    - {column: "segments.database:int=Segments Ref", paper: db_segments}
    - {column: "segments.query:int=Segments Qry", paper: query_segments}
    - {column: "avg_segments.database:f1=Avg Ref", paper: avg_segments_db}
    - {column: "avg_segments.query:f1=Avg Qry", paper: avg_segments_query}
    - {column: "resolution:text=Resolution", paper: resolution}
  bold_best: false
