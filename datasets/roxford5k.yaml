# Revisited Oxford 5k (Radenovic et al., CVPR 2018), revisitop layout: jpg/ and gnd_roxford5k.pkl (or .mat).
name: roxford5k
aliases: [ROxford5k]
description: Revisited Oxford 5k, Medium protocol; mAP, mP@k and R@K with junk removed (roxford5k-hard for Hard)
adapter: revisitop
root: roxford5k
db_dir: jpg
q_dir: jpg
image_size: [640, 480]
sam_size: [320, 240]
cache_prefix: ROxford5k
caches:
  dinov2_vitg14:
    db_masks: out/ROxford5k_r_masks_320.h5
    q_masks: out/ROxford5k_q_masks_320.h5
    db_features: out/ROxford5k_r_dino_640.h5
    q_features: out/ROxford5k_q_dino_640.h5
  dinov2_vitb14_nv:
    db_features: out/ROxford5k_r_dinoNV_640.h5
    q_features: out/ROxford5k_q_dinoNV_640.h5
vocabulary: {map: ROxford5k}      # map vocabulary only (SPEC section 3)
ground_truth:
  gnd: gnd_roxford5k.pkl   # or gnd_roxford5k.mat (1-based indices)
  protocol: medium
  extension: .jpg
evaluation: revisitop
queries_without_positives: skip
expected_counts: {db: 4993, query: 70}
