"""Robustness of grasping by caging under SR4000 noise, against a force-closure baseline.

Modules in the order of the experiment: `objects` (the seeded object mix and its file),
`options` (the settings), `conditions` (the error factors), `methods` (each method's grasp
planned on what it sees), `trials` (plan and score every trial of one object; its docstring
describes the experiment), `scoring` (the criteria on
the true object, geometric and physics), `summary` (rates, intervals, paired tests, coverage,
claims), `figures`.
"""

from cagepipe.robustness.conditions import CONDITIONS, Condition, conditions
from cagepipe.robustness.objects import (
    DEMO_DIAMETER_MM,
    DEMO_NAMES,
    FORMAT_VERSION,
    KINDS,
    TargetObject,
    object_ids,
    object_set,
    read_objects,
    write_objects,
)
from cagepipe.robustness.options import RobustnessOptions, options_json
from cagepipe.robustness.scoring import (
    ANTIPODAL_CRITERIA,
    CAGING_CRITERIA,
    CRITERIA,
    GEOMETRIC_METHODS,
    METHODS,
    SCORINGS,
    CagingScore,
    TrueCages,
    criteria_of,
    score_caging,
    score_physics,
    true_maps,
)
from cagepipe.robustness.summary import (
    claims,
    coverage,
    paired_tests,
    rates,
    scored,
    success_by_level,
    summarise,
    write_csv,
)
from cagepipe.robustness.trials import (
    TABLE_XY_MM,
    TrialRecord,
    read_trials,
    run_object,
    run_object_file,
    write_trials,
)

__all__ = [
    "ANTIPODAL_CRITERIA",
    "CAGING_CRITERIA",
    "CONDITIONS",
    "CRITERIA",
    "DEMO_DIAMETER_MM",
    "DEMO_NAMES",
    "FORMAT_VERSION",
    "GEOMETRIC_METHODS",
    "KINDS",
    "METHODS",
    "SCORINGS",
    "TABLE_XY_MM",
    "CagingScore",
    "Condition",
    "RobustnessOptions",
    "TargetObject",
    "TrialRecord",
    "TrueCages",
    "claims",
    "conditions",
    "coverage",
    "criteria_of",
    "object_ids",
    "object_set",
    "options_json",
    "paired_tests",
    "rates",
    "read_objects",
    "read_trials",
    "run_object",
    "run_object_file",
    "score_caging",
    "score_physics",
    "scored",
    "success_by_level",
    "summarise",
    "true_maps",
    "write_csv",
    "write_objects",
    "write_trials",
]
