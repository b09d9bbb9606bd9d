"""Shape sets: Alg. 1 random generator, MPEG-7 import, files, CLI, gallery."""

from __future__ import annotations

import collections
import io
import json
import zipfile
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from rerun.chunk import RrdReader

from cagepipe import shapes
from cagepipe.cli import main
from cagepipe.errors import InputFileError, PolygonError
from tests.paths import MPEG7

needs_mpeg7 = pytest.mark.skipif(not MPEG7.is_dir(), reason="MPEG-7 images not present")


@pytest.mark.parametrize("group", ["a", "b", "c"])
def test_random_shapes_have_n_s_vertices_on_level_lattice_at_equal_angles(group):
    n_rays, n_levels = shapes.GROUPS[group]
    step = (shapes.DIAMETER_MM / 2) / n_levels
    for s in shapes.random_set(group, 60, seed=7).shapes:
        v = s.polygon.vertices_mm
        assert len(v) == n_rays
        levels = np.hypot(*v.T) / step
        np.testing.assert_allclose(levels, np.round(levels), atol=1e-9)
        assert levels.min() >= 0 and levels.max() <= n_levels + 1e-9
        on_ray = levels > 0.5
        k = np.flatnonzero(on_ray)
        angles = np.arctan2(v[on_ray, 1], v[on_ray, 0]) % (2 * np.pi)
        np.testing.assert_allclose(angles, 2 * np.pi * k / n_rays, atol=1e-9)


def test_level_zero_is_kept_so_vertices_can_sit_at_the_centre():
    v = np.concatenate([s.polygon.vertices_mm for s in shapes.random_set("a", 100, seed=1).shapes])
    assert np.any(np.hypot(*v.T) < 1e-12)


def test_zero_area_draws_are_drawn_again_and_counted():
    n_rays, n_levels = shapes.GROUPS["c"]
    shape_set = shapes.random_set("c", 300, seed=5)
    redrawn = [s for s in shape_set.shapes if s.redraws > 0]
    assert redrawn, "group c (4 rays) must hit a zero-area draw within 300 shapes"
    assert shape_set.metadata["redraws"] == sum(s.redraws for s in shape_set.shapes)
    s = redrawn[0]
    rng = np.random.default_rng([5, s.index])
    first = rng.integers(0, n_levels + 1, size=n_rays)
    assert not np.any(first * np.roll(first, -1) > 0)  # the rejected draw had zero area
    assert s.polygon.area_mm2 > 0


def test_shape_i_does_not_depend_on_the_set_size():
    small = shapes.random_set("b", 5, seed=3).shapes
    large = shapes.random_set("b", 50, seed=3).shapes
    for a, b in zip(small, large[:5], strict=True):
        np.testing.assert_array_equal(a.polygon.vertices_mm, b.polygon.vertices_mm)


def test_same_seed_gives_byte_identical_files_and_another_seed_does_not(tmp_path):
    for name, seed in (("one", 11), ("two", 11), ("three", 12)):
        assert (
            main(
                [
                    "shapes",
                    "random",
                    "--group",
                    "b",
                    "--n",
                    "40",
                    "--seed",
                    str(seed),
                    "--out",
                    str(tmp_path / name / "s.parquet"),
                ]
            )
            == 0
        )
    for ext in ("parquet", "jsonl"):
        one, two, three = (
            (tmp_path / d / f"s.{ext}").read_bytes() for d in ("one", "two", "three")
        )
        assert one == two
        assert one != three


def test_unknown_group_is_one_clear_error():
    with pytest.raises(PolygonError, match="unknown generator group 'd'; valid: a, b, c"):
        shapes.random_set("d", 3, seed=0)


def test_parquet_round_trip_and_jsonl_twin_feed_cage_polygons(tmp_path, capsys):
    path = tmp_path / "random_a.parquet"
    shapes.write_shape_set(shapes.random_set("a", 3, seed=2), path)
    back = shapes.read_shape_set(path)
    assert [s.id for s in back.shapes] == ["random_a-0000", "random_a-0001", "random_a-0002"]
    assert back.metadata["version"] == shapes.FORMAT_VERSION
    assert back.metadata["group"] == "a"
    capsys.readouterr()
    argv = [
        "cage",
        "--polygons",
        str(shapes.jsonl_path(path)),
        "--formation",
        "48,30",
        "--grid",
        "60,60,24",
    ]
    assert main(argv) == 0
    *verdicts, summary = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert summary == {"summary": {"lines": 3, "ok": 3, "errors": 0}}
    assert [v["id"] for v in verdicts] == [s.id for s in back.shapes]
    assert all(isinstance(v["caged"], bool) for v in verdicts)


def test_reading_a_file_that_is_no_shape_set_is_one_error(tmp_path):
    bad = tmp_path / "x.parquet"
    bad.write_text("no parquet")
    with pytest.raises(InputFileError, match="cannot read shape set"):
        shapes.read_shape_set(bad)


def _gif(path: Path, mask: np.ndarray) -> None:
    Image.fromarray(np.where(mask, 255, 0).astype(np.uint8)).convert("P").save(path)


def _disc(size: int = 60, radius: float = 20, centre=(30, 30)) -> np.ndarray:
    yy, xx = np.mgrid[:size, :size]
    return (xx - centre[0]) ** 2 + (yy - centre[1]) ** 2 <= radius**2


def test_bad_files_are_skipped_with_a_warning_naming_them_and_counted(tmp_path):
    _gif(tmp_path / "disc-1.gif", _disc())
    (tmp_path / "text-1.gif").write_text("not an image")
    _gif(tmp_path / "empty-1.gif", np.zeros((40, 40), bool))
    _gif(tmp_path / "edge-1.gif", _disc(centre=(5, 30)))
    with pytest.warns(UserWarning) as caught:
        strict = shapes.mpeg7_set(tmp_path, sample=None, border="skip")
    messages = " | ".join(str(w.message) for w in caught)
    for name in ("text-1.gif", "empty-1.gif", "edge-1.gif"):
        assert name in messages
    assert strict.metadata["n_skipped"] == 3
    assert {s["file"] for s in strict.metadata["skipped"]} == {
        "text-1.gif",
        "empty-1.gif",
        "edge-1.gif",
    }
    assert [s.source for s in strict.shapes] == ["disc-1.gif"]
    with pytest.warns(UserWarning):
        padded = shapes.mpeg7_set(tmp_path, sample=None)  # default: frame taken as background
    assert padded.metadata["n_skipped"] == 2
    assert padded.metadata["touching_border"] == 1
    assert sorted(s.source for s in padded.shapes) == ["disc-1.gif", "edge-1.gif"]


def test_holes_are_filled_and_the_largest_blob_kept():
    mask = _disc(80, 30, (40, 40)) & ~_disc(80, 10, (40, 40))
    mask[2:5, 2:5] = True  # a speck
    polygon, info = shapes.silhouette_polygon(mask)
    assert info["pixel_area_px"] == pytest.approx(_disc(80, 30, (40, 40)).sum())
    filled_mm2 = _disc(80, 30, (40, 40)).sum() * info["scale_mm_per_px"] ** 2
    assert polygon.area_mm2 == pytest.approx(filled_mm2, rel=0.01)
    assert polygon.area_mm2 > 0.95 * np.pi * 40**2  # a filled disc of diameter D, not a ring


def test_cli_missing_mpeg7_folder_is_one_line_error(tmp_path, capsys):
    out = tmp_path / "m.parquet"
    assert main(["shapes", "mpeg7", "--dir", str(tmp_path / "nope"), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith("cagepipe shapes: error:") and "set shapes.mpeg7_dir" in err[0]
    assert not out.exists()


def _zip_url(tmp_path: Path, files: dict[str, bytes]) -> tuple[str, bytes]:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as z:
        for name, data in files.items():
            z.writestr(name, data)
    path = tmp_path / "archive.zip"
    path.write_bytes(buffer.getvalue())
    return path.as_uri(), buffer.getvalue()


def test_download_checks_the_archive_before_unpacking(tmp_path):
    url, _ = _zip_url(tmp_path, {"MPEG7/apple-1.gif": b"GIF89a"})
    with pytest.raises(InputFileError, match="expected 1400 GIFs of 70 classes, found 1 GIFs"):
        shapes.download_mpeg7(url, tmp_path / "mpeg7")
    with pytest.raises(InputFileError, match="archive SHA-256 is"):
        shapes.download_mpeg7(url, tmp_path / "mpeg7", sha256="0" * 64)
    with pytest.raises(InputFileError, match="cannot download the MPEG-7 archive"):
        shapes.download_mpeg7((tmp_path / "missing.zip").as_uri(), tmp_path / "mpeg7")
    assert not (tmp_path / "mpeg7").exists()


def test_download_unpacks_a_complete_archive_flat(tmp_path):
    files = {f"CE/c{k}-{i}.gif": b"GIF89a" for k in range(70) for i in range(1, 21)}
    url, _ = _zip_url(tmp_path, files)
    folder = shapes.download_mpeg7(url, tmp_path / "mpeg7")
    assert len(shapes.mpeg7_files(folder)) == 1400


@pytest.fixture(scope="module")
def mpeg7_all():
    return shapes.mpeg7_set(MPEG7, sample=None)


@needs_mpeg7
def test_every_mpeg7_file_imports_inside_the_circle_with_its_pixel_area(mpeg7_all):
    meta = mpeg7_all.metadata
    assert meta["files"] == 1400
    assert meta["imported"] + meta["n_skipped"] == 1400
    assert all(s["reason"] for s in meta["skipped"])
    assert meta["n_skipped"] == 0  # every CE-Shape-1 file gives a polygon
    for s in mpeg7_all.shapes:
        r = np.hypot(*s.polygon.vertices_mm.T)
        assert r.max() == pytest.approx(shapes.DIAMETER_MM / 2, abs=1e-9), s.source
        pixel_area_mm2 = s.pixel_area_px * s.scale_mm_per_px**2
        assert s.polygon.area_mm2 == pytest.approx(pixel_area_mm2, rel=0.02), s.source
        assert 0 < s.tolerance_mm <= shapes.TOLERANCE_MM


@needs_mpeg7
def test_mpeg7_classes_are_parsed_before_the_last_dash(mpeg7_all):
    counts = collections.Counter(s.label for s in mpeg7_all.shapes)
    assert len(counts) == 70 and set(counts.values()) == {20}
    assert {"device0", "cellular_phone", "Bone", "bottle"} <= set(counts)


@needs_mpeg7
def test_default_sample_is_1100_stratified_by_class_and_seeded(mpeg7_all):
    one = shapes.stratified_sample(mpeg7_all.shapes, 1100, seed=0)
    again = shapes.stratified_sample(mpeg7_all.shapes, 1100, seed=0)
    other = shapes.stratified_sample(mpeg7_all.shapes, 1100, seed=1)
    assert len(one) == 1100
    assert [s.id for s in one] == [s.id for s in again]
    assert [s.id for s in one] != [s.id for s in other]
    per_class = collections.Counter(s.label for s in one)
    assert collections.Counter(per_class.values()) == {16: 50, 15: 20}


def test_sample_larger_than_the_imported_set_is_an_error():
    few = shapes.random_set("a", 3, seed=0).shapes
    with pytest.raises(InputFileError, match="sample of 5 asked, but only 3 shapes imported"):
        shapes.stratified_sample(few, 5, seed=0)


def test_gallery_has_one_entity_per_shape(tmp_path, monkeypatch):
    monkeypatch.delenv("RERUN", raising=False)
    path = tmp_path / "random_c.parquet"
    shapes.write_shape_set(shapes.random_set("c", 4, seed=1), path)
    rrd = tmp_path / "g.rrd"
    assert main(["shapes", "gallery", "--shapes", str(path), "--out", str(rrd)]) == 0
    entities = {ch.entity_path for ch in RrdReader(rrd).stream()}
    assert {f"/gallery/random_c-000{i}" for i in range(4)} <= entities
