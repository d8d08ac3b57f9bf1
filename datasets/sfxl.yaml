# SF-XL val (Berton et al., CosPlace, CVPR 2022), VG layout.
name: sfxl
aliases: [SFXL, sf_xl_val]
description: SF-XL val; positives within 25 m (UTM from VG names)
adapter: vg
root: SFXL
db_images: database
q_images: queries
image_size: [512, 512]
sam_size: [256, 256]
cache_prefix: SFXL
caches:
  dinov2_vitg14:
    db_masks: out/SFXL_r_masks_256.h5
    q_masks: out/SFXL_q_masks_256.h5
    db_features: out/SFXL_r_dino_512.h5
    q_features: out/SFXL_q_dino_512.h5
  dinov2_vitb14_nv:
    db_features: out/SFXL_r_dinoNV_512.h5
    q_features: out/SFXL_q_dinoNV_512.h5
vocabulary: {domain: urban, map: SFXL}
ground_truth:
  radius: 25
queries_without_positives: skip
expected_counts: {db: 8015, query: 7993}
