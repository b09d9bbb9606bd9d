"""C-space maps of the hand over its widths: sparse labels, the .npz file, its reader."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cagepipe.caging.cspace import Grid
from cagepipe.caging.regions import cage_test
from cagepipe.errors import InputFileError
from cagepipe.geometry.formation import Hand
from cagepipe.geometry.polygon import Polygon
from cagepipe.grasp.maps import (
    WidthMap,
    hand_offline_map,
    map_hand,
    read_cspace,
    write_cspace,
)

GRID = Grid()


def star(outer: float, inner: float, points: int = 5, at=(0.0, 0.0)) -> Polygon:
    a = np.arange(2 * points) * np.pi / points
    r = np.where(np.arange(2 * points) % 2 == 0, outer, inner)
    return Polygon(np.c_[at[0] + r * np.cos(a), at[1] + r * np.sin(a)])


@pytest.mark.parametrize(("square", "width"), [(False, 66.0), (False, 58.0), (True, 58.0)])
def test_sparse_width_map_gives_the_caging_test_labels(square, width):
    result = cage_test(star(45, 12), hand_offline_map(Hand(square=square), width, GRID))
    labels = result.labels()
    sparse = WidthMap.from_result(result)
    assert np.array_equal(sparse.labels(), labels)
    boxes = np.random.default_rng(0).integers(0, labels.size, 20000)
    assert np.array_equal(sparse.labels_at(boxes), labels.ravel()[boxes])
    assert len(sparse.component(1)) == result.regions[0]


def test_maps_are_centred_on_the_object_and_round_trip_through_the_file(tmp_path):
    polygon = star(40, 15, at=(300.0, -20.0))
    maps = map_hand(polygon, Hand(), grid=GRID, width_step_mm=10.0)
    assert maps.centre_mm == pytest.approx([300.0, -20.0], abs=1e-6)
    assert maps.widths_mm.tolist() == [80, 70, 60, 50, 40, 30, 20, 10]
    write_cspace(tmp_path / "m.npz", maps)
    back = read_cspace(tmp_path / "m.npz")
    assert back.hand == maps.hand and back.grid == maps.grid
    assert np.array_equal(back.largest(), maps.largest())
    for k in range(len(maps.widths_mm)):
        assert np.array_equal(back.width_map(k).labels(), maps.width_map(k).labels())


def test_reader_rejects_other_files_with_one_clear_error(tmp_path):
    with pytest.raises(InputFileError, match="cannot read C-space maps"):
        read_cspace(tmp_path / "missing.npz")
    (tmp_path / "text.npz").write_text("not a zip")
    with pytest.raises(InputFileError, match="not a cagepipe C-space map file"):
        read_cspace(tmp_path / "text.npz")
    np.savez(tmp_path / "old.npz", meta=np.array(json.dumps({"version": 0})))
    with pytest.raises(InputFileError, match="version 0 is not supported"):
        read_cspace(tmp_path / "old.npz")
