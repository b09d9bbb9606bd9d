$schema: "https://json-schema.org/draft/2020-12/schema"
title: perceived polygon (results/polygons/{capture}.json, written by `cagepipe perceive`)
description: >
  The target of an SR4000 capture, top view, in mm. `vertices` are in the object frame (the arm
  base frame's axes, origin at `pose`); `vertices_base_mm` are the same vertices in the arm base
  (table) frame named by `frame` (z up, plate at z = 0). `vertices` makes the file a valid input
  of `cagepipe cage --polygon`.
type: object
required: [version, capture, frame, verdict, point_counts, quality, elapsed_ms]
properties:
  version:
    description: format version; readers reject other versions
    const: 2
  capture:
    description: capture name (file stem)
    type: string
  frame:
    description: frame id of the arm base (the camera transform's parent)
    type: string
  verdict:
    description: '"target" with a polygon, or "no_target" with a reason'
    enum: [target, no_target]
  reason:
    description: why there is no target
    type: string
  vertices:
    description: polygon [[x, y], ...] in mm, object frame (base axes, origin at pose)
    type: array
    minItems: 3
    items: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
  vertices_base_mm:
    description: the polygon in the arm base frame, mm
    type: array
    minItems: 3
    items: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
  vertex_covariance_mm2:
    description: >-
      covariance of each vertex of vertices_base_mm (N × 2 × 2, mm², base frame): the
      model-based fit's (quality.outline_method refined), or isotropic with standard deviation
      error_bound_mm / 1.96 (fallback); read it with `sensing.polygon_file.vertex_covariance_mm2`
    type: array
    minItems: 3
    items:
      type: array
      minItems: 2
      maxItems: 2
      items: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
  pose:
    description: T_base_object (translation on the plate, no rotation) and object height
    type: object
    required: [x_mm, y_mm, theta_rad, height_mm]
    properties:
      x_mm: {type: number, description: polygon centroid x in the base frame}
      y_mm: {type: number, description: polygon centroid y in the base frame}
      theta_rad: {type: number, description: rotation of the object frame (always 0)}
      height_mm: {type: number, description: median top height above the fitted plate}
      principal_axis_rad: {type: number, description: angle of the mask's principal axis}
  point_counts:
    description: points over all frames at each stage
    type: object
    required: [frames, frames_used, valid, plane, above_plane, target]
    additionalProperties: {type: integer, minimum: 0}
  quality:
    description: plane fit (rms, inlier fraction, tilt, plate z), height spread, enclosing diameter, area, vertices, simplification error, pixel footprint, inside density, outline_method (refined | fallback) with outline_fallback_reason, error_bound_mm (calibrated bound of the refined outline, or the fused top view's bound with frame_residual_rms_mm, fused_sigma_mm, bound_frames), the fit's figures (fit_reduced_chi2, fit_pixels, fit_evaluations, fit_range_bias_mm, fit_depth_sigma_mm) and, for simulated captures, boundary_p95_perceived_to_true_mm and boundary_p95_true_to_perceived_mm
    type: object
  elapsed_ms:
    description: perception time of the capture
    type: number
allOf:
  - if: {properties: {verdict: {const: target}}}
    then: {required: [vertices, vertices_base_mm, vertex_covariance_mm2, pose]}
    else: {required: [reason]}
