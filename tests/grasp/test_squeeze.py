"""Closing the hand while tracking the caging region: held, broken, never held."""

from __future__ import annotations

import numpy as np

from cagepipe.caging.cspace import Grid
from cagepipe.geometry.formation import Hand
from cagepipe.geometry.polygon import Polygon
from cagepipe.grasp.maps import HandMaps, WidthMap
from cagepipe.grasp.squeeze import BROKEN, HELD, NOT_HELD, squeeze

GRID = Grid(8, 8, 4, 10.0)
SQUARE = Polygon([[-1, -1], [1, -1], [1, 1], [-1, 1]])


def width_map(obstacle_boxes=(), regions=()) -> WidthMap:
    """A labelled C-space: listed (t, i, j) obstacle boxes, regions as lists of boxes."""
    obstacle = np.zeros(GRID.shape, dtype=bool)
    for box in obstacle_boxes:
        obstacle[box] = True
    index, label = [], []
    for k, boxes in enumerate(regions, start=1):
        index += [np.ravel_multi_index(b, GRID.shape) for b in boxes]
        label += [k] * len(boxes)
    order = np.argsort(index)
    return WidthMap.from_dense(
        obstacle, np.array(index, np.int64)[order], np.array(label, np.int32)[order]
    )


def hand_maps(*maps: WidthMap) -> HandMaps:
    widths = np.array([60.0 - 2 * k for k in range(len(maps))])
    regions = tuple(np.bincount(m.region_label)[1:] for m in maps)
    return HandMaps(
        SQUARE, np.zeros(2), Hand(), GRID, 25, False, 3, widths, regions, dict(enumerate(maps))
    )


A = [(0, 3, 3), (0, 3, 4), (0, 4, 3), (0, 4, 4), (1, 3, 3), (1, 4, 4)]
B = [(0, 3, 3), (0, 4, 4)]
C = [(1, 4, 4)]


def start(maps: HandMaps) -> np.ndarray:
    return maps.width_map(0).component(1)


def test_region_that_shrinks_to_obstacle_is_held_where_it_vanishes():
    maps = hand_maps(
        width_map(regions=[A]),
        width_map(obstacle_boxes=[b for b in A if b not in B], regions=[B]),
        width_map(obstacle_boxes=A),
    )
    result = squeeze(maps, 0, start(maps))
    assert result.outcome == HELD and result.end_width_mm == 56.0
    assert result.region_boxes.tolist() == [6, 2, 0]
    assert result.widths_mm.tolist() == [60.0, 58.0, 56.0]


def test_region_that_reaches_the_escape_component_breaks():
    maps = hand_maps(
        width_map(regions=[A]),
        width_map(obstacle_boxes=A[1:], regions=[]),  # box A[0] now joins the escape
        width_map(obstacle_boxes=A),
    )
    result = squeeze(maps, 0, start(maps))
    assert result.outcome == BROKEN and result.end_width_mm == 58.0
    assert result.widths_mm.tolist() == [60.0]


def test_split_region_is_followed_in_every_part():
    others = [b for b in A if b not in B + C]
    maps = hand_maps(
        width_map(regions=[A]),
        width_map(obstacle_boxes=others, regions=[B, C]),
        width_map(obstacle_boxes=others + C, regions=[B]),
        width_map(obstacle_boxes=A),
    )
    result = squeeze(maps, 0, start(maps))
    assert result.outcome == HELD
    assert result.region_boxes.tolist() == [6, 3, 2, 0]


def test_region_alive_at_the_closed_width_is_not_held():
    maps = hand_maps(width_map(regions=[A]), width_map(regions=[A]))
    result = squeeze(maps, 0, start(maps))
    assert result.outcome == NOT_HELD and result.end_width_mm == 58.0
    assert result.region_boxes.tolist() == [6, 6]


def test_squeeze_starts_at_the_pregrasp_width_not_the_widest():
    maps = hand_maps(
        width_map(),
        width_map(regions=[A]),
        width_map(obstacle_boxes=A),
    )
    result = squeeze(maps, 1, maps.width_map(1).component(1))
    assert result.outcome == HELD and result.widths_mm.tolist() == [58.0, 56.0]
