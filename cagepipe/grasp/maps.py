"""C-space maps of the one-actuator hand around one object: the caging test at every open width.

The object is planned in a grid centred on its area centroid, so that a polygon in the table
frame (e.g. at x ≈ 300 mm) fits the ±L grid: C-space (x, y) are relative to `centre_mm`, and a
configuration is moved back to the table frame by adding it. θ is unchanged.

File (`results/cspace/{item}.npz`, plain numpy, `np.load(path)`):

- `meta`: a JSON string with `version`, `grid` (nx, ny, ntheta, extent_mm, cell_mm), `hand`,
  `n_b`, `certified`, `supersample`, `centre_mm` and `polygon_mm` (table frame);
- `widths_mm` (W,): the open widths, widest first;
- per width k: `obstacles_{k}` = `np.packbits` of the (n_θ, n_x, n_y) C-obstacle mask,
  `region_index_{k}` (int64, sorted) = flat indices into that shape of every caging-region box,
  `region_label_{k}` (int32) = their region ids (1 = largest), `regions_{k}` = region sizes,
  largest first. Every other box is the escape component.

`np.unpackbits(obstacles_k, count=nθ·nx·ny).reshape(nθ, nx, ny)` gives the obstacle mask;
`read_cspace(path).width_map(k).labels()` gives the same label map as `CageResult.labels()`.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cagepipe.caging.cspace import (
    DistanceField,
    Grid,
    MetaObjects,
    OfflineMap,
    distance_field,
    meta_objects,
    offline_map,
)
from cagepipe.caging.regions import ESCAPE, OBSTACLE, CageResult, cage_test
from cagepipe.errors import CagepipeError, InputFileError
from cagepipe.files import atomic_path
from cagepipe.geometry.formation import Formation, Hand
from cagepipe.geometry.polygon import Polygon
from cagepipe.limits import GRID_BYTES_PER_BOX, MAP_BYTES_PER_BOX, check_memory
from cagepipe.options import N_B_BOXES

FORMAT_VERSION = 1


@functools.lru_cache(maxsize=512)
def hand_offline_map(hand: Hand, width_mm: float, grid: Grid, supersample: int = 3) -> OfflineMap:
    """The off-line mapping of the hand at open width w, built once per process and reused."""
    return offline_map(hand.formation(width_mm), grid, supersample=supersample)


@dataclass(frozen=True, eq=False)
class WidthMap:
    """Labelled C-space of the hand at one width, stored sparsely.

    Attributes
    ----------
    shape : (n_θ, n_x, n_y)
    occupied : (P, I, J) bool ndarray
        C-obstacle on a crop of the grid; slices repeat with period P (P divides n_θ: the
        built slices of a symmetric formation). Boxes outside the crop are free.
    crop : (i0, j0)
        Grid index of crop box (0, 0).
    region_index : (B,) int64 ndarray
        Sorted flat indices (into `shape`) of every caging-region box.
    region_label : (B,) int32 ndarray
        Region id (1 = largest) of each of those boxes.
    """

    shape: tuple[int, int, int]
    occupied: np.ndarray
    crop: tuple[int, int]
    region_index: np.ndarray
    region_label: np.ndarray

    @classmethod
    def from_result(cls, result: CageResult) -> WidthMap:
        """Sparse form of a caging test's label map."""
        index, label = result.region_boxes()
        obstacles = result.obstacles
        return cls(result.grid.shape, obstacles.occupied, obstacles.crop, index, label)

    @classmethod
    def from_dense(
        cls, obstacle: np.ndarray, region_index: np.ndarray, region_label: np.ndarray
    ) -> WidthMap:
        """From a full-grid (n_θ, n_x, n_y) obstacle mask, cropped to its footprint."""
        footprint = obstacle.any(axis=0)
        rows = np.flatnonzero(footprint.any(axis=1))
        cols = np.flatnonzero(footprint.any(axis=0))
        i0, i1 = (int(rows[0]), int(rows[-1]) + 1) if len(rows) else (0, 0)
        j0, j1 = (int(cols[0]), int(cols[-1]) + 1) if len(cols) else (0, 0)
        occupied = np.ascontiguousarray(obstacle[:, i0:i1, j0:j1])
        return cls(obstacle.shape, occupied, (i0, j0), region_index, region_label)

    def obstacle_at(self, flat: np.ndarray) -> np.ndarray:
        """Whether each box (flat indices) is C-obstacle."""
        t, i, j = np.unravel_index(np.asarray(flat, dtype=np.int64), self.shape)
        period, ni, nj = self.occupied.shape
        i, j = i - self.crop[0], j - self.crop[1]
        inside = (i >= 0) & (i < ni) & (j >= 0) & (j < nj)
        out = np.zeros(len(t), dtype=bool)
        out[inside] = self.occupied[t[inside] % period, i[inside], j[inside]]
        return out

    def labels_at(self, flat: np.ndarray) -> np.ndarray:
        """Labels (OBSTACLE, ESCAPE or region id) of the boxes with flat indices `flat`."""
        flat = np.asarray(flat, dtype=np.int64)
        out = np.where(self.obstacle_at(flat), OBSTACLE, ESCAPE).astype(np.int32)
        if len(self.region_index):
            pos = np.minimum(np.searchsorted(self.region_index, flat), len(self.region_index) - 1)
            hit = self.region_index[pos] == flat
            out[hit] = self.region_label[pos[hit]]
        return out

    def component(self, region: int) -> np.ndarray:
        """Sorted flat indices of the boxes of caging region `region` (1 = largest)."""
        return self.region_index[self.region_label == region]

    def obstacle(self) -> np.ndarray:
        """Full-grid (n_θ, n_x, n_y) bool C-obstacle mask."""
        out = np.zeros(self.shape, dtype=bool)
        period, ni, nj = self.occupied.shape
        i0, j0 = self.crop
        out[:, i0 : i0 + ni, j0 : j0 + nj] = np.tile(self.occupied, (self.shape[0] // period, 1, 1))
        return out

    def labels(self) -> np.ndarray:
        """Dense (n_θ, n_x, n_y) int32 label map, as `CageResult.labels()`."""
        out = np.where(self.obstacle(), OBSTACLE, ESCAPE).astype(np.int32)
        out.ravel()[self.region_index] = self.region_label
        return out


@dataclass(frozen=True, eq=False)
class HandMaps:
    """The caging test of one object at every open width of the hand.

    Attributes
    ----------
    polygon : Polygon
        The object in the table frame.
    centre_mm : (2,) float64 ndarray
        Table-frame position of the grid centre (the polygon's area centroid).
    hand : Hand
    grid : Grid
    n_b : int
    certified : bool
    supersample : int
    widths_mm : (W,) float64 ndarray
        Open widths, widest first.
    regions : tuple of (R_k,) int64 ndarrays
        Caging-region sizes at each width, largest first.
    source : str
        Where the maps came from (the file, for messages).
    """

    polygon: Polygon
    centre_mm: np.ndarray
    hand: Hand
    grid: Grid
    n_b: int
    certified: bool
    supersample: int
    widths_mm: np.ndarray
    regions: tuple[np.ndarray, ...]
    _maps: dict[int, WidthMap] = field(default_factory=dict, repr=False)
    source: str = "C-space maps"

    @functools.cached_property
    def local_polygon(self) -> Polygon:
        """The object in the grid frame (translated by -centre_mm)."""
        return self.polygon.transformed(-self.centre_mm[0], -self.centre_mm[1], 0.0)

    @functools.cached_property
    def _meta(self) -> MetaObjects | None:
        # the default rule's raster depends on the finger radius only, so it serves every
        # width; the certified rule's depths depend on the finger offsets
        if self.certified:
            return None
        return meta_objects(self.local_polygon, self._omap(0))

    def _omap(self, k: int) -> OfflineMap:
        return hand_offline_map(self.hand, float(self.widths_mm[k]), self.grid, self.supersample)

    def formation(self, k: int) -> Formation:
        """The hand's formation at width k."""
        return self.hand.formation(float(self.widths_mm[k]))

    def largest(self) -> np.ndarray:
        """(W,) int64: the largest caging region's size at each width (0: none)."""
        return np.array([int(r[0]) if len(r) else 0 for r in self.regions], dtype=np.int64)

    def cage(self, k: int) -> CageResult:
        """The caging test at width k (rerun on the object; ~5 ms)."""
        return cage_test(
            self.local_polygon,
            self._omap(k),
            n_b=self.n_b,
            certified=self.certified,
            meta=self._meta,
        )

    def certainly_enclosed(self, k: int, box: tuple[int, int, int]) -> bool:
        """Whether box (t, i, j) lies, at width k, in a region walled in by boxes that collide
        entirely (the certified rule, no size threshold). A collision-free configuration in
        such a box is caged in the continuous problem, not only on the grid."""
        omap = self._omap(k)
        meta = meta_objects(self.local_polygon, omap, certified=True, field=self._field)
        result = cage_test(self.local_polygon, omap, n_b=0, certified=True, meta=meta)
        return result.region_at(box) > 0

    @functools.cached_property
    def _field(self) -> DistanceField:
        # the widest width has the largest certified margin ρ, so its padding serves all
        widest = self._omap(int(np.argmax(self.widths_mm)))
        return distance_field(
            self.local_polygon, widest, pad_mm=float(widest.certify_radius_mm.max())
        )

    def width_map(self, k: int) -> WidthMap:
        """The labelled C-space at width k (computed on first use, then kept)."""
        if k not in self._maps:
            self._maps[k] = WidthMap.from_result(self.cage(k))
        return self._maps[k]

    def describe(self) -> dict:
        """JSON-ready description (the file's `meta`)."""
        return {
            "version": FORMAT_VERSION,
            "grid": self.grid.describe(),
            "hand": self.hand.to_json(),
            "n_b": self.n_b,
            "certified": self.certified,
            "supersample": self.supersample,
            "centre_mm": self.centre_mm.tolist(),
            "polygon_mm": self.polygon.vertices_mm.tolist(),
        }


def map_hand(
    polygon: Polygon,
    hand: Hand,
    *,
    grid: Grid,
    width_step_mm: float = 2.0,
    n_b: int = N_B_BOXES,
    certified: bool = False,
    supersample: int = 3,
) -> HandMaps:
    """Caging test of `polygon` (table frame) at the hand's widths, `width_step_mm` apart.

    Only the region sizes are kept: a width's labelled map is built again by
    `HandMaps.width_map(k)` when asked (a caging test is ~1 ms; a plan needs a few widths).
    """
    n_widths = (hand.width_max_mm - hand.width_min_mm) / width_step_mm + 2
    boxes = float(np.prod(grid.shape))
    check_memory(
        f"plan.width_step_mm = {width_step_mm:g}: {n_widths:.3g} widths of {boxes:.3g} boxes",
        boxes * (n_widths * MAP_BYTES_PER_BOX + GRID_BYTES_PER_BOX),
        fix="raise --width-step or reduce --grid",
    )
    centre = np.array(polygon.geometry.centroid.coords[0], dtype=np.float64)
    widths = hand.widths(width_step_mm)
    empty = HandMaps(polygon, centre, hand, grid, n_b, certified, supersample, widths, ())
    regions = tuple(empty.cage(k).regions for k in range(len(widths)))
    return dataclasses.replace(empty, regions=regions)


def write_cspace(path: str | Path, maps: HandMaps) -> None:
    """Write the maps of every width to `path` (.npz, atomically)."""
    arrays = {
        "meta": np.array(json.dumps(maps.describe())),
        "widths_mm": maps.widths_mm,
    }
    for k in range(len(maps.widths_mm)):
        wm = maps.width_map(k)
        arrays[f"obstacles_{k}"] = np.packbits(wm.obstacle())
        arrays[f"region_index_{k}"] = wm.region_index
        arrays[f"region_label_{k}"] = wm.region_label
        arrays[f"regions_{k}"] = maps.regions[k]
    with atomic_path(path) as tmp, open(tmp, "wb") as handle:
        np.savez_compressed(handle, **arrays)


_UNREADABLE = (
    KeyError,
    ValueError,
    TypeError,
    AttributeError,
    EOFError,
    zipfile.BadZipFile,
    zlib.error,
)


def read_cspace(path: str | Path) -> HandMaps:
    """Read maps written by `write_cspace`; a wrong or unreadable file is one InputFileError."""
    try:
        if Path(path).is_file() and not zipfile.is_zipfile(path):
            raise InputFileError(
                f"{path}: not a cagepipe C-space map file (not an .npz archive: empty, "
                "truncated or another format; rebuild it with `cagepipe cspace`)"
            )
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            if meta.get("version") != FORMAT_VERSION:
                raise InputFileError(
                    f"{path}: C-space map version {meta.get('version')!r} is not supported "
                    f"(expected {FORMAT_VERSION})"
                )
            widths = np.asarray(data["widths_mm"], dtype=np.float64)
            g = meta["grid"]
            grid = Grid(g["nx"], g["ny"], g["ntheta"], g["extent_mm"])
            hand = Hand.from_json(meta["hand"], source=f"{path} hand")
            maps = HandMaps(
                Polygon(np.asarray(meta["polygon_mm"], dtype=np.float64)),
                np.asarray(meta["centre_mm"], dtype=np.float64),
                hand,
                grid,
                int(meta["n_b"]),
                bool(meta["certified"]),
                int(meta["supersample"]),
                widths,
                tuple(np.asarray(data[f"regions_{k}"]) for k in range(len(widths))),
                source=str(path),
            )
            size = int(np.prod(grid.shape))
            for k in range(len(widths)):
                obstacle = np.unpackbits(data[f"obstacles_{k}"], count=size).astype(bool)
                maps._maps[k] = WidthMap.from_dense(
                    obstacle.reshape(grid.shape),
                    np.asarray(data[f"region_index_{k}"], dtype=np.int64),
                    np.asarray(data[f"region_label_{k}"], dtype=np.int32),
                )
    except OSError as exc:
        raise InputFileError(f"{path}: cannot read C-space maps ({exc})") from None
    except CagepipeError as exc:
        if isinstance(exc, InputFileError) and str(exc).startswith(str(path)):
            raise
        raise InputFileError(f"{path}: not a usable C-space map file ({exc})") from None
    except _UNREADABLE as exc:
        raise InputFileError(
            f"{path}: not a cagepipe C-space map file ({type(exc).__name__}: {exc}; "
            "truncated or corrupt? rebuild it with `cagepipe cspace`)"
        ) from None
    return maps
