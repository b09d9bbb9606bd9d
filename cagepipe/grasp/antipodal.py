"""The force-closure baseline: a two-finger parallel-jaw antipodal grasp with a friction-cone check.

The grasp a user would pick instead of caging: two round jaw fingers (discs of radius r_f, as
the caging hand's poles) open across the object, come down beside it, and close along one line.

Closing. The grasp is a closing line through centre (x, y) with direction u = (cos θ, sin θ) and
an opening: the finger-centre distance at approach. Finger + starts at centre + u·opening/2 and
moves along −u, finger − starts at centre − u·opening/2 and moves along +u, each until its disc
first touches the object (exact: the earliest entry of the disc centre's path into the edges'
capsules of radius r_f) or until the finger-centre distance has closed to the hand's smallest
width. The contact point is where the disc touches: the foot on an edge (a face contact; the
normal is the edge's), or a vertex (a corner contact; the object has no normal there, so the
contact normal is the round finger's, from the vertex to the disc centre).

Friction. The two contacts p+, p- hold the object (antipodal, force closure in the plane,
Nguyen 1988) when the line joining them lies inside both friction cones: at each contact the
angle between the squeezing direction (towards the other contact) and the inward normal is at
most atan(μ). On a corner, a lateral offset δ of the finger tilts its normal by asin(δ/r_f):
a corner grasp passes only when the finger meets the corner nearly head-on.

Planning (on the perceived, noisy polygon): every closing line of a set of directions (θ step)
and offsets across the polygon (offset step) is closed from outside the polygon; a candidate is
kept when both fingers touch, the contacts pass the friction check, the closed finger-centre
distance is at least the smallest width and the approach opening (closed distance + twice the
approach margin) at most the largest. Score: friction margin in degrees (atan μ minus the worse
contact angle), minus 0.5 °/mm times the distance of the closing line from the polygon's
centroid (a grasp far from the centre of mass twists the object), minus 10° per corner contact
(a user prefers faces: a corner grasp holds only head-on); the best-scoring candidate is the
plan.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cagepipe.errors import PlanError
from cagepipe.geometry.parallel_jaw import ParallelJaw
from cagepipe.geometry.polygon import Polygon

_EPS_MM = 1e-9
_CENTROID_WEIGHT_DEG_PER_MM = 0.5
_CORNER_PENALTY_DEG = 10.0


@dataclass(frozen=True)
class JawGrasp:
    """Where the jaws come down and along which line they close.

    Attributes
    ----------
    x_mm, y_mm : float
        Centre of the closing line (table frame).
    theta_rad : float
        Direction of the closing line.
    opening_mm : float
        Finger-centre distance at approach.
    """

    x_mm: float
    y_mm: float
    theta_rad: float
    opening_mm: float

    def fingers_mm(self) -> np.ndarray:
        """(2, 2) finger centres at approach: finger + then finger −."""
        u = np.array([np.cos(self.theta_rad), np.sin(self.theta_rad)])
        c = np.array([self.x_mm, self.y_mm])
        return np.stack([c + u * self.opening_mm / 2, c - u * self.opening_mm / 2])

    def moved(self, dx_mm: float, dy_mm: float, dtheta_rad: float) -> JawGrasp:
        """The same grasp executed with a pose error."""
        return JawGrasp(
            self.x_mm + dx_mm, self.y_mm + dy_mm, self.theta_rad + dtheta_rad, self.opening_mm
        )


@dataclass(frozen=True)
class Closing:
    """What happens when the jaws close on a polygon.

    Attributes
    ----------
    collision_free : bool
        Both fingers clear the polygon at approach.
    touched : (2,) bool ndarray
        Finger + / − touched the object before the jaws were closed.
    contacts_mm : (2, 2) float64 ndarray
        Contact points (NaN where a finger did not touch).
    centres_mm : (2, 2) float64 ndarray
        Finger centres at contact (or where the finger stopped).
    corner : (2,) bool ndarray
        The contact is at a polygon vertex.
    angle_rad : (2,) float64 ndarray
        Angle between the squeezing line (towards the other contact) and the contact's inward
        normal (NaN when the grasp has fewer than two contacts).
    cone_half_angle_rad : float
        atan(μ) used.
    """

    collision_free: bool
    touched: np.ndarray
    contacts_mm: np.ndarray
    centres_mm: np.ndarray
    corner: np.ndarray
    angle_rad: np.ndarray
    cone_half_angle_rad: float

    @property
    def contacts(self) -> bool:
        """Both fingers touch the object."""
        return bool(self.collision_free and self.touched.all())

    @property
    def in_friction_cone(self) -> bool:
        """Both contacts pass the friction-cone check."""
        return bool(self.contacts and np.all(self.angle_rad <= self.cone_half_angle_rad))

    @property
    def margin_rad(self) -> float:
        """atan(μ) minus the worse contact angle (−inf without two contacts)."""
        if not self.contacts:
            return -np.inf
        return float(self.cone_half_angle_rad - np.max(self.angle_rad))

    @property
    def held(self) -> bool:
        """Collision-free approach, two contacts, both within the friction cone."""
        return self.in_friction_cone


@dataclass(frozen=True)
class AntipodalPlan:
    """The best antipodal grasp on a polygon, or none.

    Attributes
    ----------
    grasp : JawGrasp or None
    closing : Closing or None
        The planned closing on the polygon it was planned on.
    score : float
        Friction margin (°) − 0.5 °/mm × centroid offset − 10° per corner contact (−inf when
        nothing was found).
    candidates, feasible : int
        Closing lines tried, and those that passed every check.
    reason : str
    """

    grasp: JawGrasp | None
    closing: Closing | None
    score: float
    candidates: int
    feasible: int
    reason: str

    @property
    def planned(self) -> bool:
        """A grasp was found."""
        return self.grasp is not None


def _edges(polygon: Polygon) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Non-degenerate edges (a, b) and their outward unit normals, each (E, 2)."""
    v = polygon.vertices_mm
    a, b = v, np.roll(v, -1, axis=0)
    e = b - a
    length = np.hypot(e[:, 0], e[:, 1])
    keep = length > _EPS_MM
    a, b, e, length = a[keep], b[keep], e[keep], length[keep]
    x, y = v[:, 0], v[:, 1]
    ccw = np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)) > 0
    normal = np.c_[e[:, 1], -e[:, 0]] / length[:, None]
    return a, b, normal if ccw else -normal


def _interval(p0: np.ndarray, dp: np.ndarray, lo: float | np.ndarray, hi: float | np.ndarray):
    """Parameters s where lo <= p0 + s·dp <= hi, as (start, end) arrays (empty: start > end)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        s_lo, s_hi = (lo - p0) / dp, (hi - p0) / dp
    moving = np.abs(dp) > _EPS_MM
    inside = (p0 >= lo) & (p0 <= hi)
    start = np.where(moving, np.minimum(s_lo, s_hi), np.where(inside, -np.inf, np.inf))
    end = np.where(moving, np.maximum(s_lo, s_hi), np.where(inside, np.inf, -np.inf))
    return start, end


def _first_touch(
    a: np.ndarray,
    b: np.ndarray,
    start: np.ndarray,
    direction: np.ndarray,
    radius: float,
    travel: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Earliest travel at which discs moving along lines meet any edge's capsule.

    Parameters
    ----------
    a, b : (E, 2) float64 ndarray
        Edge end points.
    start, direction : (L, 2) float64 ndarray
        Start and unit direction of each disc centre's path.
    radius : float
    travel : (L,) float64 ndarray
        Path lengths.

    Returns
    -------
    s : (L,) float64 ndarray
        Travel at first contact (inf: none within `travel`; 0: overlapping at the start).
    edge : (L,) int64 ndarray
        Edge of a face contact (−1 otherwise).
    vertex : (L,) int64 ndarray
        Edge whose start point `a` is the vertex of a corner contact (−1 otherwise).
    """
    e = b - a
    length = np.hypot(e[:, 0], e[:, 1])
    t_hat = e / length[:, None]
    n_hat = np.c_[-t_hat[:, 1], t_hat[:, 0]]
    rel = start[:, None, :] - a[None, :, :]  # (L, E, 2)
    lo1, hi1 = _interval(np.einsum("lek,ek->le", rel, n_hat), direction @ n_hat.T, -radius, radius)
    lo2, hi2 = _interval(
        np.einsum("lek,ek->le", rel, t_hat), direction @ t_hat.T, 0.0, length[None, :]
    )
    lo = np.maximum(np.maximum(lo1, lo2), 0.0)
    hi = np.minimum(np.minimum(hi1, hi2), travel[:, None])
    face = np.where(lo <= hi, lo, np.inf)  # (L, E)
    # discs at the edges' start points (together: every vertex once)
    half_b = np.einsum("lek,lk->le", rel, direction)
    disc = half_b**2 - (np.einsum("lek,lek->le", rel, rel) - radius**2)
    root = np.sqrt(np.maximum(disc, 0.0))
    lo_v = np.maximum(-half_b - root, 0.0)
    hi_v = np.minimum(-half_b + root, travel[:, None])
    corner = np.where((disc >= 0) & (lo_v <= hi_v), lo_v, np.inf)
    edge = np.argmin(face, axis=1)
    vertex = np.argmin(corner, axis=1)
    rows = np.arange(len(start))
    s_face, s_corner = face[rows, edge], corner[rows, vertex]
    s = np.minimum(s_face, s_corner)
    # a face entry inside the edge wins a tie with a corner at the same point
    at = start + np.where(np.isfinite(s_face), s_face, 0.0)[:, None] * direction
    foot = np.einsum("lk,lk->l", at - a[edge], t_hat[edge])
    inner = (foot > 1e-6) & (foot < length[edge] - 1e-6)
    is_face = np.isfinite(s_face) & (s_face <= s_corner + 1e-9) & inner
    is_corner = np.isfinite(s) & ~is_face
    return s, np.where(is_face, edge, -1), np.where(is_corner, vertex, -1)


def close_jaws(polygon: Polygon, grasp: JawGrasp, jaw: ParallelJaw) -> Closing:
    """Close the jaws of `grasp` on `polygon` (exact geometry; see the module notes)."""
    return _close_many(polygon, [grasp], jaw)[0]


def _close_many(
    polygon: Polygon, grasps: list[JawGrasp], jaw: ParallelJaw, *, full_travel: bool = False
) -> list[Closing]:
    """Close every grasp; `full_travel` lets each finger sweep the whole line (planning)."""
    a, b, normal = _edges(polygon)
    r = jaw.finger_radius_mm
    theta = np.array([g.theta_rad for g in grasps])
    centre = np.array([[g.x_mm, g.y_mm] for g in grasps])
    opening = np.array([g.opening_mm for g in grasps])
    u = np.c_[np.cos(theta), np.sin(theta)]
    travel = opening if full_travel else np.maximum((opening - jaw.width_min_mm) / 2, 0.0)
    n_lines = len(grasps)
    contacts = np.full((n_lines, 2, 2), np.nan)
    centres = np.zeros((n_lines, 2, 2))
    touched = np.zeros((n_lines, 2), bool)
    corner = np.zeros((n_lines, 2), bool)
    overlap = np.zeros(n_lines, bool)
    edges, vertices = [], []
    for f, sign in enumerate((1.0, -1.0)):  # finger + moves along −u, finger − along +u
        start, direction = centre + sign * u * opening[:, None] / 2, -sign * u
        s, edge, vertex = _first_touch(a, b, start, direction, r, travel)
        hit = np.isfinite(s)
        overlap |= hit & (s <= 0.0)
        centres[:, f] = start + np.where(hit, s, travel)[:, None] * direction
        touched[:, f] = hit
        corner[:, f] = vertex >= 0
        k = np.maximum(edge, 0)
        ab = b[k] - a[k]
        t = np.einsum("lk,lk->l", centres[:, f] - a[k], ab) / np.einsum("lk,lk->l", ab, ab)
        foot = a[k] + t[:, None] * ab
        contacts[:, f] = np.where((edge >= 0)[:, None], foot, contacts[:, f])
        contacts[:, f] = np.where((vertex >= 0)[:, None], a[np.maximum(vertex, 0)], contacts[:, f])
        edges.append(edge)
        vertices.append(vertex)
    angle = np.full((n_lines, 2), np.nan)
    both = touched.all(axis=1) & ~overlap
    for f in range(2):
        d = contacts[:, 1 - f] - contacts[:, f]
        d = d / np.maximum(np.hypot(d[:, 0], d[:, 1]), _EPS_MM)[:, None]
        # a face's normal is the edge's; a corner's is the round finger's, vertex -> centre
        towards = centres[:, f] - a[np.maximum(vertices[f], 0)]
        own = towards / np.maximum(np.hypot(towards[:, 0], towards[:, 1]), _EPS_MM)[:, None]
        n = np.where((edges[f] >= 0)[:, None], normal[np.maximum(edges[f], 0)], own)
        angle[:, f] = np.arccos(np.clip(-np.einsum("lk,lk->l", d, n), -1.0, 1.0))
    angle[~both] = np.nan
    cone = jaw.cone_half_angle_rad
    return [
        Closing(bool(~overlap[n]), touched[n], contacts[n], centres[n], corner[n], angle[n], cone)
        for n in range(n_lines)
    ]


def plan_antipodal(
    polygon: Polygon,
    jaw: ParallelJaw,
    *,
    theta_step_deg: float = 5.0,
    offset_step_mm: float = 2.0,
) -> AntipodalPlan:
    """Best antipodal grasp of `polygon` (table frame) for `jaw` (see the module notes)."""
    if theta_step_deg <= 0 or offset_step_mm <= 0:
        raise PlanError(
            f"antipodal search steps must be > 0, got θ step {theta_step_deg}° and offset step "
            f"{offset_step_mm} mm"
        )
    centroid = np.array(polygon.geometry.centroid.coords[0])
    v = polygon.vertices_mm - centroid
    reach = float(np.max(np.hypot(v[:, 0], v[:, 1])))
    far = 2 * reach + 2 * jaw.finger_radius_mm + 2.0  # start every finger outside the polygon
    lines = []
    for theta in np.radians(np.arange(0.0, 180.0, theta_step_deg)):
        u = np.array([np.cos(theta), np.sin(theta)])
        perp = np.array([-u[1], u[0]])
        side = v @ perp
        steps = np.arange(np.ceil(side.min() / offset_step_mm), side.max() / offset_step_mm)
        for offset in offset_step_mm * steps:
            c = centroid + offset * perp
            lines.append(JawGrasp(float(c[0]), float(c[1]), float(theta), far))
    if not lines:
        return AntipodalPlan(None, None, -np.inf, 0, 0, "no closing line crosses the polygon")
    closed = _close_many(polygon, lines, jaw, full_travel=True)
    best, best_score, feasible = None, -np.inf, 0
    for line, closing in zip(lines, closed, strict=True):
        if not closing.in_friction_cone:
            continue
        plus, minus = closing.centres_mm
        closed_mm = float(np.hypot(*(plus - minus)))
        opening = closed_mm + 2 * jaw.approach_margin_mm
        if closed_mm < jaw.width_min_mm or opening > jaw.width_max_mm:
            continue
        mid = (plus + minus) / 2
        grasp = JawGrasp(float(mid[0]), float(mid[1]), line.theta_rad, opening)
        feasible += 1
        d = centroid - mid
        offset = abs(float(np.cos(line.theta_rad) * d[1] - np.sin(line.theta_rad) * d[0]))
        score = (
            np.degrees(closing.margin_rad)
            - _CENTROID_WEIGHT_DEG_PER_MM * offset
            - _CORNER_PENALTY_DEG * int(closing.corner.sum())
        )
        if score > best_score:
            best, best_score = grasp, score
    if best is None:
        return AntipodalPlan(
            None,
            None,
            -np.inf,
            len(lines),
            0,
            f"no antipodal grasp: none of {len(lines)} closing lines has two contacts within "
            f"the friction cone (μ = {jaw.friction:g}) and a closed width in "
            f"{jaw.width_min_mm:g}..{jaw.width_max_mm - 2 * jaw.approach_margin_mm:g} mm",
        )
    closing = close_jaws(polygon, best, jaw)
    return AntipodalPlan(
        best,
        closing,
        float(best_score),
        len(lines),
        feasible,
        f"antipodal grasp at θ = {np.degrees(best.theta_rad):.1f}°, opening "
        f"{best.opening_mm:.1f} mm, friction margin {np.degrees(closing.margin_rad):.1f}° "
        f"({feasible} of {len(lines)} closing lines feasible)",
    )
