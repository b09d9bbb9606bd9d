$schema: "https://json-schema.org/draft/2020-12/schema"
description: cagepipe workflow configuration (lengths in mm, angles in rad)
type: object
properties:
  grid:
    description: the C-space grid of the caging test (paper, section III-B)
    type: object
    default: {}
    properties:
      nx_boxes:
        description: boxes along x
        type: integer
        minimum: 4
        default: 150
      ny_boxes:
        description: boxes along y (equal to nx_boxes)
        type: integer
        minimum: 4
        default: 150
      ntheta_boxes:
        description: boxes along θ over [0, 2π)
        type: integer
        minimum: 4
        default: 144
      extent_mm:
        description: half-width L of the x and y range [-L, L]
        type: number
        exclusiveMinimum: 0
        default: 100.0
      n_b_boxes:
        description: caged when the largest enclosed free region has more than this many boxes
        type: integer
        minimum: 0
        default: 25
      supersample:
        description: meta-object lattice refinement (odd); finger offsets rounded to c/supersample
        type: integer
        minimum: 1
        default: 3
  rerun:
    description: write Rerun .rrd logs under results/rerun/
    type: boolean
    default: true
