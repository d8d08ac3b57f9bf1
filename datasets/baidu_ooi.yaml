# Baidu OOI (paper section 4.3, table 4): 220 objects of interest annotated in Baidu Mall database images
# (Weinzaepfel et al., CVPR 2019); the Baidu query images are the database. The annotations are not public:
# the vprbench-ooi/1 format is defined in docs/adding-a-dataset.md.
name: baidu_ooi
description: Baidu object-of-interest queries; one query per annotated object (mask at the SAM size)
adapter: ooi
root: baidu
db_images: query_images_undistort      # the Baidu query images are the database here
q_dir: training_images_undistort       # the images holding the objects
image_size: [640, 480]
sam_size: [320, 240]
cache_prefix: baidu
caches:
  dinov2_vitg14:
    db_masks: out/baidu_q_masks_320.h5
    q_masks: out/baidu_r_masks_320.h5
    db_features: out/baidu_q_dino_640.h5
    q_features: out/baidu_r_dino_640.h5
  dinov2_vitb14_nv:
    db_features: out/baidu_q_dinoNV_640.h5
    q_features: out/baidu_r_dinoNV_640.h5
vocabulary: {domain: indoor, map: baidu}
ground_truth:
  annotations: ooi_annotations.json
queries_without_positives: skip
expected_counts: {db: 2292, query: 220}
