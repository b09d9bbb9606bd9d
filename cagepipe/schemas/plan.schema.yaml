$schema: "https://json-schema.org/draft/2020-12/schema"
title: cagepipe grasp plan
description: >
  A grasp plan by caging for one object (results/plans/{item}.json), written by
  `cagepipe plan`. Lengths in mm, angles in rad; configurations in the table frame.
type: object
required:
  [version, verdict, reason, polygon, hand, grid, n_b, certified, pregrasp, clearance_mm,
   clearance_grid_mm, clearance_exact_mm, grasp_width_mm, broke_at_width_mm, components,
   squeeze]
additionalProperties: false
if:
  properties: {verdict: {const: planned}}
then:
  description: a planned plan can be executed, so it carries its pre-grasp and grasp width
  properties:
    pregrasp: {type: object}
    grasp_width_mm: {type: number}
$defs:
  number_or_null:
    type: [number, "null"]
  numbers:
    type: array
    items: {type: number}
properties:
  version:
    description: >
      plan file format version (2 adds the certification fields; version 1 files, without
      them, are still read)
    enum: [1, 2]
  verdict:
    description: planned (safe to execute) or rejected
    enum: [planned, rejected]
  reason:
    description: one sentence with the numbers behind the verdict
    type: string
    minLength: 1
  polygon:
    description: the object outline in the table frame
    type: object
    required: [vertices]
    properties:
      vertices:
        type: array
        minItems: 3
        items: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
  hand:
    description: the one-actuator hand (h fixed along y, w actuated along x)
    type: object
    required: [fixed_distance_mm, finger_radius_mm, width_min_mm, width_max_mm, square]
    additionalProperties: false
    properties:
      fixed_distance_mm: {type: number, exclusiveMinimum: 0}
      finger_radius_mm: {type: number, minimum: 0}
      width_min_mm: {type: number, exclusiveMinimum: 0}
      width_max_mm: {type: number, exclusiveMinimum: 0}
      square: {type: boolean, description: "w = h, the Fig. 1(d) hand"}
  grid:
    description: the C-space grid, centred on centre_mm (table frame)
    type: object
    required: [nx, ny, ntheta, extent_mm, cell_mm, centre_mm]
    properties:
      nx: {type: integer}
      ny: {type: integer}
      ntheta: {type: integer}
      extent_mm: {type: number}
      cell_mm: {type: number}
      centre_mm: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
  n_b:
    description: caged when the largest region has more than n_b boxes
    type: integer
    minimum: 0
  certified:
    description: certified obstacle rule used
    type: boolean
  pregrasp:
    description: the optimal caging configuration (null when the object is not cageable)
    oneOf:
      - type: "null"
      - type: object
        required: [x_mm, y_mm, theta_rad, width_mm]
        additionalProperties: false
        properties:
          x_mm: {type: number}
          y_mm: {type: number}
          theta_rad: {type: number, minimum: 0, exclusiveMaximum: 6.283185307179587}
          width_mm: {type: number, exclusiveMinimum: 0}
  clearance_mm:
    description: >
      radius of the C-space ball (metric sqrt(dx² + dy² + (reach·dθ)²)) around the pre-grasp
      that is collision-free for the exact polygon and inside the caging region
    $ref: "#/$defs/number_or_null"
  clearance_grid_mm:
    description: the grid bound of the clearance (distance to the region's surface)
    $ref: "#/$defs/number_or_null"
  clearance_exact_mm:
    description: the exact-geometry bound of the clearance
    $ref: "#/$defs/number_or_null"
  grasp_width_mm:
    description: width where the caging region vanishes and the object is held (planned only)
    $ref: "#/$defs/number_or_null"
  broke_at_width_mm:
    description: width where the cage broke during the squeeze (null unless it broke)
    $ref: "#/$defs/number_or_null"
  components:
    description: caging-region sizes over the hand's widths
    type: object
    required: [widths_mm, largest_boxes, pregrasp_regions]
    properties:
      widths_mm: {$ref: "#/$defs/numbers"}
      largest_boxes:
        description: boxes of the largest caging region at each width
        type: array
        items: {type: integer, minimum: 0}
      pregrasp_regions:
        description: every caging region's size at the pre-grasp width, largest first
        type: array
        items: {type: integer, minimum: 1}
  squeeze:
    description: the region tracked while the hand closes (null when not cageable)
    oneOf:
      - type: "null"
      - type: object
        required: [outcome, end_width_mm, widths_mm, region_boxes, region_volume_mm2_rad]
        properties:
          outcome: {enum: [held, broken, not held, unproven]}
          end_width_mm: {type: number}
          widths_mm: {$ref: "#/$defs/numbers"}
          region_boxes: {type: array, items: {type: integer, minimum: 0}}
          region_volume_mm2_rad: {$ref: "#/$defs/numbers"}
  robust:
    description: >-
      optional, `plan --robust`: the plan holds for every outline within ±bound_mm of the
      polygon (caged for the polygon eroded by the bound, fingers margin_mm beyond the bound
      from the polygon; the grid, regions and squeeze are the eroded polygon's)
    type: object
    required: [bound_mm, margin_mm, eroded_region_boxes]
    additionalProperties: false
    properties:
      bound_mm: {type: number, minimum: 0}
      margin_mm: {$ref: "#/$defs/number_or_null"}
      eroded_region_boxes: {type: integer, minimum: 0}
  chance:
    description: >-
      optional, `plan --chance`: the pre-grasp chosen by its estimated success over outline
      samples (grasp.chance); the plan's verdict, reason and pregrasp are its, the certified
      plan's verdict and reason are kept here
    type: object
    required: [accepted, reason, pregrasp, kind, success, interval, confirm_samples,
               ranked_success, samples, rests_on, candidates, certified_verdict,
               certified_reason]
    additionalProperties: false
    properties:
      accepted: {type: boolean}
      reason: {type: string}
      pregrasp:
        type: [object, "null"]
        required: [x_mm, y_mm, theta_rad, width_mm]
        additionalProperties: false
        properties:
          x_mm: {type: number}
          y_mm: {type: number}
          theta_rad: {type: number}
          width_mm: {type: number}
      kind: {enum: [certified cage, wide descent, null]}
      success:
        description: success fraction on the fresh confirmation samples
        type: number
        minimum: 0
        maximum: 1
      interval:
        description: its 95 % Wilson interval (low, high)
        type: array
        items: {type: number, minimum: 0, maximum: 1}
        minItems: 2
        maxItems: 2
      confirm_samples: {description: samples the estimate rests on, type: integer, minimum: 1}
      ranked_success: {type: number, minimum: 0, maximum: 1}
      samples: {description: K, the samples candidates were ranked on, type: integer, minimum: 1}
      rests_on: {description: the error model and the outcome model, type: string}
      candidates: {type: integer, minimum: 1}
      physics_check:
        description: >-
          MuJoCo picks of the chosen candidate on ranking samples that held, and how many were
          simulated (grasp.physics_check; 0 of 0 without the check)
        type: object
        required: [held, picks]
        additionalProperties: false
        properties:
          held: {type: integer, minimum: 0}
          picks: {type: integer, minimum: 0}
      elapsed_ms: {type: number}
      certified_verdict: {enum: [planned, rejected]}
      certified_reason: {type: string}
  proof:
    description: >
      certified answer for the pre-grasp (cage) or, for a rejected plan, the strongest one
      found over the candidates (escape, marginal, undecided); null when not certified
    enum: [cage, escape, marginal, undecided, null]
  margin_translation_mm:
    description: >
      object translation the certified pre-grasp tolerates before a finger may touch the
      object or the cage may break, on the certified fine map (mm)
    $ref: "#/$defs/number_or_null"
  margin_rotation_deg:
    description: object rotation about the hand centre tolerated likewise (deg)
    $ref: "#/$defs/number_or_null"
  certified_resolution_mm:
    description: finest box size of the grids the proof was decided on (mm)
    $ref: "#/$defs/number_or_null"
  certified_resolution_deg:
    description: finest θ box of the grids the proof was decided on (deg)
    $ref: "#/$defs/number_or_null"
  elapsed_ms:
    description: wall time of each planning phase
    type: object
    additionalProperties: {type: number}
  frames:
    description: >-
      optional: where the table lies in the arm base frame (mm), read by `cagepipe replay`
      before the capture's object pose or the configured place
    type: object
    required: [T_base_table]
    additionalProperties: false
    properties:
      T_base_table:
        type: array
        minItems: 4
        maxItems: 4
        items: {type: array, minItems: 4, maxItems: 4, items: {type: number}}
