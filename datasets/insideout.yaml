# InsideOut (Ibrahimi et al., 2021), the SegVLAD split: 500 indoor queries, 10886 street-view references.
name: insideout
aliases: [InsideOut]
description: InsideOut; positives within 50 m of gps_db_correct.pkl / gps_q_new.pkl
adapter: insideout
root: InsideOut
db_images: ref_images
q_images: query_images
image_size: [640, 480]
sam_size: [320, 240]
cache_prefix: InsideOut
caches:
  dinov2_vitg14:
    db_masks: out/InsideOut_r_masks_320.h5
    q_masks: out/InsideOut_q_masks_320.h5
    db_features: out/InsideOut_r_dino_640.h5
    q_features: out/InsideOut_q_dino_640.h5
  dinov2_vitb14_nv:
    db_features: out/InsideOut_r_dinoNV_640.h5
    q_features: out/InsideOut_q_dinoNV_640.h5
vocabulary: {domain: urban, map: InsideOut}
ground_truth:
  db_gps: gps_db_correct.pkl
  q_gps: gps_q_new.pkl
  radius: 50
queries_without_positives: skip
expected_counts: {db: 10886, query: 500}
