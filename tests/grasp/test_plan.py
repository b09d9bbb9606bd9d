"""Grasp plans by caging: outcomes per shape, exact collision-freedom, OMPL cages, clearance.

Objects stand in the table frame at x ≈ 300 mm (as perceived captures do); the hand is the
section-V hand (h = 30 mm, w 10–80 mm, r_f = 5 mm) unless a test says otherwise. Expected
outcomes: disk, triangle, concave star, a 40 mm square and an L-shape planned and held; small and
large disks and a long rectangle not safely cageable. For the square and the L, the box-centre
rule's largest region closes through a passage narrower than a box (OMPL escapes from it): the
planner passes it over for a region that the certified rule walls in (FALSE_CAGES).
"""

from __future__ import annotations

import functools
import json
import subprocess
import sys

import numpy as np
import pytest
from rerun.chunk import RrdReader

from cagepipe.caging.clearance import optimal_configuration
from cagepipe.caging.cspace import Grid
from cagepipe.errors import PlanError
from cagepipe.geometry.formation import Hand
from cagepipe.geometry.polygon import Polygon, distance
from cagepipe.grasp.maps import map_hand, read_cspace, write_cspace
from cagepipe.grasp.plan import PLANNED, REJECTED, plan_grasp, read_plan, write_plan
from tests.escape import find_escape

GRID = Grid()
HAND = Hand()
AT = (300.0, 20.0)
OMPL_BUDGET_S = 0.3


def placed(vertices) -> Polygon:
    return Polygon(np.asarray(vertices, dtype=np.float64) + AT)


def disk(radius_mm: float, n: int = 128) -> Polygon:
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return placed(np.c_[radius_mm * np.cos(a), radius_mm * np.sin(a)])


def rectangle(a: float, b: float) -> Polygon:
    return placed([[-a / 2, -b / 2], [a / 2, -b / 2], [a / 2, b / 2], [-a / 2, b / 2]])


def star(outer: float, inner: float, points: int = 5) -> Polygon:
    a = np.arange(2 * points) * np.pi / points
    r = np.where(np.arange(2 * points) % 2 == 0, outer, inner)
    return placed(np.c_[r * np.cos(a), r * np.sin(a)])


TRIANGLE = placed([[-26, -15], [26, -15], [0, 30]])
L_SHAPE = placed([[-30, -30], [30, -30], [30, -10], [-10, -10], [-10, 30], [-30, 30]])

# the box-centre rule closes passages narrower than about a box: the largest region of these
# is no cage for the exact polygon (OMPL escapes); the planner must pass it over
FALSE_CAGES = {"square": rectangle(40, 40), "l_shape": L_SHAPE}
PLANNED_SHAPES = {
    "disk": disk(22.5),
    "triangle": TRIANGLE,
    "concave_star": star(40, 15),
    **FALSE_CAGES,
}
REJECTED_SHAPES = {
    "small_disk": disk(8.0),  # 2(r + r_f) = 26 < h: slips between the fingers at any w
    "large_disk": disk(45.0),  # 2(r + r_f) = 100 > the widest diagonal √(80² + 30²)
    "long_rectangle": rectangle(60, 24),  # 34 mm dilated width > h: slides out along y
}


@functools.cache
def planned(name: str):
    return plan_grasp(PLANNED_SHAPES[name], HAND, grid=GRID)


def random_motions(rng, clearance_mm: float, reach_mm: float, n: int) -> np.ndarray:
    """(n, 3) rigid motions (dx, dy, dφ) of C-space length <= clearance; half on the sphere."""
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    r = clearance_mm * np.where(np.arange(n) % 2, rng.uniform(size=n) ** (1 / 3), 0.999)
    m = u * r[:, None]
    m[:, 2] /= reach_mm
    return m


def moved(polygon: Polygon, centre, motion) -> Polygon:
    """The object rotated by dφ about the formation centre, then shifted by (dx, dy)."""
    x, y = centre
    c, s = np.cos(motion[2]), np.sin(motion[2])
    v = (polygon.vertices_mm - [x, y]) @ np.array([[c, -s], [s, c]]).T + [x, y]
    return Polygon(v + motion[:2])


@pytest.mark.parametrize("name", sorted(PLANNED_SHAPES))
def test_cageable_shapes_are_planned_and_held(name):
    plan = planned(name)
    assert plan.verdict == PLANNED, plan.reason
    content = plan.to_json()
    assert content["grasp_width_mm"] < content["pregrasp"]["width_mm"]
    assert content["clearance_mm"] > 0
    assert content["squeeze"]["region_boxes"][-1] == 0
    assert content["components"]["largest_boxes"][plan.chosen] > 25


@pytest.mark.parametrize("name", sorted(REJECTED_SHAPES))
def test_uncageable_shapes_are_rejected_with_the_numbers(name):
    plan = plan_grasp(REJECTED_SHAPES[name], HAND, grid=GRID)
    assert plan.verdict == REJECTED
    assert plan.reason.startswith("not safely cageable")
    assert f"{plan.maps.largest().max()} boxes" in plan.reason and "n_b = 25" in plan.reason
    content = plan.to_json()
    assert content["pregrasp"] is None and content["grasp_width_mm"] is None


def test_disk_plan_matches_the_analytic_cage():
    """Caged iff max(w, h) < 2(r + r_f) < √(w² + h²): held where the diagonal reaches 2(r + r_f)."""
    plan = planned("disk")
    diameter = 2 * (22.5 + 5.0)
    w0, grasp = plan.pregrasp_width_mm, plan.squeeze.end_width_mm
    held_at = np.sqrt(diameter**2 - 30.0**2)
    assert held_at < w0 < diameter
    assert abs(grasp - held_at) <= 2.5  # one width step plus a box


def test_square_hand_closes_on_a_disk_where_its_diagonal_fits():
    plan = plan_grasp(disk(22.5), Hand(square=True), grid=GRID)
    assert plan.verdict == PLANNED, plan.reason
    diameter = 2 * (22.5 + 5.0)
    # the box-centre rule closes gaps narrower than about a box: the largest region can lie
    # up to a box beyond the analytic limit w < 2(r + r_f)
    assert diameter / np.sqrt(2) < plan.pregrasp_width_mm < diameter + GRID.cell_mm
    assert abs(plan.squeeze.end_width_mm - diameter / np.sqrt(2)) <= 2.5


def test_object_still_caged_by_the_closed_hand_is_never_held():
    plan = plan_grasp(disk(15.0), Hand(width_min_mm=30.0), grid=GRID)  # caged for 26.5 < w < 40
    assert plan.verdict == REJECTED
    assert "never held" in plan.reason and "30 mm" in plan.reason
    assert plan.to_json()["grasp_width_mm"] is None


@pytest.mark.parametrize("name", sorted(PLANNED_SHAPES))
def test_pregrasp_is_collision_free_for_the_exact_polygon(name):
    plan = planned(name)
    fingers = plan.fingers_mm()
    gaps = distance(plan.maps.polygon, fingers) - HAND.finger_radius_mm
    assert np.all(gaps > 0)
    # the reported clearance is a lower bound on what the fingers actually have
    assert plan.configuration.clearance_mm <= gaps.min() + 1e-9


@pytest.mark.parametrize("name", sorted(PLANNED_SHAPES))
def test_pregrasp_is_caged_per_ompl(name):
    plan = planned(name)
    formation = plan.maps.formation(plan.chosen)
    search = find_escape(plan.maps.polygon, formation, plan.pregrasp_mm_rad(), budget_s=1.0)
    assert search.valid_start and not search.escaped


@pytest.mark.parametrize("name", sorted(PLANNED_SHAPES))
def test_motions_within_the_clearance_stay_collision_free_and_caged(name):
    plan = planned(name)
    formation = plan.maps.formation(plan.chosen)
    q = np.array(plan.pregrasp_mm_rad())
    fingers = formation.fingers_at(q)
    rng = np.random.default_rng(7)
    motions = random_motions(rng, plan.configuration.clearance_mm, formation.reach_mm, 300)
    for motion in motions:
        gap = distance(moved(plan.maps.polygon, q[:2], motion), fingers)
        assert np.all(gap > formation.finger_radius_mm), motion
    for motion in motions[:3]:
        search = find_escape(
            moved(plan.maps.polygon, q[:2], motion), formation, q, budget_s=OMPL_BUDGET_S
        )
        assert search.valid_start and not search.escaped, motion


@pytest.mark.parametrize("name", sorted(FALSE_CAGES))
def test_grid_cage_through_a_sub_box_passage_is_passed_over(name):
    """The largest grid region is an escape per OMPL; the plan takes a narrower, sound one."""
    plan = planned(name)
    maps = plan.maps
    widest = int(np.argmax(maps.largest()))
    assert plan.chosen != widest and "failed the certified check" in plan.reason
    component = maps.width_map(widest).component(1)
    grid_choice = optimal_configuration(component, GRID, maps.formation(widest), maps.local_polygon)
    assert not maps.certainly_enclosed(widest, grid_choice.box)
    x, y, theta = grid_choice.x_mm, grid_choice.y_mm, grid_choice.theta_rad
    start = (x + maps.centre_mm[0], y + maps.centre_mm[1], theta)
    search = find_escape(maps.polygon, maps.formation(widest), start, budget_s=8.0)
    assert search.valid_start and search.escaped


def test_plan_does_not_depend_on_where_the_object_stands():
    here = planned("triangle")
    there = plan_grasp(TRIANGLE.transformed(-150.0, 80.0, 0.0), HAND, grid=GRID)
    assert there.verdict == here.verdict
    assert there.pregrasp_width_mm == here.pregrasp_width_mm
    assert np.allclose(np.subtract(here.pregrasp_mm_rad(), there.pregrasp_mm_rad()), [150, -80, 0])


def test_plan_from_cspace_file_equals_plan_in_memory(tmp_path):
    polygon = PLANNED_SHAPES["concave_star"]
    write_cspace(tmp_path / "star.npz", map_hand(polygon, HAND, grid=GRID))
    maps = read_cspace(tmp_path / "star.npz")
    from_file = plan_grasp(polygon, HAND, grid=GRID, maps=maps).to_json()
    in_memory = planned("concave_star").to_json()
    from_file.pop("elapsed_ms"), in_memory.pop("elapsed_ms")
    assert from_file == in_memory


def test_cspace_file_made_for_another_hand_is_refused(tmp_path):
    polygon = PLANNED_SHAPES["disk"]
    write_cspace(tmp_path / "disk.npz", map_hand(polygon, Hand(finger_radius_mm=4.0), grid=GRID))
    with pytest.raises(PlanError, match=r"disk\.npz: made for another hand"):
        plan_grasp(polygon, HAND, grid=GRID, maps=read_cspace(tmp_path / "disk.npz"))


def test_plan_file_round_trips_and_is_checked(tmp_path):
    path = tmp_path / "plan.json"
    written = write_plan(path, planned("triangle"))
    assert read_plan(path) == json.loads(path.read_text()) == written
    bad = dict(written, verdict="maybe")
    path.write_text(json.dumps(bad))
    with pytest.raises(PlanError, match=r"plan\.json: not a valid plan at verdict"):
        read_plan(path)
    path.write_text(json.dumps(dict(written, version=99)))
    with pytest.raises(PlanError, match="plan version 99 is not supported"):
        read_plan(path)


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "cagepipe", *args], capture_output=True, text=True, check=False
    )


def test_cli_cspace_then_plan_writes_a_schema_valid_plan_and_its_rerun_log(tmp_path):
    polygon = tmp_path / "tri.json"
    polygon.write_text(json.dumps(TRIANGLE.to_json()))
    maps, plan_path, rrd = tmp_path / "tri.npz", tmp_path / "plan.json", tmp_path / "tri.rrd"
    done = _cli("cspace", "--polygon", str(polygon), "--out", str(maps))
    assert done.returncode == 0, done.stderr
    done = _cli(
        "plan", "--polygon", str(polygon), "--cspace", str(maps), "--out", str(plan_path),
        "--rerun", str(rrd),
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    content = read_plan(plan_path)
    assert content["verdict"] == PLANNED
    assert content["pregrasp"]["x_mm"] == pytest.approx(planned("triangle").pregrasp_mm_rad()[0])
    with np.load(maps) as data:  # a user opens the maps with numpy alone
        meta = json.loads(str(data["meta"]))
        shape = (meta["grid"]["ntheta"], meta["grid"]["nx"], meta["grid"]["ny"])
        obstacle = np.unpackbits(data["obstacles_0"], count=int(np.prod(shape)))
        assert obstacle.reshape(shape).any()
    entities = {ch.entity_path for ch in RrdReader(rrd).stream()}
    assert {
        "/world/plate/object",
        "/world/plate/pregrasp",
        "/cspace/slice",
        "/cspace/region",
        "/squeeze/region_boxes",
        "/world/plate/squeeze",
    } <= entities


def test_cli_bad_polygon_is_one_line_and_no_plan(tmp_path):
    polygon = tmp_path / "flat.json"
    polygon.write_text(json.dumps({"vertices": [[0, 0], [1, 1], [2, 2]]}))
    out = tmp_path / "plan.json"
    done = _cli("plan", "--polygon", str(polygon), "--out", str(out))
    assert done.returncode == 2
    assert done.stderr.strip().count("\n") == 0
    assert "flat.json" in done.stderr and "zero area" in done.stderr
    assert not out.exists()


def test_cli_capture_without_target_is_refused(tmp_path):
    polygon = tmp_path / "empty.json"
    polygon.write_text(json.dumps({"version": 1, "capture": "empty", "verdict": "no_target",
                                   "reason": "no points above the plate"}))  # fmt: skip
    done = _cli("cspace", "--polygon", str(polygon), "--out", str(tmp_path / "m.npz"))
    assert done.returncode == 2 and "no points above the plate" in done.stderr
