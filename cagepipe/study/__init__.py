"""The formation study (paper, sections III-C and IV): caging rates, Wilson intervals, claims.

Modules in pipeline order: `formations` (the designs and their file), `shards` (caging tests of
a chunk of shapes and the shard file), `tables` (rates), `sizes` (caged against uncaged shape
sizes), `certification` (the certified sample of the caged verdicts, the certified rates and
the design-level proofs; it loads the certifier's kernels: not re-exported),
`claims` (the paper's claims), `summary` (what the viewer shows), `figures` (PNG, imports
matplotlib: not re-exported here).
"""

from cagepipe.stats import Z_95, wilson
from cagepipe.study.claim_rows import BAR_RATE, pooled_rate
from cagepipe.study.claims import claims, claims_file, write_claims
from cagepipe.study.formations import (
    FORMAT_VERSION,
    KINDS,
    StudyFormation,
    read_formations,
    study_formations,
    sweep_formations,
    write_formations,
)
from cagepipe.study.shards import (
    RESULT_COLUMNS,
    read_results,
    read_shard_metadata,
    run_shard,
    run_shard_file,
    shard_shapes,
    write_results,
)
from cagepipe.study.sizes import MEASURES, SMALL_QUANTILE, shape_sizes, size_tables
from cagepipe.study.summary import explain_failures, failure_examples, rates_by_formation
from cagepipe.study.tables import (
    ALL_SETS,
    BAND_POINTS,
    read_table,
    study_tables,
    sweep_tables,
    tables_file,
    write_tables,
)

__all__ = [
    "ALL_SETS",
    "BAND_POINTS",
    "BAR_RATE",
    "FORMAT_VERSION",
    "KINDS",
    "MEASURES",
    "RESULT_COLUMNS",
    "SMALL_QUANTILE",
    "Z_95",
    "StudyFormation",
    "claims",
    "claims_file",
    "explain_failures",
    "failure_examples",
    "pooled_rate",
    "rates_by_formation",
    "read_formations",
    "read_results",
    "read_shard_metadata",
    "read_table",
    "run_shard",
    "run_shard_file",
    "shape_sizes",
    "shard_shapes",
    "size_tables",
    "study_formations",
    "study_tables",
    "sweep_formations",
    "sweep_tables",
    "tables_file",
    "wilson",
    "write_claims",
    "write_formations",
    "write_results",
    "write_tables",
]
