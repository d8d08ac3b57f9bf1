# Pitts30K test (Arandjelovic et al., NetVLAD), VG layout (Berton et al., deep VG benchmark).
name: pitts30k
aliases: [pitts, pitts30k_test]
description: Pitts30K test; positives within 25 m (UTM from VG names, or pitts30k_test.mat with source mat)
adapter: pitts30k
root: pitts
db_images: pitts30k/images/test/database
q_images: pitts30k/images/test/queries
image_size: [640, 480]
sam_size: [320, 240]
cache_prefix: pitts
caches:
  dinov2_vitg14:
    db_masks: out/pitts30k_r_masks.h5
    q_masks: out/pitts30k_q_masks.h5
    db_features: out/pitts30k_r_dino_640.h5
    q_features: out/pitts30k_q_dino_640.h5
  dinov2_vitb14_nv:
    db_features: out/pitts_r_dinoNV_640.h5
    q_features: out/pitts_q_dinoNV_640.h5
vocabulary: {domain: urban, map: pitts}
ground_truth:
  source: names           # or: mat (NetVLAD's dbStruct, `mat: pitts30k_test.mat`)
  radius: 25
queries_without_positives: skip
expected_counts: {db: 10000, query: 6816}
