"""`cagepipe capture simulate`: SR4000 captures from the simulator."""

from __future__ import annotations

import argparse

from cagepipe.cli.args import POSITIVE, number, seed, triple_float
from cagepipe.geometry.polygon import read_polygon
from cagepipe.sensing import capture_writer, sr4000

MM = number(0, lo_open=True, unit="mm")


def run_capture(args: argparse.Namespace) -> int:
    """`cagepipe capture simulate`: a simulated SR4000 capture of an extruded polygon."""
    outline = read_polygon(args.polygon)
    target = args.camera_target or (args.pose[0], args.pose[1], 0.0)
    T = sr4000.default_camera_pose(target_mm=target, height_mm=args.camera_height)
    capture = sr4000.simulate_capture(
        outline,
        args.pose,
        height_mm=args.height,
        seed=args.seed,
        n_frames=args.frames,
        noise=sr4000.NoiseModel(scale=args.noise_scale),
        T_base_camera=T,
        rate_hz=args.rate,
        name=args.name or args.out.rsplit("/", 1)[-1].removesuffix(".mcap"),
    )
    capture_writer.write_capture(
        args.out,
        capture,
        encoding=args.encoding,
        cloud=not args.images_only,
        zstd_level=args.zstd_level,
    )
    return 0


def _add_capture(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("capture", help="SR4000 captures (MCAP)")
    kinds = p.add_subparsers(dest="action", required=True, metavar="ACTION")
    sim = kinds.add_parser("simulate", help="simulate an SR4000 capture of an extruded polygon")
    sim.add_argument(
        "--polygon", required=True, metavar="P.json", help="object outline in its own frame, mm"
    )
    sim.add_argument(
        "--pose",
        type=triple_float,
        default=(300.0, 0.0, 0.0),
        metavar="X,Y,TH",
        help="placement on the table: mm, mm, rad (default 300,0,0)",
    )
    sim.add_argument(
        "--height", type=MM, default=30.0, metavar="MM", help="extrusion height (default 30)"
    )
    sim.add_argument(
        "--camera-height",
        type=MM,
        default=800.0,
        metavar="MM",
        help="camera height above the plate (default 800)",
    )
    sim.add_argument(
        "--camera-target",
        type=triple_float,
        default=None,
        metavar="X,Y,Z",
        help="point the camera looks at, table frame mm (default: the object's x, y on the plate)",
    )
    sim.add_argument("--frames", type=POSITIVE, default=3, help="number of frames (default 3)")
    sim.add_argument(
        "--rate",
        type=number(0, lo_open=True, unit="Hz"),
        default=20.0,
        metavar="HZ",
        help="frame rate (default 20)",
    )
    sim.add_argument("--seed", type=seed, default=0, help="seed (default 0)")
    sim.add_argument(
        "--noise-scale",
        type=number(0),
        default=1.0,
        help="multiplies the SR4000 error sizes (default 1)",
    )
    sim.add_argument(
        "--encoding",
        choices=capture_writer.ENCODINGS,
        default="ros2",
        help="message encoding (default ros2)",
    )
    sim.add_argument(
        "--images-only",
        action="store_true",
        help="write the driver's images, camera info and tf but no point cloud (a third of "
        "the size; the reader rebuilds the cloud from the distance image)",
    )
    sim.add_argument(
        "--zstd-level",
        type=number(1, 22, integral=True),
        default=None,
        metavar="N",
        help="zstd level of the MCAP chunks, 1..22 (default: the mcap library's, 3)",
    )
    sim.add_argument("--name", default="", help="shape name stored with the ground truth")
    sim.add_argument("--out", required=True, metavar="C.mcap", help="C.mcap, or C.bag for ROS 1")
    p.set_defaults(handler=run_capture)
