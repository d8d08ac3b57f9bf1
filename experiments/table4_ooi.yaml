# Paper table 4: object-of-interest queries on Baidu (section 4.3): SegVLAD, SegVLAD without neighbourhood
# aggregation (order 0), the OOI SuperSegment against global database descriptors (Segment-to-Global), and
# whole query image against whole database images (Global-to-Global). R@1.
name: table4_ooi
description: Object-of-interest queries on Baidu (paper table 4)
paper: results/paper/table4_ooi.yaml
datasets:
  - {dataset: baidu_ooi, paper: Baidu-OOI}
methods:
  - {name: "SegVLAD NoNbrAgg", regions: {source: object, order: 0, object_query: segvlad}}
  - {name: SegVLAD, regions: {source: object, order: 3, object_query: segvlad}}
  - {name: "Segment-to-Global", regions: {source: object, object_query: segment-to-global}}
  - {name: "Global-to-Global", regions: {source: global}}
report:
  rows: method
  group: dataset
  columns: [R@1]
