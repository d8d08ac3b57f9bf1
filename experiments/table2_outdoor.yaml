# Paper table 2: outdoor benchmarks, R@1/R@5; method rows x dataset columns. ROxford5k / RParis6k are
# evaluated with the revisitop Medium and Hard protocols (R@K with junk removed, docs/adding-a-dataset.md).
name: table2_outdoor
description: Outdoor VPR, R@1/R@5 (paper table 2)
paper: results/paper/table2_outdoor.yaml
datasets:
  - {dataset: pitts30k, paper: Pitts30K}
  - {dataset: msls_sf, paper: MSLS-SF}
  - {dataset: msls_cph, paper: MSLS-CPH}
  - {dataset: sfxl, paper: SF-XL-Val}
  - {dataset: roxford5k, paper: ROxford5k-Medium}
  - {dataset: roxford5k_hard, paper: ROxford5k-Hard}
  - {dataset: rparis6k, paper: RParis6k-Medium}
  - {dataset: rparis6k_hard, paper: RParis6k-Hard}
methods:
  - {name: AnyLoc, regions: {source: global}, vocabulary: domain}
  - {name: "SegVLAD-PreT (D)", vocabulary: domain}
  - {name: "SegVLAD-PreT (M)", vocabulary: map}
  - {name: "SegVLAD-FineT (D)", backbone: dinov2_vitb14_nv, vocabulary: domain}
  - {name: "SegVLAD-FineT (M)", backbone: dinov2_vitb14_nv, vocabulary: map}
limitations:
  - "CosPlace, MixVPR, EigenPlaces and SALAD rows need their global descriptors (regions.source: precomputed, SPEC 1.5): not listed yet"
report:
  rows: method
  group: dataset
  columns: [R@1, R@5]
