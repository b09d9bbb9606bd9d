$schema: "https://json-schema.org/draft/2020-12/schema"
title: design proofs metadata
description: >-
  Metadata of design-level certification, a chunk
  results/study/certified_design/{set}/{design}/{k}.parquet or the joined
  results/study/certified_design/shapes.parquet, stored as JSON under the parquet
  schema-metadata key "cagepipe.certified_design". One row a sampled shape and design, columns
  cagepipe.study.certification.designs.DESIGN_COLUMNS.
type: object
required: [version]
properties:
  version: {const: 2, description: format version; readers reject any other}
  grid:
    description: the C-space grid the shapes' tests were rerun on (from the shards)
    type: object
    required: [nx, ny, ntheta, extent_mm]
    properties:
      nx: {type: integer, minimum: 1}
      ny: {type: integer, minimum: 1}
      ntheta: {type: integer, minimum: 1}
      extent_mm: {type: number, exclusiveMinimum: 0}
  n_b: {type: integer, minimum: 0, description: caged when the largest region has more boxes}
  design:
    description: "'basic' (the basic design's formations) or a one-actuator row 'h<mm>'"
    type: string
    pattern: "^(basic|h[0-9]+(\\.[0-9]+)?)$"
  per_set: {type: integer, minimum: 1, description: shapes drawn per set}
  seed: {type: integer, description: seed of the shape sample}
  chunk: {type: integer, minimum: 0, description: chunk of each set's sample in this file}
  chunk_size: {type: integer, minimum: 1, description: shapes per chunk and set}
  retry_rounds: {type: integer, minimum: 0, description: round budget of the second pass (0 none)}
  method: {enum: [boxes, slabs], description: the certifier (caging.certify.answers.METHODS)}
  delta_mm: {type: [number, "null"], description: its tolerance δ (mm; null none)}
  chunks: {type: integer, minimum: 1, description: chunk files joined (shapes.parquet only)}
