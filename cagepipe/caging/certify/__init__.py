"""Multi-resolution cage certification: proven cage, proven escape, or (to a tolerance δ)
marginal, else undecided at a floor.

The coarse caging test decides at box centres (plain rule: false cages through sub-box
passages) or with whole-box margins on one coarse grid (certified rule: true cages rejected).
The certifier decides one candidate configuration q0 of the formation (collision-free, in
the polygon's frame) on grids refined from the coarse one by halving the box size c and the
θ box Δθ, level by level, until the answer is proven or the floor is reached.

Boxes of level ℓ nest in the coarse grid's boxes: box (t, i, j) spans
x ∈ -L + [i, i+1]·c_ℓ, y ∈ -L + [j, j+1]·c_ℓ, θ ∈ -Δθ₀/2 + [t, t+1]·Δθ_ℓ (θ periodic).
Over a box, finger k's centre stays within ρ_k = (c_ℓ/2)·√2 + 2|f_k|·sin(Δθ_ℓ/4) of where
the box centre puts it. With g(p) = signed distance of p to the exact polygon minus r_f
(1-Lipschitz, negative where the finger disc at p overlaps the object):

- a box is a *wall* when g ≤ -ρ_k for some finger k (every configuration in it collides);
- a box is *certainly free* when g ≥ ρ_k for every finger (every configuration in it is free);
- otherwise it is *uncertain*.

A box whose centre is farther than R_far = R_obj + reach + r_f + c_ℓ from the polygon's
centroid is *far*: every configuration in it, and on the ray outwards from it, is free, so
reaching a far box means reaching infinity.

With a tolerance δ (`Refinement.delta_mm`) walls are boxes where fingers thinner by δ collide,
so a proven cage holds for them; the floor follows from δ, and a leak through floor boxes with
no exact escape is MARGINAL: an escape proven for fingers thinner by less than
`MARGINAL_FACTOR`·δ. Nothing is left undecided by the grids. The box budgets and the rounds
may still stop a search; then an exact path for fingers thinner by c·δ through one of the last
leaks still proves MARGINAL, and only without one is the answer UNDECIDED.

Modules, one concept each: `answers` (proofs, schedule, certificate), `options` (config
section ``certify``), `field` (the distance lattice, exact workspace gaps), `block_table`
(where a block of boxes is stored), `kernels` and `sweep_kernels` (numba, over one structured
argument each), `partition` (levels and box statuses), `sweep` (the search kept from round
to round), `exact_escape` (exact paths through a chain of boxes), `rounds` (`certify`) and
`certified_margins`; `slabs` (`certify_slabs`) decides on exact θ-slabs instead of boxes
(δ-complete: cage, escape or marginal, never undecided).
"""

from cagepipe.caging.certify.answers import (
    CAGE,
    ESCAPE,
    MARGINAL,
    MARGINAL_FACTOR,
    UNDECIDED,
    Certificate,
    CertifyError,
    Refinement,
    Region,
)
from cagepipe.caging.certify.certified_margins import Margins, best_configuration, margins
from cagepipe.caging.certify.field import free_in_box, workspace_gap_mm
from cagepipe.caging.certify.levels import FREE, UNCERTAIN, WALL, Level
from cagepipe.caging.certify.rounds import certify, certify_verdict
from cagepipe.caging.certify.slabs import SlabCertificate, certify_slabs

__all__ = [
    "CAGE",
    "ESCAPE",
    "FREE",
    "MARGINAL",
    "MARGINAL_FACTOR",
    "UNCERTAIN",
    "UNDECIDED",
    "WALL",
    "Certificate",
    "CertifyError",
    "Level",
    "Margins",
    "Refinement",
    "Region",
    "SlabCertificate",
    "best_configuration",
    "certify",
    "certify_slabs",
    "certify_verdict",
    "free_in_box",
    "margins",
    "workspace_gap_mm",
]
