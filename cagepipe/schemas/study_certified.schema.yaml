$schema: "https://json-schema.org/draft/2020-12/schema"
title: certified verdicts metadata
description: >-
  Metadata of certified verdicts, a chunk results/study/certified/{set}/{k}.parquet or the
  joined results/study/certified/verdicts.parquet, stored as JSON under the parquet
  schema-metadata key "cagepipe.certified". The rows are sampled caged verdicts of the study's
  shards (its columns) plus the columns of cagepipe.study.certification.verdicts.CERTIFIED_COLUMNS.
type: object
required: [version]
properties:
  version: {const: 1, description: format version; readers reject any other}
  grid:
    description: the C-space grid the verdicts were rerun on (from the shards)
    type: object
    required: [nx, ny, ntheta, extent_mm]
    properties:
      nx: {type: integer, minimum: 1}
      ny: {type: integer, minimum: 1}
      ntheta: {type: integer, minimum: 1}
      extent_mm: {type: number, exclusiveMinimum: 0}
  n_b: {type: integer, minimum: 0, description: caged when the largest region has more boxes}
  per_set: {type: integer, minimum: 1, description: verdicts drawn per set}
  seed: {type: integer, description: seed of the sample}
  chunk: {type: integer, minimum: 0, description: chunk of each set's sample in this file}
  chunk_size: {type: integer, minimum: 1, description: verdicts per chunk and set}
  retry_rounds: {type: integer, minimum: 0, description: round budget of the second pass (0 none)}
  chunks: {type: integer, minimum: 1, description: chunk files joined (verdicts.parquet only)}
