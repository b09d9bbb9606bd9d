"""A MuJoCo scene of one pick: the plate, the object as a free body, and a one-actuator hand.

Frames and units. The world is the arm base frame; MJCF is in metres and kilograms, every
argument here in millimetres, radians, newtons. The hand frame is the formation frame with z up
(formation x = tool x, formation y = −tool y, z = −tool z) and its origin at the finger tips.

Object. MuJoCo replaces every mesh by its convex hull (silently), so the extruded polygon is
split into convex pieces first (`convex_pieces`: a constrained Delaunay triangulation merged
into convex parts, Hertel–Mehlhorn), one mesh geom per piece. The mass follows from the area,
the height and the density.

Hand. Finger k sits at a_k + b_k·w in the hand frame, w the hand width (`HandModel`). Each
finger is a capsule on its own slide joint along b_k; equality constraints couple the joints so
that **one** position actuator, on the width, closes them all, with a force limit on the width
coordinate: for a symmetric pair it is the squeeze force per side. The hand body itself moves on
four joints (x, y, z, yaw) that the simulation prescribes (the arm stays kinematic).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import shapely

from cagepipe.errors import PhysicsError
from cagepipe.geometry.formation import Hand
from cagepipe.geometry.parallel_jaw import ParallelJaw
from cagepipe.geometry.polygon import Polygon

_MM = 1e-3
_MIN_PIECE_MM2 = 1e-3
_CONVEX_TOL = 1e-9
_HAND_MASS_KG = 20.0
_FINGER_MASS_KG = 0.05
_FINGER_ARMATURE_KG = 0.2
_SATURATION_MM = 1.0
_PLATE_HALF_M = 1.0


@dataclass(frozen=True)
class ContactSettings:
    """MuJoCo contact and solver settings that let fingers hold an object.

    Attributes
    ----------
    timestep_s : float
        Integration step (1–2 ms; contact stiffness needs at least two steps per time constant).
    cone : str
        "elliptic" or "pyramidal" friction cone (elliptic: no creep from the pyramid's facets).
    impratio : float
        Ratio of frictional to normal constraint impedance (≈ 10 keeps static friction from
        slipping under a sustained load; MuJoCo's default 1 lets a held object creep).
    solref_time_s, solref_damping : float
        Contact stiffness time constant (≥ 2 × timestep_s) and damping ratio.
    condim : int
        Contact dimensionality: 3 (sliding friction), 4 (+ torsional), 6 (+ rolling).
    friction : float
        Sliding friction coefficient μ of every contact (finger–object, object–plate).
    torsional_friction_m : float
        Torsional friction (m): resists the object spinning about a contact normal.
    noslip_iterations : int
        Iterations of MuJoCo's noslip solver (0: off). It removes the creep that soft friction
        still allows below the cone's limit (a held object drifting ~1 mm/s in the hand), and
        leaves slip beyond the limit: Coulomb friction holds or slides, it does not creep.
    """

    timestep_s: float = 0.002
    cone: str = "elliptic"
    impratio: float = 10.0
    solref_time_s: float = 0.004
    solref_damping: float = 1.0
    condim: int = 4
    friction: float = 0.5
    torsional_friction_m: float = 0.001
    noslip_iterations: int = 10

    def __post_init__(self) -> None:
        if not 0 < self.timestep_s <= 0.01:
            raise PhysicsError(f"timestep must be in (0, 0.01] s, got {self.timestep_s}")
        if self.cone not in ("elliptic", "pyramidal"):
            raise PhysicsError(f"cone must be 'elliptic' or 'pyramidal', got {self.cone!r}")
        if not self.impratio >= 1:
            raise PhysicsError(f"impratio must be >= 1, got {self.impratio}")
        if not self.solref_time_s >= 2 * self.timestep_s:
            raise PhysicsError(
                f"solref time constant {self.solref_time_s} s must be at least twice the "
                f"timestep ({2 * self.timestep_s} s)"
            )
        if not self.solref_damping > 0:
            raise PhysicsError(f"solref damping must be > 0, got {self.solref_damping}")
        if self.condim not in (3, 4, 6):
            raise PhysicsError(f"condim must be 3, 4 or 6, got {self.condim}")
        if not (self.friction > 0 and self.torsional_friction_m >= 0):
            raise PhysicsError(
                f"friction must be > 0 and torsional friction >= 0, got {self.friction} and "
                f"{self.torsional_friction_m} m"
            )
        if not 0 <= self.noslip_iterations <= 1000:
            raise PhysicsError(
                f"noslip iterations must be in [0, 1000], got {self.noslip_iterations}"
            )

    @classmethod
    def mujoco_defaults(cls, friction: float = 0.5) -> ContactSettings:
        """MuJoCo's own defaults (pyramidal cone, impratio 1, solref 0.02 1, condim 3, no
        noslip)."""
        return cls(0.002, "pyramidal", 1.0, 0.02, 1.0, 3, friction, 0.0, 0)


@dataclass(frozen=True)
class ObjectModel:
    """The object as an extruded polygon.

    Attributes
    ----------
    polygon : Polygon
        Outline in the table frame (mm).
    height_mm : float
        Extrusion height above the plate.
    density_kg_m3 : float
    """

    polygon: Polygon
    height_mm: float = 30.0
    density_kg_m3: float = 700.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.height_mm) and self.height_mm > 0):
            raise PhysicsError(f"object height must be > 0 mm, got {self.height_mm}")
        if not (np.isfinite(self.density_kg_m3) and self.density_kg_m3 > 0):
            raise PhysicsError(f"object density must be > 0 kg/m³, got {self.density_kg_m3}")

    @property
    def mass_kg(self) -> float:
        """Area × height × density."""
        return self.polygon.area_mm2 * self.height_mm * _MM**3 * self.density_kg_m3

    @property
    def centroid_mm(self) -> np.ndarray:
        """(2,) area centroid of the outline in the table frame: the body origin."""
        return np.array(self.polygon.geometry.centroid.coords[0])


@dataclass(frozen=True, eq=False)
class HandModel:
    """A hand whose fingers move linearly with one width coordinate.

    Attributes
    ----------
    base_mm, rate : (K, 2) float64 ndarray
        Finger k's centre in the hand frame is base_mm[k] + rate[k]·w (w in mm).
    finger_radius_mm : float
    width_min_mm, width_max_mm : float
        Closed and open width.
    finger_length_mm : float
        Pole length from the tips up.
    force_limit_n : float
        Largest actuator force on the width coordinate (per side for a symmetric pair).
    name : str
    """

    base_mm: np.ndarray
    rate: np.ndarray
    finger_radius_mm: float
    width_min_mm: float
    width_max_mm: float
    finger_length_mm: float = 40.0
    force_limit_n: float = 20.0
    name: str = "hand"

    def __post_init__(self) -> None:
        base, rate = np.asarray(self.base_mm, float), np.asarray(self.rate, float)
        if base.shape != rate.shape or base.ndim != 2 or base.shape[1] != 2:
            raise PhysicsError(
                f"finger base and rate must both be (K, 2), got {base.shape} and {rate.shape}"
            )
        if np.any(np.hypot(*rate.T) <= 0):
            raise PhysicsError("every finger must move with the width (a zero rate row)")
        if not (np.isfinite(self.finger_radius_mm) and self.finger_radius_mm > 0):
            raise PhysicsError(
                f"physics needs poles of radius > 0 mm, got {self.finger_radius_mm} (point "
                f"fingers are a planning idealisation)"
            )
        if not self.finger_length_mm > 2 * self.finger_radius_mm:
            raise PhysicsError(
                f"finger length {self.finger_length_mm} mm must exceed the finger diameter "
                f"{2 * self.finger_radius_mm} mm"
            )
        if not (np.isfinite(self.force_limit_n) and self.force_limit_n > 0):
            raise PhysicsError(f"force limit must be > 0 N, got {self.force_limit_n}")
        object.__setattr__(self, "base_mm", base)
        object.__setattr__(self, "rate", rate)

    @classmethod
    def from_hand(
        cls, hand: Hand, *, finger_length_mm: float = 40.0, force_limit_n: float = 20.0
    ) -> HandModel:
        """The planner's one-actuator hand (fingers at (±w/2, ±h/2)), or the square hand."""
        signs = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], dtype=float)
        if hand.square:
            base, rate, name = np.zeros((4, 2)), signs / 2, "square hand"
        else:
            base = np.c_[np.zeros(4), signs[:, 1] * hand.fixed_distance_mm / 2]
            rate = np.c_[signs[:, 0] / 2, np.zeros(4)]
            name = f"one-actuator hand (h = {hand.fixed_distance_mm:g} mm)"
        return cls(base, rate, hand.finger_radius_mm, hand.width_min_mm, hand.width_max_mm,
                   finger_length_mm, force_limit_n, name)  # fmt: skip

    @classmethod
    def from_jaw(
        cls, jaw: ParallelJaw, *, finger_length_mm: float = 40.0, force_limit_n: float = 20.0
    ) -> HandModel:
        """The antipodal baseline's parallel jaw (fingers at (±w/2, 0))."""
        rate = np.array([[0.5, 0.0], [-0.5, 0.0]])
        return cls(np.zeros((2, 2)), rate, jaw.finger_radius_mm, jaw.width_min_mm,
                   jaw.width_max_mm, finger_length_mm, force_limit_n, "parallel jaw")  # fmt: skip

    def fingers_mm(self, width_mm: float) -> np.ndarray:
        """(K, 2) finger centres in the hand frame at width w."""
        return self.base_mm + self.rate * float(width_mm)


def convex_pieces(polygon: Polygon) -> list[np.ndarray]:
    """Split a polygon into convex pieces that tile it (Hertel–Mehlhorn).

    A constrained Delaunay triangulation (shapely) is merged greedily across its diagonals
    while the union stays convex. Slivers under 1e-3 mm² are dropped.

    Returns
    -------
    list of (M, 2) float64 ndarray
        Each piece's vertices (counter-clockwise, not closed), table frame mm.
    """
    triangles = []
    for part in shapely.get_parts(polygon.geometry):
        tri = shapely.constrained_delaunay_triangles(part)
        triangles += [t for t in shapely.get_parts(tri) if t.area > _MIN_PIECE_MM2]
    parent = list(range(len(triangles)))
    shape = list(triangles)

    def root(k: int) -> int:
        while parent[k] != k:
            parent[k] = parent[parent[k]]
            k = parent[k]
        return k

    owners: dict[tuple, list[int]] = {}
    for k, t in enumerate(triangles):
        c = np.round(np.asarray(t.exterior.coords)[:3], 9)
        for i in range(3):
            a, b = tuple(c[i]), tuple(c[(i + 1) % 3])
            owners.setdefault((min(a, b), max(a, b)), []).append(k)
    for pair in owners.values():
        if len(pair) != 2:
            continue
        r1, r2 = root(pair[0]), root(pair[1])
        if r1 == r2:
            continue
        merged = shapely.union(shape[r1], shape[r2])
        if merged.geom_type != "Polygon":
            continue
        if merged.convex_hull.area - merged.area <= _CONVEX_TOL * (1.0 + merged.area):
            parent[r2] = r1
            shape[r1] = merged
    pieces = []
    for k in sorted({root(k) for k in range(len(triangles))}):
        piece = shapely.orient_polygons(shape[k].convex_hull)
        pieces.append(np.asarray(piece.exterior.coords)[:-1])
    return pieces


_ARENA = "256M"
"""MuJoCo's arena (reserved, not touched): the noslip solver's dense matrix is nefc² doubles, and
a many-piece outline resting on the plate makes over 300 contacts (14 MB at 1319 rows)."""


def _vec(values) -> str:
    return " ".join(f"{float(v):.9g}" for v in np.ravel(values))


def scene_xml(
    obj: ObjectModel,
    hand: HandModel,
    contact: ContactSettings,
    *,
    T_base_table: np.ndarray | None = None,
) -> str:
    """The MJCF of the pick (see the module docstring).

    The object's body origin is its outline's centroid on the plate; the plate is the table
    frame's z = 0 (`T_base_table`, level, identity by default). Hand joints start at zero
    (hand frame = world frame), fingers at the open width.
    """
    T = np.eye(4) if T_base_table is None else np.asarray(T_base_table, dtype=np.float64)
    plate_z = T[2, 3] * _MM
    centre = obj.centroid_mm
    origin = T @ np.array([centre[0], centre[1], 0.0, 1.0])
    yaw = float(np.arctan2(T[1, 0], T[0, 0]))
    solref = f'solref="{contact.solref_time_s:.9g} {contact.solref_damping:.9g}"'
    friction = f'friction="{contact.friction:.9g} {contact.torsional_friction_m:.9g} 0.0001"'
    meshes, geoms = [], []
    density = obj.density_kg_m3
    for k, piece in enumerate(convex_pieces(obj.polygon)):
        local = (piece - centre) * _MM
        h = obj.height_mm * _MM
        prism = np.r_[np.c_[local, np.zeros(len(local))], np.c_[local, np.full(len(local), h)]]
        meshes.append(f'<mesh name="piece{k}" vertex="{_vec(prism)}"/>')
        geoms.append(
            f'<geom name="object{k}" type="mesh" mesh="piece{k}" density="{density:.9g}" '
            f'contype="3" conaffinity="3" condim="{contact.condim}" {friction} {solref}/>'
        )
    r = hand.finger_radius_mm * _MM
    top = hand.finger_length_mm * _MM
    fingers, equalities = [], []
    scale0 = float(np.hypot(*hand.rate[0]))
    for k, (base, rate) in enumerate(zip(hand.base_mm, hand.rate, strict=True)):
        speed = float(np.hypot(*rate))
        axis = rate / speed
        pos = (base + rate * hand.width_max_mm) * _MM
        travel = speed * (hand.width_max_mm - hand.width_min_mm) * _MM
        fingers.append(
            f'<body name="finger{k}" pos="{_vec([*pos, 0.0])}" gravcomp="1">'
            f'<joint name="finger{k}" type="slide" axis="{_vec([*axis, 0.0])}" limited="true" '
            f'range="{-travel - 1e-4:.9g} 0" armature="{_FINGER_ARMATURE_KG}" damping="0"/>'
            f'<geom name="finger{k}" type="capsule" fromto="0 0 {r:.9g} 0 0 {top - r:.9g}" '
            f'size="{r:.9g}" mass="{_FINGER_MASS_KG}" contype="2" conaffinity="0" '
            f'condim="{contact.condim}" {friction} {solref}/></body>'
        )
        if k:
            equalities.append(
                f'<joint joint1="finger{k}" joint2="finger0" polycoef="0 {speed / scale0:.12g} '
                f'0 0 0" {solref}/>'
            )
    kp = hand.force_limit_n / (_SATURATION_MM * _MM)
    stroke = (hand.width_max_mm - hand.width_min_mm) * _MM
    return f"""<mujoco model="cagepipe pick">
  <compiler angle="radian" autolimits="true"/>
  <size memory="{_ARENA}"/>
  <option timestep="{contact.timestep_s:.9g}" cone="{contact.cone}"
          impratio="{contact.impratio:.9g}" noslip_iterations="{contact.noslip_iterations}"
          integrator="implicitfast" gravity="0 0 -9.81"/>
  <asset>{"".join(meshes)}</asset>
  <worldbody>
    <geom name="plate" type="box" size="{_PLATE_HALF_M} {_PLATE_HALF_M} 0.01"
          pos="0 0 {plate_z - 0.01:.9g}" contype="1" conaffinity="0" condim="{contact.condim}"
          {friction} {solref}/>
    <body name="object" pos="{_vec(origin[:3] * _MM)}" euler="0 0 {yaw:.12g}">
      <freejoint name="object"/>
      {"".join(geoms)}
    </body>
    <body name="hand" gravcomp="1">
      <joint name="hand_x" type="slide" axis="1 0 0"/>
      <joint name="hand_y" type="slide" axis="0 1 0"/>
      <joint name="hand_z" type="slide" axis="0 0 1"/>
      <joint name="hand_yaw" type="hinge" axis="0 0 1"/>
      <inertial pos="0 0 {top:.9g}" mass="{_HAND_MASS_KG}" diaginertia="0.1 0.1 0.1"/>
      {"".join(fingers)}
    </body>
  </worldbody>
  <equality>{"".join(equalities)}</equality>
  <actuator>
    <position name="width" joint="finger0" gear="{1.0 / scale0:.12g}" kp="{kp:.9g}"
              dampratio="1" forcerange="{-hand.force_limit_n:.9g} {hand.force_limit_n:.9g}"
              ctrlrange="{-stroke:.9g} 0"/>
  </actuator>
</mujoco>
"""


@dataclass(frozen=True, eq=False)
class Scene:
    """A compiled pick scene and the indices the simulation needs.

    Attributes
    ----------
    model : mujoco.MjModel
    obj : ObjectModel
    hand : HandModel
    contact : ContactSettings
    object_geoms, finger_geoms : (G,), (K,) int ndarray
        Geom ids of the object's pieces and of the fingers.
    object_body : int
    object_qpos : int
        qpos address of the object's free joint.
    finger_qpos : int
        qpos address of finger 0's slide joint (the width joint); the others follow it.
    hand_qpos, hand_dof : int
        qpos and qvel addresses of the hand's x, y, z, yaw joints (consecutive).
    """

    model: mujoco.MjModel
    obj: ObjectModel
    hand: HandModel
    contact: ContactSettings
    object_geoms: np.ndarray
    finger_geoms: np.ndarray
    object_body: int
    object_qpos: int
    finger_qpos: int
    hand_qpos: int
    hand_dof: int

    def piece_outlines_mm(self) -> list[np.ndarray]:
        """(M, 2) outline of every convex piece in the object body frame (mm)."""
        return [piece - self.obj.centroid_mm for piece in convex_pieces(self.obj.polygon)]

    def width_ctrl(self, width_mm) -> np.ndarray:
        """Actuator command (m of width below the open width) for a commanded width (mm)."""
        w = np.clip(np.asarray(width_mm, float), self.hand.width_min_mm, self.hand.width_max_mm)
        return (w - self.hand.width_max_mm) * _MM


def build_scene(
    obj: ObjectModel,
    hand: HandModel,
    contact: ContactSettings | None = None,
    *,
    T_base_table: np.ndarray | None = None,
) -> Scene:
    """Compile the pick scene (see `scene_xml`); PhysicsError when MuJoCo rejects it."""
    contact = contact or ContactSettings()
    xml = scene_xml(obj, hand, contact, T_base_table=T_base_table)
    try:
        model = mujoco.MjModel.from_xml_string(xml)
    except ValueError as exc:
        raise PhysicsError(f"MuJoCo cannot compile the pick scene: {exc}") from None
    names = [model.geom(g).name for g in range(model.ngeom)]
    obj_geoms = np.array([g for g, n in enumerate(names) if n.startswith("object")])
    fingers = np.array([names.index(f"finger{k}") for k in range(len(hand.base_mm))])
    body = model.body("object").id
    return Scene(model, obj, hand, contact, obj_geoms, fingers, body,
                 int(model.jnt_qposadr[model.joint("object").id]),
                 int(model.jnt_qposadr[model.joint("finger0").id]),
                 int(model.jnt_qposadr[model.joint("hand_x").id]),
                 int(model.jnt_dofadr[model.joint("hand_x").id]))  # fmt: skip
