# Baidu Mall (Sun et al., CVPR 2017): indoor shopping mall, 689 database / 2292 query images.
name: baidu
aliases: [baidu_mall]
description: Baidu Mall, indoor; positives = database cameras within 10 m (3-D) of the query camera
adapter: baidu
root: baidu
db_images: training_images_undistort
q_images: query_images_undistort
image_size: [640, 480]
sam_size: [320, 240]
cache_prefix: baidu
caches:
  dinov2_vitg14:
    db_masks: out/baidu_r_masks_320.h5
    q_masks: out/baidu_q_masks_320.h5
    db_features: out/baidu_r_dino_640.h5
    q_features: out/baidu_q_dino_640.h5
  dinov2_vitb14_nv:
    db_features: out/baidu_r_dinoNV_640.h5
    q_features: out/baidu_q_dinoNV_640.h5
vocabulary: {domain: indoor, map: baidu}
ground_truth:
  db_gt_dir: training_gt
  q_gt_dir: query_gt
  radius: 10
  angle_filter: false     # the SegVLAD reader's use_ang_positives (20 deg) is off
queries_without_positives: skip
expected_counts: {db: 689, query: 2292}
