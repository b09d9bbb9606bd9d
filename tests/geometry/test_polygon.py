"""Polygon validation, exact geometry and rasterisation."""

import json

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from cagepipe.errors import InputFileError, PolygonError
from cagepipe.geometry.polygon import Polygon, contains, distance, rasterise, read_polygon

SQUARE = [[-10, -10], [10, -10], [10, 10], [-10, 10]]


@pytest.mark.parametrize(
    ("vertices", "message"),
    [
        ([[0, 0], [1, 1]], "at least 3 vertices"),
        ([[0, 0], [1, 0], [float("nan"), 1]], "vertex 2 is not finite"),
        ([[0, 0], [1, 0], [2, 0]], "zero area"),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], r"\[x, y\] pairs"),
    ],
)
def test_bad_polygons_name_the_problem(vertices, message):
    with pytest.raises(PolygonError, match=message):
        Polygon(np.array(vertices, dtype=float))


def test_star_with_vertices_touching_at_the_centre_is_valid():
    a = np.arange(8) * np.pi / 4
    r = np.array([30, 0, 0, 20, 0, 25, 10, 0])
    polygon = Polygon(np.c_[r * np.cos(a), r * np.sin(a)])
    assert polygon.area_mm2 > 0
    assert polygon.geometry.area == pytest.approx(polygon.area_mm2)
    assert polygon.area_mm2 == pytest.approx(0.5 * 25 * 10 * np.sin(np.pi / 4))
    assert contains(polygon, np.array([[-5.9, -9.2]]))[0]  # inside the one real triangle


def test_closing_vertex_is_dropped_and_area_is_orientation_free():
    p = Polygon(np.array([*SQUARE, SQUARE[0]], float))
    q = Polygon(np.array(SQUARE[::-1], float))
    assert len(p.vertices_mm) == 4
    assert p.area_mm2 == q.area_mm2 == 400


def test_distance_and_contains_are_exact():
    p = Polygon(np.array(SQUARE, float))
    pts = np.array([[0, 0], [13, 0], [13, 14], [10, 0]], float)
    assert distance(p, pts).tolist() == pytest.approx([0, 3, 5, 0])
    assert contains(p, pts).tolist() == [True, False, False, True]


def test_raster_matches_exact_containment_away_from_the_edge():
    rng = np.random.default_rng(0)
    a = np.sort(rng.uniform(0, 2 * np.pi, 12))
    r = rng.uniform(10, 40, 12)
    p = Polygon(np.c_[r * np.cos(a), r * np.sin(a)])
    pixel = 0.5
    raster = rasterise(p, origin_mm=(-50, -50), pixel_mm=pixel, shape=(200, 200), dilate_mm=2.0)
    u, v = np.meshgrid(np.arange(200), np.arange(200), indexing="ij")
    centres = np.stack([-50 + (u + 0.5) * pixel, -50 + (v + 0.5) * pixel], axis=-1)
    d = distance(p, centres)
    clear = np.abs(d - 2.0) > pixel
    assert np.array_equal(raster[clear], (d <= 2.0)[clear])


def test_read_polygon_errors_name_the_file(tmp_path):
    with pytest.raises(InputFileError, match=r"missing\.json: cannot read"):
        read_polygon(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(InputFileError, match=r"bad\.json: not valid JSON"):
        read_polygon(bad)
    short = tmp_path / "short.json"
    short.write_text(json.dumps({"vertices": [[0, 0], [1, 0]]}))
    with pytest.raises(PolygonError, match=r"short\.json: polygon needs at least 3"):
        read_polygon(short)
    ok = tmp_path / "ok.json"
    ok.write_text(json.dumps({"vertices": SQUARE}))
    assert read_polygon(ok).area_mm2 == 400


def test_a_self_intersecting_outline_is_refused_with_where_it_crosses():
    bowtie = [[0, 0], [20, 20], [20, 0], [0, 30]]
    with pytest.raises(PolygonError, match=r"edge 0 crosses edge 2 at \(12, 12\) mm"):
        Polygon(np.array(bowtie, dtype=float))


@pytest.mark.parametrize(
    ("vertices", "message"),
    [
        ([[True, 0], [1, 0], [0, 1]], "numbers"),
        ([[10**400, 0], [1, 0], [0, 1]], "numbers"),
        ([["1", 0], [1, 0], [0, 1]], "numbers"),
        ("square", "numbers"),
    ],
)
def test_json_vertices_must_be_plain_numbers(tmp_path, vertices, message):
    path = tmp_path / "p.json"
    path.write_text(
        json.dumps({"vertices": vertices})
        if vertices != [[10**400, 0], [1, 0], [0, 1]]
        else '{"vertices": [[' + "9" * 400 + ", 0], [1, 0], [0, 1]]}"
    )
    with pytest.raises(PolygonError, match=message):
        read_polygon(path)


@settings(max_examples=60, deadline=None)
@given(
    radii=st.lists(st.floats(1.0, 40.0), min_size=3, max_size=40),
    turn=st.floats(0, 2 * np.pi),
)
def test_star_shaped_outlines_are_simple(radii, turn):
    a = turn + 2 * np.pi * np.arange(len(radii)) / len(radii)
    r = np.asarray(radii)
    p = Polygon(np.c_[r * np.cos(a), r * np.sin(a)])
    assert len(p.vertices_mm) == len(radii)
    assert shapely.LinearRing(p.vertices_mm).is_simple  # shapely's own simplicity test agrees
    fan = 0.5 * np.sum(r * np.roll(r, -1)) * np.sin(2 * np.pi / len(radii))
    assert p.area_mm2 == pytest.approx(fan, rel=1e-9)  # the fan of triangles about the centre
    assert contains(p, np.zeros((1, 2)))[0]  # star-shaped about the origin


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(7, 40),  # n = 6 swaps into a zero-area ring
    k=st.integers(0, 1000),
)
def test_swapping_two_far_vertices_of_a_convex_ring_makes_it_cross(n, k):
    a = 2 * np.pi * np.arange(n) / n
    v = np.c_[30 * np.cos(a), 30 * np.sin(a)]  # convex: a swap of non-neighbours must cross
    i = k % n
    j = (i + 2) % n
    v[[i, j]] = v[[j, i]]
    with pytest.raises(PolygonError, match="self-intersecting"):
        Polygon(v)
