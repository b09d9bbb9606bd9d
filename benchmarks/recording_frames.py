"""What a distance-image recording and the number of frames change in perception.

    .venv/bin/python benchmarks/recording_frames.py [--mpeg7 ../shared/data/mpeg7]

The nine objects of recordings/ (same placements and seeds as `scripts/make_recordings.py`),
each simulated once with 20 frames and written two ways: with the point cloud (the simulator's
per-point horizontal noise kept) and images only (the cloud rebuilt from the distance image:
each point on its pixel's ray, only the range noise left). Each is perceived from its first 2
and from all 20 frames. Prints, per variant, the median and worst Hausdorff distance (mm) and
IoU of the perceived polygon against the true outline, the perceived error bound (mm), and the
MCAP size (kB, zstd level 19).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
from pathlib import Path

import numpy as np

from cagepipe.geometry.polygon import Polygon
from cagepipe.sensing.capture_reader import read_capture
from cagepipe.sensing.capture_writer import write_capture
from cagepipe.sensing.outline_accuracy import polygon_error
from cagepipe.sensing.perception import perceive
from cagepipe.sensing.sr4000 import default_camera_pose, simulate_capture

sys.path.insert(0, str(Path(__file__).parents[1] / "scripts"))
from make_recordings import placement, shapes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mpeg7", default="../shared/data/mpeg7", type=Path)
    args = parser.parse_args()
    rows: dict[tuple[str, int], list[dict]] = {}
    sizes: dict[str, list[float]] = {"cloud": [], "images": []}
    T = default_camera_pose(target_mm=(300.0, 0.0, 0.0))
    with tempfile.TemporaryDirectory() as tmp:
        for k, (name, (outline, height)) in enumerate(shapes(args.mpeg7).items()):
            pose = placement(k, name)
            capture = simulate_capture(
                outline, pose, height_mm=height, seed=100 + k, n_frames=20, T_base_camera=T
            )
            truth = Polygon(capture.truth.polygon_table_mm)
            for kind in sizes:
                path = Path(tmp) / f"{name}_{kind}.mcap"
                write_capture(path, capture, cloud=kind == "cloud", zstd_level=19)
                sizes[kind].append(path.stat().st_size / 1e3)
                back = read_capture(path)
                for n in (2, 20):
                    result = perceive(dataclasses.replace(back, frames=back.frames[:n]))
                    row = {"name": name, "bound": np.nan, "hausdorff": np.nan, "iou": 0.0}
                    if result.verdict == "target":
                        err = polygon_error(result.polygon, truth)
                        row |= {"hausdorff": err["hausdorff_mm"], "iou": err["iou"]}
                        row["bound"] = result.quality.get("error_bound_mm") or np.nan
                    rows.setdefault((kind, n), []).append(row)
    for (kind, n), rs in rows.items():
        h = np.array([r["hausdorff"] for r in rs])
        iou = np.array([r["iou"] for r in rs])
        b = np.array([r["bound"] for r in rs])
        each = ", ".join(f"{r['name']} {r['hausdorff']:.1f}" for r in rs)
        print(
            f"{kind:6s} {n:2d} frames: Hausdorff median {np.nanmedian(h):5.2f} worst "
            f"{np.nanmax(h):6.2f} mm ({rs[int(np.nanargmax(h))]['name']}), IoU median "
            f"{np.median(iou):.3f} worst {iou.min():.3f}, bound median {np.nanmedian(b):4.2f} mm"
            f"  [{each}]"
        )
    for kind, s in sizes.items():
        mb = sum(s) / 1e3
        print(f"{kind:6s} MCAP, 20 frames: {np.mean(s):.0f} kB per recording, {mb:.1f} MB")


if __name__ == "__main__":
    main()
