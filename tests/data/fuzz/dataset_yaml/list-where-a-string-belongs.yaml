# A type error that escaped as a bare yaml-cpp "bad conversion" (a list inside image_size).
name: kept
adapter: vg
root: "."
db_images: db
q_images: q
image_size: [[640], 480]
