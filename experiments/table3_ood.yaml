# Paper table 3: out-of-distribution benchmarks (indoor, historical, aerial), R@1/R@5. 17Places uses the
# paper's default localisation radius of 5 frames (descriptor 17places_r5).
name: table3_ood
description: Out-of-distribution VPR, R@1/R@5 (paper table 3)
paper: results/paper/table3_ood.yaml
datasets:
  - {dataset: baidu, paper: Baidu}
  - {dataset: amstertime, paper: AmsterTime}
  - {dataset: insideout, paper: InsideOut}
  - {dataset: 17places_r5, paper: 17Places}
  - {dataset: vpair, paper: VPAir}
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
