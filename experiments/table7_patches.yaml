# Paper table 7: square patches of 16-128 pixels as the "segments" vs SAM segments on AmsterTime; database
# segments, segments per image, R@1/R@5.
name: table7_patches
description: Patches vs SAM segments on AmsterTime (paper table 7)
paper: results/paper/table7_patches.yaml
datasets:
  - {dataset: amstertime, paper: AmsterTime}
methods:
  - name: Patch
    regions: {source: patches, order: 0}
    label: "Patch {regions.patch_size}x{regions.patch_size}"
    setting: "patch={regions.patch_size}x{regions.patch_size}"
  - name: SegVLAD
    label: SegVLAD
sweep:
  regions.patch_size: [16, 32, 64, 128, null]
exclude:
  - {method: Patch, regions.patch_size: null}
  - {method: SegVLAD, regions.patch_size: 16}
  - {method: SegVLAD, regions.patch_size: 32}
  - {method: SegVLAD, regions.patch_size: 64}
  - {method: SegVLAD, regions.patch_size: 128}
report:
  rows: label
  row_header: Method
  group: none
  columns:
    - {column: "db_segments:int=NumSegDb", paper: NumSegDb}
    - {column: "avg_segments.database:f0=NumSegIm", paper: NumSegIm}
    - {column: "R@1", paper: R@1}
    - {column: "R@5", paper: R@5}
