# Paper table 5: SuperSegment order 0-3 x aggregation (hard VLAD = SegVLAD, segment average pooling) on
# Baidu Mall, R@1/R@5. Rows = order, columns = method x {R@1, R@5}.
name: table5_order_aggregation
description: Order x aggregation on Baidu (paper table 5)
paper: results/paper/table5_order_aggregation.yaml
datasets:
  - {dataset: baidu, paper: Baidu}
methods:
  - {name: SegVLAD, aggregation: vlad-hard}
  - {name: SAP, aggregation: sap, pca: {enabled: false}}
sweep:
  regions.order: [0, 1, 2, 3]
label: "{method} o{regions.order}"
report:
  rows: regions.order
  row_header: Order
  group: method
  setting: "order={regions.order}"
  columns: [R@1, R@5]
  plots:
    - {kind: axis, x: regions.order, recall_k: 1}
