# 17Places (Zhou et al., 2017): indoor, reference and query traverses of 406 frames each.
name: 17places
aliases: [seventeen_places]
description: 17Places; positives = reference frames i-15..i+15 (SegVLAD code); 17places_r5 uses the paper's r = 5
adapter: 17places
root: 17places
db_images: ref
q_images: query
image_size: [640, 480]
sam_size: [320, 240]
cache_prefix: 17places
caches:
  dinov2_vitg14:
    db_masks: out/17places_r_masks_320.h5
    q_masks: out/17places_q_masks_320.h5
    db_features: out/17places_r_dino_640.h5
    q_features: out/17places_q_dino_640.h5
  dinov2_vitb14_nv:
    db_features: out/17places_r_dinoNV_640.h5
    q_features: out/17places_q_dinoNV_640.h5
vocabulary: {domain: indoor, map: 17places}
ground_truth:
  source: window          # or: vprbench (VPR-Bench ground_truth_new.npy, `file`)
  window: 15
queries_without_positives: skip
expected_counts: {db: 406, query: 406}
