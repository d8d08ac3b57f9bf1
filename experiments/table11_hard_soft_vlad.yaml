# Paper supplementary table 11: hard vs soft assignment VLAD on AmsterTime and Pitts30K.
name: table11_hard_soft_vlad
description: Hard vs soft VLAD (paper supplementary table 11)
paper: results/paper/table11_hard_soft_vlad.yaml
datasets:
  - {dataset: amstertime, paper: AmsterTime}
  - {dataset: pitts30k, paper: Pitts30K}
methods:
  - {name: HardVLAD, aggregation: vlad-hard}
  - {name: SoftVLAD, aggregation: vlad-soft, aggregation_options: {temperature: 1.0, soft_definition: anyloc}}
report:
  rows: method
  group: dataset
  columns: [R@1, R@5]
