"""Certified pre-grasp selection: the candidate regions of the hand's widths, each certified
on refined grids (`caging.certify`), and the proven cage with the largest certified margin.

Candidates are the largest caging region of each width on the coarse maps when it has more
than n_b boxes, largest first;
each is seeded at its optimal configuration (`clearance.optimal_configuration`) when that is
collision-free for the exact polygon. A certified candidate's pre-grasp is the configuration
of its proven component with the largest certified margin (`certify.best_configuration`):
translation (mm) and rotation (deg) the object may make before a finger may touch it or the
cage may break, both on the certified fine map.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from cagepipe.caging.certify import (
    CAGE,
    ESCAPE,
    MARGINAL,
    MARGINAL_FACTOR,
    UNDECIDED,
    Certificate,
    Margins,
    Refinement,
    best_configuration,
    certify,
    workspace_gap_mm,
)
from cagepipe.caging.clearance import CagingConfiguration, optimal_configuration
from cagepipe.grasp.maps import HandMaps


@dataclass(frozen=True, eq=False)
class Candidate:
    """One certified candidate region.

    Attributes
    ----------
    width_index : int
        Index into maps.widths_mm.
    region : int
        Coarse region id at that width (1 = largest).
    certificate : Certificate
    configuration : CagingConfiguration or None
        The pre-grasp (grid frame) with the largest certified margin (proven cages only).
    margins : Margins or None
    """

    width_index: int
    region: int
    certificate: Certificate
    configuration: CagingConfiguration | None
    margins: Margins | None

    @property
    def score_mm(self) -> float:
        """min(translation margin, reach × rotation margin, exact clearance) in mm (0 unless
        a proven cage): the combined conservative clearance of the pre-grasp."""
        return 0.0 if self.configuration is None else float(self.configuration.clearance_mm)


def certified_candidates(
    maps: HandMaps,
    *,
    refinement: Refinement | None = None,
    max_candidates: int = 8,
    max_cages: int = 2,
    second_pass_rounds: int = 64,
) -> list[Candidate]:
    """Certify the coarse candidate regions of `maps`, largest first.

    Stops after `max_candidates` certifications or `max_cages` proven cages, whichever comes
    first. When none is a proven cage, the undecided candidates are certified again with
    `second_pass_rounds` leak rounds (at least the refinement's), largest first, until
    `max_cages` are proven; an undecided one whose every way out crosses boxes with no free
    configuration found (`Certificate.blocked_clearance_mm`) is not tried again. Returns
    every candidate certified, in that order (a second pass replaces a candidate's answer).
    """
    refinement = Refinement() if refinement is None else refinement
    pool = []
    for k, sizes in enumerate(maps.regions):
        # the hand is symmetric under a half turn: the next region is most often the
        # largest one turned by π, so only the largest region of a width is a candidate
        if len(sizes) and sizes[0] > maps.n_b:
            pool.append((int(sizes[0]), k, 1))
    pool.sort(key=lambda item: (-item[0], item[1], item[2]))
    out: list[Candidate] = []
    seeds: list[np.ndarray] = []
    for _, k, region in pool:
        if len(out) >= max_candidates or sum(c.configuration is not None for c in out) >= max_cages:
            break
        formation = maps.formation(k)
        component = maps.width_map(k).component(region)
        seed = optimal_configuration(component, maps.grid, formation, maps.local_polygon)
        if seed.exact_clearance_mm <= 0:
            continue
        q0 = np.array([seed.x_mm, seed.y_mm, seed.theta_rad])
        out.append(_candidate(maps, k, region, q0, refinement))
        seeds.append(q0)
    rounds = max(second_pass_rounds, refinement.max_rounds)
    if any(c.configuration is not None for c in out) or rounds == refinement.max_rounds:
        return out
    patient = dataclasses.replace(refinement, max_rounds=rounds)
    cages = 0
    for n, c in enumerate(out):
        cert = c.certificate
        if cages >= max_cages or cert.proof != UNDECIDED or cert.blocked_clearance_mm is not None:
            continue
        out[n] = _candidate(maps, c.width_index, c.region, seeds[n], patient)
        cages += out[n].configuration is not None
    return out


def _candidate(
    maps: HandMaps, k: int, region: int, q0: np.ndarray, refinement: Refinement
) -> Candidate:
    """Certify configuration q0 at width index k; a proven cage gets its best pre-grasp."""
    formation = maps.formation(k)
    cert = certify(maps.local_polygon, formation, q0, grid=maps.grid, refinement=refinement)
    configuration, margin = None, None
    if cert.proof == CAGE and cert.region is not None and cert.region.free.any():
        q, margin = best_configuration(cert.region)
        configuration = _configuration(maps, k, q, margin)
    return Candidate(k, region, cert, configuration, margin)


def _configuration(maps: HandMaps, k: int, q: np.ndarray, margin: Margins) -> CagingConfiguration:
    formation = maps.formation(k)
    exact = float(workspace_gap_mm(maps.local_polygon, formation, q))
    rotation_mm = formation.reach_mm * np.radians(margin.rotation_deg)
    combined = min(margin.translation_mm, rotation_mm, exact)
    box = maps.grid.box_of(float(q[0]), float(q[1]), float(q[2]))
    return CagingConfiguration(
        box, float(q[0]), float(q[1]), float(q[2]) % (2 * np.pi), combined, combined, exact
    )


def best_candidate(candidates: list[Candidate]) -> Candidate | None:
    """The proven cage with the largest certified margin, or None."""
    cages = [c for c in candidates if c.configuration is not None]
    if not cages:
        return None
    return max(cages, key=lambda c: c.score_mm)


def rejection(maps: HandMaps, candidates: list[Candidate]) -> str:
    """One sentence for a plan none of whose candidates is a proven cage, naming each
    candidate's answer: escape with its narrowest gap and where, undecided with the level
    reached (and the overlap left, when every way out crosses boxes with none free found)."""
    if not candidates:
        return (
            f"no certifiable candidate: no caging region of more than n_b = {maps.n_b} boxes "
            f"has a collision-free optimal configuration"
        )
    parts = []
    for c in candidates:
        cert = c.certificate
        width = f"w = {maps.widths_mm[c.width_index]:g} mm"
        if cert.proof == ESCAPE:
            e = cert.escape
            x, y, th = e.narrowest_at
            parts.append(
                f"{width} escapes (narrowest gap {e.narrowest_gap_mm:.3f} mm at x = {x:.2f}, "
                f"y = {y:.2f} mm, θ = {np.degrees(th):.1f}°)"
            )
        elif cert.proof == MARGINAL:
            parts.append(
                f"{width} marginal: an escape for fingers thinner by "
                f"{-cert.marginal_gap_mm:.4f} mm (≤ {MARGINAL_FACTOR:g}·δ, δ = {cert.delta_mm} mm)"
            )
        elif cert.proof == UNDECIDED:
            level = cert.level
            text = (
                f"{width} undecided at {level.cell_mm:.3g} mm / {np.degrees(level.dtheta_rad):.3g}°"
            )
            if cert.blocked_clearance_mm is not None:
                text += (
                    f" (every way out crosses boxes where the best configuration found still "
                    f"overlaps by {-cert.blocked_clearance_mm:.4f} mm)"
                )
            parts.append(text)
        else:
            parts.append(f"{width} a proven cage with no certainly-free box")
    return f"no proven cage: {'; '.join(parts)}"


def plan_fields(candidates: list[Candidate] | None, chosen: Candidate | None) -> dict:
    """The plan file's certification fields (all null when certification was not asked for)."""
    out = {
        "proof": None,
        "margin_translation_mm": None,
        "margin_rotation_deg": None,
        "certified_resolution_mm": None,
        "certified_resolution_deg": None,
    }
    if candidates is None:
        return out
    if chosen is not None:
        cert = chosen.certificate
        out["proof"] = CAGE
        out["margin_translation_mm"] = chosen.margins.translation_mm
        out["margin_rotation_deg"] = chosen.margins.rotation_deg
    elif candidates:
        escapes = [c for c in candidates if c.certificate.proof == ESCAPE]
        marginal = [c for c in candidates if c.certificate.proof == MARGINAL]
        cert = (escapes or marginal or candidates)[0].certificate
        out["proof"] = ESCAPE if escapes else MARGINAL if marginal else UNDECIDED
    else:
        return out
    out["certified_resolution_mm"] = cert.level.cell_mm
    out["certified_resolution_deg"] = float(np.degrees(cert.level.dtheta_rad))
    return out
