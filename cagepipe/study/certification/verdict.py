"""One caged verdict's certification: the caging test rerun, then the certifier's passes."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

from cagepipe.caging.certify import Refinement, certify_verdict
from cagepipe.caging.cspace import OfflineMap
from cagepipe.caging.regions import CageResult, cage_test
from cagepipe.errors import CagepipeError, InputFileError
from cagepipe.geometry.formation import Formation
from cagepipe.geometry.polygon import Polygon

PROOFS = ("cage", "escape", "marginal", "undecided")
"""The certifier's answers (marginal: with a tolerance δ); a verdict whose region has no
collision-free seed, or whose certification failed, counts as 'undecided'."""

PROOF_ONLY = Refinement(polish_levels=0)
"""The certifier's default schedule without the polish of a proven cage (margins, not proof)."""

VERDICT_FAILURES = (CagepipeError, ArithmeticError, LookupError, ValueError, MemoryError)
"""Failures of one verdict's certification that are recorded (an error message), not raised,
so that one bad verdict does not end a chunk of hundreds."""


def retry_refinement(refinement: Refinement, rounds: int) -> Refinement | None:
    """The second pass's schedule: `refinement` with `rounds` leak rounds, or None when that
    is no more than the first pass's."""
    return replace(refinement, max_rounds=rounds) if rounds > refinement.max_rounds else None


@dataclass
class VerdictCertification:
    """A caged verdict's certification so far.

    result: the caging test rerun on the map's grid (None until run); fields: the certifier's
    figures of the last pass (`certify_verdict`; empty when the last attempt failed); passes:
    certifier passes completed; error: message of the failure, else empty.
    """

    result: CageResult | None = None
    fields: dict = field(default_factory=dict)
    passes: int = 0
    error: str = ""

    @property
    def proof(self) -> str:
        """The answer, one of `PROOFS` (no seed or a failure: 'undecided')."""
        proof = self.fields.get("proof")
        return proof if proof in PROOFS else "undecided"


def certify_caged(
    polygon: Polygon,
    formation: Formation,
    omap: OfflineMap,
    *,
    n_b: int,
    refinements: Sequence[Refinement | None],
    label: str,
    so_far: VerdictCertification | None = None,
) -> VerdictCertification:
    """Certify a caged verdict with `refinements` in turn: the first always, each further one
    (None: stop) only while the answer is 'undecided'.

    The caging test is rerun on `omap` once (kept in `so_far` when given, which is updated);
    a verdict it no longer cages, or a certification that fails (`VERDICT_FAILURES`), is
    recorded in `error` with empty fields. `label` names the verdict in messages.
    """
    c = so_far if so_far is not None else VerdictCertification()
    try:
        if c.result is None:
            c.result = cage_test(polygon, omap, n_b=n_b)
            if not c.result.caged:
                raise InputFileError(
                    f"{label} is not caged on {omap.grid} (the shards and the grid disagree)"
                )
        for k, refinement in enumerate(refinements):
            if refinement is None or (k > 0 and c.fields["proof"] != "undecided"):
                break
            c.fields = certify_verdict(polygon, formation, c.result, refinement=refinement)
            c.passes += 1
        c.error = ""
    except VERDICT_FAILURES as exc:
        c.fields, c.error = {}, f"{type(exc).__name__}: {exc}"
    return c
