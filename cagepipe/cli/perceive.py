"""`cagepipe perceive`: capture to calibrated polygon."""

from __future__ import annotations

import argparse
import json

from cagepipe import viz
from cagepipe.cli.args import add_options_argument
from cagepipe.errors import CaptureError
from cagepipe.options import from_section, section_from_json
from cagepipe.sensing.capture_messages import Topics
from cagepipe.sensing.capture_reader import read_capture
from cagepipe.sensing.perception import perceive
from cagepipe.sensing.perception_options import PerceptionOptions
from cagepipe.sensing.polygon_file import write_polygon_file

_PRINTED = ("polygon_area_mm2", "plane_rms_mm", "outline_method", "error_bound_mm")


def run_perceive(args: argparse.Namespace) -> int:
    """`cagepipe perceive`: the target polygon of a capture, in the arm base frame."""
    topics = Topics(pointcloud=args.topic) if args.topic else Topics()
    capture = read_capture(
        args.capture,
        topics=topics,
        calibration=args.calibration,
        cloud_topic_required=args.topic is not None,
    )
    options = from_section(
        PerceptionOptions,
        section_from_json(args.options, name="capture"),
        name="capture",
        target=args.target,
        simplify_tolerance_mm=args.simplify_tolerance,
        max_diameter_mm=args.max_diameter,
        plate_z_mm=args.plate_z,
        refine_outline=True if args.refine else None,
    )
    result = perceive(capture, options=options)
    if args.rerun:
        with viz.recording(args.rerun, capture.name, viz.capture_blueprint()) as rec:
            viz.log_camera(rec, capture.camera, capture.T_base_camera)
            for frame, seen in zip(capture.frames, result.frames, strict=True):
                viz.log_capture_frame(rec, frame, seen)
            viz.log_perceived(rec, result, capture.frames[-1].t_ns)
    if result.verdict != "target":
        raise CaptureError(f"{args.capture}: no target: {result.reason}")
    write_polygon_file(
        args.out, result.to_json(capture=capture.name, base_frame=capture.base_frame)
    )
    print(
        json.dumps(
            {
                "capture": capture.name,
                "n_vertices": len(result.polygon.vertices_mm),
                **{k: result.quality.get(k) for k in _PRINTED},
            }
        )
    )
    return 0


def _add_perceive(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("perceive", help="target polygon of an SR4000 capture (arm base frame)")
    p.add_argument(
        "--capture",
        required=True,
        metavar="C.mcap",
        help="MCAP file (ROS 2, ROS 1 or foxglove), rosbag2 directory, or ROS 1 .bag",
    )
    p.add_argument("--out", required=True, metavar="POLYGON.json")
    p.add_argument(
        "--topic",
        default=None,
        metavar="T",
        help=f"point-cloud topic (default {Topics().pointcloud})",
    )
    p.add_argument(
        "--calibration",
        default=None,
        metavar="FILE",
        help="camera extrinsics (YAML) instead of the capture's /tf_static",
    )
    d = PerceptionOptions()
    add_options_argument(p)
    p.add_argument(
        "--target",
        type=int,
        default=None,
        metavar="K",
        help=f"take the (K+1)-th largest cluster (default {d.target}: the largest)",
    )
    p.add_argument(
        "--simplify-tolerance",
        type=float,
        default=None,
        metavar="MM",
        help=f"polygon simplification tolerance (default {d.simplify_tolerance_mm:g})",
    )
    p.add_argument(
        "--max-diameter",
        type=float,
        default=None,
        metavar="MM",
        help=f"widest target the hand can cage (default {d.max_diameter_mm:g})",
    )
    p.add_argument(
        "--plate-z",
        type=float,
        default=None,
        metavar="MM",
        help=f"plate height in the arm base frame (default {d.plate_z_mm:g})",
    )
    p.add_argument(
        "--refine",
        action="store_true",
        help="refine the outline with the SR4000's forward model (config capture.refine_outline)",
    )
    p.add_argument("--rerun", default=None, metavar="R.rrd", help="write a Rerun log here")
    p.set_defaults(handler=run_perceive)
