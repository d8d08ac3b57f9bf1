# MSLS val, San Francisco (Warburg et al., CVPR 2020). Counts as in the SegVLAD code's README (the paper's table 1
# swaps the two cities).
name: msls_sf
aliases: [mslsSF]
description: MSLS val San Francisco; positives from msls_val_pIdx.npy split by city and re-indexed to natural order
adapter: msls
root: mslsSF
db_images: database
q_images: query
image_size: [640, 480]
sam_size: [320, 240]
cache_prefix: mslsSF
caches:
  dinov2_vitg14:
    db_masks: out/mslsSF_r_masks_320.h5
    q_masks: out/mslsSF_q_masks_320.h5
    db_features: out/mslsSF_r_dino_640.h5
    q_features: out/mslsSF_q_dino_640.h5
  dinov2_vitb14_nv:
    db_features: out/mslsSF_r_dinoNV_640.h5
    q_features: out/mslsSF_q_dinoNV_640.h5
vocabulary: {domain: urban, map: mslsSF}
ground_truth:
  city: sf
  source: npy             # or: csv (official train_val/{city}/{database,query}/postprocessed.csv, 25 m)
  npy_dir: ${data_root}/msls_npy_files   # msls_val_{dbImages,qImages,qIdx,pIdx}.npy, shared by both cities
queries_without_positives: skip
expected_counts: {db: 6315, query: 242}
