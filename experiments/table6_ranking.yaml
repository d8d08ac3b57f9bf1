# Paper table 6: segment -> image ranking methods (section 5.3.2) on Baidu and AmsterTime.
name: table6_ranking
description: Ranking methods (paper table 6)
paper: results/paper/table6_ranking.yaml
datasets:
  - {dataset: baidu, paper: Baidu}
  - {dataset: amstertime, paper: AmsterTime}
methods:
  - {name: MaxSeg, ranking: {method: maxseg}}
  - {name: MaxSim, ranking: {method: maxsim}}
  - {name: Ours, ranking: {method: simw}}
report:
  rows: method
  group: dataset
  columns: [R@1, R@5]
