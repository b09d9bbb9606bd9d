"""The file contracts of the pipeline as JSON Schemas, packaged with the code.

One schema a file kind: ``plan`` (grasp plans), ``polygon`` (perceived polygons), ``shape_set``
(shape-set metadata), ``study`` (the study's formation list), ``study_shard`` (a shard's
metadata), ``study_certified`` (certified verdicts' metadata), ``study_certified_design``
(design proofs' metadata), ``replay_report`` (a replay's report). Writers and readers both
call `check`, so a file that breaks its contract is refused where it is made and where it is
used.
"""

from __future__ import annotations

import functools
from importlib import resources

import jsonschema
import yaml

from cagepipe.errors import CagepipeError, InputFileError

NAMES = (
    "plan",
    "polygon",
    "shape_set",
    "study",
    "study_shard",
    "study_certified",
    "study_certified_design",
    "replay_report",
)


@functools.cache
def schema(name: str) -> dict:
    """The decoded schema `name` (one of `NAMES`)."""
    if name not in NAMES:
        raise InputFileError(f"unknown file contract {name!r}; valid: {', '.join(NAMES)}")
    text = resources.files(__package__).joinpath(f"{name}.schema.yaml").read_text()
    return yaml.safe_load(text)


@functools.cache
def _validator(name: str) -> jsonschema.protocols.Validator:
    s = schema(name)
    cls = jsonschema.validators.validator_for(s)
    cls.check_schema(s)
    return cls(s)


def check(
    obj: object, name: str, *, source: str, error: type[CagepipeError] = InputFileError
) -> object:
    """`obj` when it satisfies contract `name`; else `error` naming `source`, where and why."""
    problem = jsonschema.exceptions.best_match(_validator(name).iter_errors(obj))
    if problem is not None:
        where = "/".join(str(p) for p in problem.absolute_path) or "(top level)"
        raise error(f"{source}: not a valid {name.replace('_', ' ')} at {where}: {problem.message}")
    return obj
