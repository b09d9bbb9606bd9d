"""Make the committed simulated SR4000 captures in recordings/ (run from the repository root).

    .venv/bin/python scripts/make_recordings.py [--mpeg7 ../shared/data/mpeg7] [--out recordings]

Each capture: an extruded polygon scaled to a background circle of 75 mm, placed near
x = 300 mm, y = 0 on the plate in front of the arm, 20 frames at 20 Hz seen by the simulated
SR4000 0.8 m above (target (300, 0, 0)), ROS 2 MCAP with the ground truth in the metadata, made
by the pipeline's own verb `cagepipe capture simulate --images-only`: the driver's distance,
intensity and confidence images with camera info and tf, no point cloud (the reader rebuilds
it from the distance image), zstd level 19 chunks, so that nine recordings of 20 frames stay
under 10 MB. Outlines: the section V demo outlines (`cagepipe.shapes.demo`), two random stars,
and two MPEG-7 silhouettes imported as the study imports them (`cagepipe.shapes.mpeg7`). Seeds
are fixed: the same command gives the same files.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from cagepipe.cli import main as cagepipe
from cagepipe.files import write_json
from cagepipe.shapes.demo import DEMO_OUTLINES, fit_circle, regular_outline
from cagepipe.shapes.mpeg7 import read_silhouette, silhouette_polygon

DIAMETER_MM = 75.0
MPEG7 = {"mpeg7_apple": "apple-1.gif", "mpeg7_hammer": "hammer-1.gif"}
# turned half a turn: at 0.37 k rad the hammer's head, where it is caged, lies 337 mm out, past
# the Katana's reach at grasp height; turned, the head faces the arm (x ≈ 280 mm)
TURNED = {"mpeg7_hammer"}


def _star(seed: int, n: int = 9) -> np.ndarray:
    """A random star: vertices at equal angles, radii uniform in [0.35, 1] (Alg. 1 style)."""
    rng = np.random.default_rng(seed)
    return regular_outline(n) * rng.uniform(0.35, 1.0, size=(n, 1))


def shapes(mpeg7: Path) -> dict[str, tuple[np.ndarray, float]]:
    """{name: (outline fitted to the 75 mm circle, height mm)} of the recorded objects."""
    outlines = {**DEMO_OUTLINES, "star_7": (_star(7), 30.0), "star_11": (_star(11), 30.0)}
    out = {name: (fit_circle(v, DIAMETER_MM), h) for name, (v, h) in outlines.items()}
    for name, gif in MPEG7.items():
        polygon, _ = silhouette_polygon(read_silhouette(mpeg7 / gif), diameter_mm=DIAMETER_MM)
        out[name] = (polygon.vertices_mm, 30.0)
    return out


def placement(k: int, name: str) -> tuple[float, float, float]:
    """(x mm, y mm, θ rad) of the k-th recorded object on the table."""
    theta = 0.37 * k - (np.pi if name in TURNED else 0.0)
    return 300.0 + 8.0 * np.sin(k), 10.0 * np.cos(1.7 * k), theta


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mpeg7", default="../shared/data/mpeg7", type=Path)
    parser.add_argument("--out", default="recordings", type=Path)
    parser.add_argument("--frames", type=int, default=20)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        for k, (name, (outline, height)) in enumerate(shapes(args.mpeg7).items()):
            polygon = Path(tmp) / f"{name}.json"
            write_json(polygon, {"vertices": np.asarray(outline).tolist()})
            pose = placement(k, name)
            path = args.out / f"{name}.mcap"
            argv = ["capture", "simulate", "--polygon", str(polygon), "--out", str(path)]
            argv += ["--pose", ",".join(repr(float(v)) for v in pose), "--height", str(height)]
            argv += ["--camera-target", "300,0,0", "--frames", str(args.frames)]
            argv += ["--seed", str(100 + k), "--name", name]
            argv += ["--images-only", "--zstd-level", "19"]
            status = cagepipe(argv)
            if status:
                raise SystemExit(status)
            print(f"{path}: {path.stat().st_size / 1e3:.0f} kB")


if __name__ == "__main__":
    main()
