# A tiny study for the tests: 6 random shapes per group, 6 MPEG-7 shapes, a coarse C-space grid
# (its extent raised so that the 80 mm formations fit), one shard per set and a 4 x 4 sweep.
#   snakemake --configfile tests/configs/study-small.yaml study sweep claims
# (and certified: 8 caged verdicts per set in chunks of 3)
grid:
  nx_boxes: 80
  ny_boxes: 80
  ntheta_boxes: 48
  extent_mm: 110.0
rerun: false
shapes:
  random_shapes: 6
  mpeg7_shapes: 6
study:
  shapes_per_shard: 6
  failure_examples: 2
  certify_per_set: 8
  certify_per_chunk: 3
  sweep:
    min_mm: 20
    max_mm: 80
    step_mm: 20
    shapes_per_set: 4
    shapes_per_shard: 4
