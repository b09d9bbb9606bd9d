"""The caging test gives the verdicts, regions and label maps of a plain whole-grid reference.

The fast test rebuilds only n_θ/m slices on a crop as bit rows and labels runs of free boxes;
the reference (tests/cage_reference.py) builds every box of the 150 × 150 × 144 grid from the
definition and labels it with scipy. They must agree box for box on the study's shapes.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cagepipe.caging.bits import words_for
from cagepipe.caging.cspace import Grid, Obstacles, meta_objects, offline_map
from cagepipe.caging.regions import OBSTACLE, cage_test, label_regions
from cagepipe.errors import GridError
from cagepipe.geometry.formation import Formation, basic_design_grid, rectangle
from cagepipe.shapes import mpeg7_files, random_shape, read_silhouette, silhouette_polygon
from tests.cage_reference import reference_cage_test, reference_regions
from tests.paths import MPEG7

GRID = Grid()
STUDY_SEEDS = {"a": 1, "b": 2, "c": 3}  # workflow/config.yaml shapes.random_seeds
FORMATIONS = basic_design_grid()  # the 20 (w, h) of the basic design, mm
SQUARES = [(s, s) for s in (16, 32, 48, 64, 80)]


def _random(group: str, index: int):
    return random_shape(group, index, seed=STUDY_SEEDS[group])[0]


def _three_fingers(ring_mm: float) -> Formation:
    a = np.array([0.0, 2 * np.pi / 3, 4 * np.pi / 3]) + 0.3
    return Formation(ring_mm * np.c_[np.cos(a), np.sin(a)])


def _cases():
    """(id, shape source, formation, use_symmetry, certified) of every compared test."""
    cases = []
    for group in "abc":  # 3 groups × 12 shapes × 5 of the 20 formations, plain rule
        for index in range(12):
            for f in range(5):
                w, h = FORMATIONS[(4 * index + 5 * f + "abc".index(group)) % 20]
                cases.append((f"{group}{index}-{w:g}x{h:g}", (group, index), (w, h, 0.0), 1, 0))
    for index in range(12):  # squares: symmetry order 4
        w, h = SQUARES[index % 5]
        group = "abc"[index % 3]
        cases.append((f"{group}{index}-sq{w:g}", (group, index), (w, h, 0.0), 1, 0))
    for index in range(12):  # the robot's finger radius
        w, h = FORMATIONS[(7 * index) % 20]
        group = "abc"[index % 3]
        cases.append((f"{group}{index}-{w:g}x{h:g}-r5", (group, index), (w, h, 5.0), 1, 0))
    for index in range(12):  # every slice built and labelled: symmetry order 1
        w, h = (FORMATIONS + SQUARES)[(3 * index + 1) % 25]
        group = "abc"[index % 3]
        cases.append((f"{group}{index}-{w:g}x{h:g}-full", (group, index), (w, h, 0.0), 0, 0))
    for index in range(12):  # certified rule: certain obstacles, uncounted maybe-boxes
        w, h = FORMATIONS[(9 * index + 2) % 20]
        group = "abc"[index % 3]
        radius = 5.0 if index % 2 else 0.0
        ident = f"{group}{index}-{w:g}x{h:g}-r{radius:g}-certified"
        cases.append((ident, (group, index), (w, h, radius), 1, 1))
    for index in range(6):  # three fingers: no symmetry at all
        ring = (22.0, 26.0, 30.0)[index % 3]
        cases.append((f"a{index}-ring{ring:g}", ("a", index), ("ring", ring, 0.0), 1, 0))
    for index in range(24):  # MPEG-7 silhouettes
        w, h = (FORMATIONS + SQUARES)[(5 * index + 3) % 25]
        cases.append((f"mpeg7-{index}-{w:g}x{h:g}", ("mpeg7", index), (w, h, 0.0), 1, 0))
    return cases


def _polygon(source):
    kind, index = source
    if kind != "mpeg7":
        return _random(kind, index)
    if not MPEG7.is_dir():
        pytest.skip(f"MPEG-7 silhouettes not at {MPEG7}")
    files = mpeg7_files(MPEG7)
    path = files[(index * 58 + 11) % len(files)]  # spread over the classes
    return silhouette_polygon(read_silhouette(path), tolerance_mm=0.5, name=path.name)[0]


def _formation(spec) -> Formation:
    if spec[0] == "ring":
        return _three_fingers(spec[1])
    w, h, radius = spec
    return rectangle(w, h, radius)


CASES = _cases()


@pytest.mark.parametrize(
    ("source", "spec", "use_symmetry", "certified"),
    [case[1:] for case in CASES],
    ids=[case[0] for case in CASES],
)
def test_fast_test_matches_the_whole_grid_reference(source, spec, use_symmetry, certified):
    polygon, formation = _polygon(source), _formation(spec)
    ref = reference_cage_test(polygon, formation, GRID, certified=bool(certified))
    omap = offline_map(formation, GRID, use_symmetry=bool(use_symmetry))
    fast = cage_test(polygon, omap, certified=bool(certified))
    assert fast.caged == ref.caged
    assert fast.largest_region == (int(ref.regions[0]) if len(ref.regions) else 0)
    assert np.array_equal(fast.regions, ref.regions), (fast.regions[:5], ref.regions[:5])
    labels = fast.labels()
    assert np.array_equal(labels, ref.labels)
    flat, region = fast.region_boxes()
    assert np.array_equal(flat, np.flatnonzero(ref.labels > 0))
    assert np.array_equal(region, ref.labels.ravel()[flat])
    rng = np.random.default_rng(len(flat))
    for box in zip(*(rng.integers(0, n, 200) for n in GRID.shape), strict=True):
        assert fast.region_at(box) == ref.labels[box]


def test_the_cases_hold_cages_ties_and_escapes():
    """The comparison above is only as strong as its cases: some must be caged with tied
    regions (symmetry copies), some not caged with small enclosed pockets."""
    verdicts = []
    for _, source, spec, *_ in CASES[:60:3]:
        if source[0] == "mpeg7":
            continue
        r = cage_test(_polygon(source), offline_map(_formation(spec), GRID))
        verdicts.append((r.caged, len(r.regions) > 1 and r.regions[0] == r.regions[1]))
    assert any(caged and tie for caged, tie in verdicts)
    assert any(not caged for caged, _ in verdicts)


@st.composite
def _built_slices(draw):
    """Random obstacle bit rows of a small crop, with the widths that end on word borders."""
    nt = draw(st.integers(1, 4))
    ni = draw(st.integers(3, 9))
    nj = draw(st.sampled_from([3, 7, 63, 64, 65, 127, 128, 130]))
    density = draw(st.sampled_from([0.2, 0.45, 0.6]))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    occupied = rng.random((nt, ni, nj)) < density
    uncounted = rng.random((nt, ni, nj)) < 0.2
    order = draw(st.sampled_from([1, 2, 4]))
    return occupied, uncounted, order


def _pack(occupied: np.ndarray) -> np.ndarray:
    nj = occupied.shape[-1]
    padded = np.zeros((*occupied.shape[:2], 64 * words_for(nj)), dtype=bool)
    padded[..., :nj] = occupied
    return np.packbits(padded, axis=-1, bitorder="little").view("<u8").astype(np.uint64)


@settings(max_examples=300, deadline=None)
@given(_built_slices(), st.booleans())
def test_runs_label_like_the_full_stack_of_copies(case, count_all):
    """label_regions on m copies of random slices = scipy on the stacked full grid, for rows
    that end inside a word, on a word border, and runs that touch both crop sides."""
    occupied, uncounted, order = case
    obstacles = Obstacles(_pack(occupied), (0, 0), occupied.shape[2])
    assert np.array_equal(obstacles.occupied, occupied)
    skip = None if count_all else uncounted
    components, node_region, regions = label_regions(obstacles, order, uncounted=skip)
    crop_labels = components.crop_labels
    full_free = ~np.tile(occupied, (order, 1, 1))
    counted = None if count_all else ~np.tile(uncounted, (order, 1, 1))
    ref_regions, ref_labels = reference_regions(full_free, counted)
    assert np.array_equal(regions, ref_regions)
    nl = len(node_region) // order
    got = np.concatenate([node_region[crop_labels + c * nl] for c in range(order)])
    got[~full_free] = OBSTACLE
    assert np.array_equal(got, ref_labels)


def test_meta_objects_of_another_lattice_are_refused():
    polygon = _random("a", 0)
    meta = meta_objects(polygon, offline_map(rectangle(48, 30), GRID, supersample=5))
    with pytest.raises(GridError, match=r"supersample 5.*uses 3"):
        cage_test(polygon, offline_map(rectangle(48, 30), GRID), meta=meta)
