# AmsterTime (Yildiz et al., 2022): historical (old/, queries) vs modern (new/, database) Amsterdam images.
name: amstertime
aliases: [AmsterTime]
description: AmsterTime; query i <-> database i after natural sort of old/ and new/
adapter: amstertime
root: AmsterTime
db_images: new
q_images: old
image_size: [256, 256]
sam_size: [256, 256]      # SAM runs at the full 256x256 here (SPEC 1.1)
cache_prefix: AmsterTime
caches:
  dinov2_vitg14:
    db_masks: out/AmsterTime_new_masks.h5
    q_masks: out/AmsterTime_old_masks.h5
    db_features: out/AmsterTime_r_dino_256.h5
    q_features: out/AmsterTime_q_dino_256.h5
  dinov2_vitb14_nv:
    db_features: out/AmsterTime_r_dinoNV_256.h5
    q_features: out/AmsterTime_q_dinoNV_256.h5
vocabulary: {domain: urban, map: AmsterTime}
ground_truth:
  check_stems: false      # pairs share their stem; a mismatch is reported as a warning
queries_without_positives: skip
expected_counts: {db: 1231, query: 1231}
