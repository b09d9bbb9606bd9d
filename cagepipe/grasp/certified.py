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

from dataclasses import dataclass

import numpy as np

from cagepipe.caging.certify import (
    CAGE,
    ESCAPE,
    UNDECIDED,
    Certificate,
    Margins,
    Refinement,
    best_configuration,
    certify,
    exact_clearance,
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
) -> list[Candidate]:
    """Certify the coarse candidate regions of `maps`, largest first.

    Stops after `max_candidates` certifications or `max_cages` proven cages, whichever comes
    first. Returns every candidate certified, in that order.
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
    cages = 0
    for _, k, region in pool:
        if len(out) >= max_candidates or cages >= max_cages:
            break
        formation = maps.formation(k)
        component = maps.width_map(k).component(region)
        seed = optimal_configuration(component, maps.grid, formation, maps.local_polygon)
        if seed.exact_clearance_mm <= 0:
            continue
        q0 = np.array([seed.x_mm, seed.y_mm, seed.theta_rad])
        cert = certify(maps.local_polygon, formation, q0, grid=maps.grid, refinement=refinement)
        configuration, margin = None, None
        if cert.proof == CAGE and cert.region is not None and cert.region.free.any():
            q, margin = best_configuration(cert.region)
            configuration = _configuration(maps, k, q, margin)
            cages += 1
        out.append(Candidate(k, region, cert, configuration, margin))
    return out


def _configuration(maps: HandMaps, k: int, q: np.ndarray, margin: Margins) -> CagingConfiguration:
    formation = maps.formation(k)
    exact = float(exact_clearance(maps.local_polygon, formation, q))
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
    """One sentence for a plan none of whose candidates is a proven cage."""
    if not candidates:
        return (
            f"no certifiable candidate: no caging region of more than n_b = {maps.n_b} boxes "
            f"has a collision-free optimal configuration"
        )
    escapes = [c for c in candidates if c.certificate.proof == ESCAPE]
    if escapes:
        parts = []
        for c in escapes:
            e = c.certificate.escape
            x, y, th = e.narrowest_at
            parts.append(
                f"w = {maps.widths_mm[c.width_index]:g} mm (narrowest gap "
                f"{e.narrowest_gap_mm:.3f} mm at x = {x:.2f}, y = {y:.2f} mm, "
                f"θ = {np.degrees(th):.1f}°)"
            )
        undecided = [c for c in candidates if c.certificate.proof == UNDECIDED]
        tail = f"; {len(undecided)} undecided at the floor" if undecided else ""
        return (
            f"no proven cage: proven escapes at {', '.join(parts)}{tail}{_blocked(maps, undecided)}"
        )
    level = candidates[-1].certificate.level
    return (
        f"no proven cage: {len(candidates)} candidate regions undecided at the floor "
        f"{level.cell_mm:.3g} mm / {np.degrees(level.dtheta_rad):.3g}°{_blocked(maps, candidates)}"
    )


def _blocked(maps: HandMaps, candidates: list[Candidate]) -> str:
    """Clause naming the undecided candidates whose every way out crosses boxes with no free
    configuration found, with the overlap left there."""
    parts = [
        f"w = {maps.widths_mm[c.width_index]:g} mm (every way out crosses boxes where the best "
        f"configuration found still overlaps by {-c.certificate.blocked_clearance_mm:.4f} mm)"
        for c in candidates
        if c.certificate.proof == UNDECIDED and c.certificate.blocked_clearance_mm is not None
    ]
    return f"; closed only by sub-floor overlaps at {', '.join(parts)}" if parts else ""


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
        cert = (escapes or candidates)[0].certificate
        out["proof"] = ESCAPE if escapes else UNDECIDED
    else:
        return out
    out["certified_resolution_mm"] = cert.level.cell_mm
    out["certified_resolution_deg"] = float(np.degrees(cert.level.dtheta_rad))
    return out
