# VPAir (Schleiss et al., 2022): aerial, 2706 reference views and 2706 queries.
name: vpair
aliases: [VPAir]
description: VPAir; positives from vpair_gt.npy (row[1]), no distractors
adapter: vpair
root: VPAir
db_images: reference_views
q_images: queries
image_size: [800, 600]
sam_size: [400, 300]
cache_prefix: VPAir
caches:
  dinov2_vitg14:
    db_masks: out/VPAir_r_masks_400.h5
    q_masks: out/VPAir_q_masks_400.h5
    db_features: out/VPAir_r_dino_800.h5
    q_features: out/VPAir_q_dino_800.h5
  dinov2_vitb14_nv:
    db_features: out/VPAir_r_dinoNV_800.h5
    q_features: out/VPAir_q_dinoNV_800.h5
vocabulary: {domain: aerial, map: VPAir}
ground_truth:
  source: npy             # or: window (+-`window` frames, 3)
  file: vpair_gt.npy
  distractors: false
queries_without_positives: skip
expected_counts: {db: 2706, query: 2706}
