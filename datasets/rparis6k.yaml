# Revisited Paris 6k (Radenovic et al., CVPR 2018), revisitop layout: jpg/ and gnd_rparis6k.pkl (or .mat).
name: rparis6k
aliases: [RParis6k]
description: Revisited Paris 6k, Medium protocol; mAP, mP@k and R@K with junk removed (rparis6k-hard for Hard)
adapter: revisitop
root: rparis6k
db_dir: jpg
q_dir: jpg
image_size: [640, 480]
sam_size: [320, 240]
cache_prefix: RParis6k
caches:
  dinov2_vitg14:
    db_masks: out/RParis6k_r_masks_320.h5
    q_masks: out/RParis6k_q_masks_320.h5
    db_features: out/RParis6k_r_dino_640.h5
    q_features: out/RParis6k_q_dino_640.h5
  dinov2_vitb14_nv:
    db_features: out/RParis6k_r_dinoNV_640.h5
    q_features: out/RParis6k_q_dinoNV_640.h5
vocabulary: {map: RParis6k}      # map vocabulary only (SPEC section 3)
ground_truth:
  gnd: gnd_rparis6k.pkl   # or gnd_rparis6k.mat (1-based indices)
  protocol: medium
  extension: .jpg
evaluation: revisitop
queries_without_positives: skip
expected_counts: {db: 6322, query: 70}
