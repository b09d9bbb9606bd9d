"""Physics scene: convex pieces that tile the polygon, true mass, settings validated."""

import mujoco
import numpy as np
import pytest
import shapely

from cagepipe.errors import PhysicsError
from cagepipe.geometry.formation import Hand
from cagepipe.geometry.parallel_jaw import ParallelJaw
from cagepipe.geometry.polygon import Polygon
from cagepipe.physics.scene import (
    ContactSettings,
    HandModel,
    ObjectModel,
    build_scene,
    convex_pieces,
)

L_SHAPE = Polygon(np.array([[-30, -30], [30, -30], [30, -10], [-10, -10], [-10, 30], [-30, 30]]))
U_SHAPE = Polygon(
    15.0 * np.array([[0, 0], [3, 0], [3, 3], [2, 3], [2, 1], [1, 1], [1, 3], [0, 3]], float)
)


def star(outer: float, inner: float, points: int = 7) -> Polygon:
    a = np.arange(2 * points) * np.pi / points + 0.1
    r = np.where(np.arange(2 * points) % 2 == 0, outer, inner)
    return Polygon(np.c_[r * np.cos(a), r * np.sin(a)])


@pytest.mark.parametrize("polygon", [L_SHAPE, U_SHAPE, star(40, 12)], ids=["L", "U", "star"])
def test_convex_pieces_are_convex_and_tile_the_polygon(polygon):
    pieces = [shapely.Polygon(p) for p in convex_pieces(polygon)]
    assert len(pieces) > 1  # a concave polygon needs several
    for piece in pieces:
        assert piece.convex_hull.area - piece.area < 1e-6
    union = shapely.union_all(pieces)
    assert union.symmetric_difference(polygon.geometry).area < 1e-6
    assert sum(p.area for p in pieces) == pytest.approx(polygon.area_mm2, rel=1e-9)


def test_a_convex_polygon_stays_one_piece():
    a = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    assert len(convex_pieces(Polygon(np.c_[20 * np.cos(a), 20 * np.sin(a)]))) == 1


def test_object_mass_is_area_times_height_times_density_not_the_hulls():
    obj = ObjectModel(U_SHAPE, height_mm=25.0, density_kg_m3=900.0)
    scene = build_scene(obj, HandModel.from_hand(Hand()))
    expected = U_SHAPE.area_mm2 * 25.0 * 1e-9 * 900.0
    hull = U_SHAPE.geometry.convex_hull.area * 25.0 * 1e-9 * 900.0
    assert scene.model.body_mass[scene.object_body] == pytest.approx(expected, rel=1e-6)
    assert hull > 1.2 * expected  # the hull would be visibly heavier


def test_one_actuator_closes_every_finger_with_a_force_limit():
    for hand in (HandModel.from_hand(Hand()), HandModel.from_hand(Hand(square=True)),
                 HandModel.from_jaw(ParallelJaw(), force_limit_n=7.0)):  # fmt: skip
        model = build_scene(ObjectModel(L_SHAPE), hand).model
        assert model.nu == 1
        assert model.neq == len(hand.base_mm) - 1  # the other fingers are coupled to the first
        assert model.actuator_forcerange[0].tolist() == [-hand.force_limit_n, hand.force_limit_n]


def test_a_finger_in_the_notch_of_a_concave_object_does_not_touch_it():
    """MuJoCo would take a concave mesh's hull: a finger in the notch would then collide."""
    scene = build_scene(ObjectModel(U_SHAPE), HandModel.from_jaw(ParallelJaw()))
    data = mujoco.MjData(scene.model)
    fingers = set(scene.finger_geoms.tolist())
    counts = []
    # finger 0 sits at +40 mm (half the open width) from the hand; the notch is x 15..30 mm,
    # y 15..45 mm, inside the hull; (7.5, 20) is inside the object
    for x_mm, y_mm in ((22.5, 35.0), (7.5, 20.0)):
        data.qpos[scene.hand_qpos : scene.hand_qpos + 4] = [(x_mm - 40) / 1e3, y_mm / 1e3, 0.005, 0]
        mujoco.mj_forward(scene.model, data)
        counts.append(sum(1 for c in data.contact[: data.ncon] if {c.geom1, c.geom2} & fingers))
    assert counts[0] == 0 and counts[1] > 0


def test_point_fingers_are_refused_by_the_physics_hand():
    with pytest.raises(PhysicsError, match=r"poles of radius > 0 mm, got 0\.0"):
        HandModel.from_hand(Hand(finger_radius_mm=0.0))


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"solref_time_s": 0.003}, "at least twice the timestep"),
        ({"cone": "round"}, "'elliptic' or 'pyramidal'"),
        ({"condim": 5}, "3, 4 or 6"),
        ({"impratio": 0.5}, "impratio must be >= 1"),
    ],
)
def test_contact_settings_name_the_bad_value(change, match):
    with pytest.raises(PhysicsError, match=match):
        ContactSettings(**change)
