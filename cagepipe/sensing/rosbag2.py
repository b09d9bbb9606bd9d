"""SR4000 captures as rosbag2 directories with MCAP storage, written by rosbags (as
`ros2 bag record -s mcap` of the ROS 2 `swissranger_camera` driver makes them).

A second, third-party writer beside `capture_writer`: rosbags serialises the messages (CDR,
its own ROS 2 Humble type store and message definitions) and writes the MCAP container and
`metadata.yaml`, so `capture_reader` is checked against files it did not write. The messages'
values are `capture_messages`'; metres at this boundary. rosbag2 has no MCAP metadata
records, so the ground truth is not written.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from cagepipe.errors import OutputError
from cagepipe.sensing.capture_messages import Topics, ros_messages
from cagepipe.sensing.rosbag1 import MSGTYPES, build
from cagepipe.sensing.sr4000 import Capture


def write_rosbag2(
    path: str | Path, capture: Capture, *, topics: Topics | None = None, cloud: bool = True
) -> None:
    """Write `capture` as a rosbag2 directory `path` (one zstd-compressed `.mcap` inside and
    `metadata.yaml`). A failed write leaves no directory behind.

    Raises
    ------
    OutputError
        `path` exists already (rosbag2 directories are not overwritten).
    """
    path = Path(path)
    if path.exists():
        raise OutputError(f"{path}: exists already; a rosbag2 directory is not overwritten")
    topics = topics or Topics()
    store = get_typestore(Stores.ROS2_HUMBLE)
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    try:
        with writer:
            connections = {}
            for kind, key, t_ns, value in ros_messages(capture, 2, cloud):
                topic, msgtype = getattr(topics, key), MSGTYPES[kind]
                if topic not in connections:
                    connections[topic] = writer.add_connection(topic, msgtype, typestore=store)
                message = build(store, msgtype, value)
                writer.write(connections[topic], t_ns, store.serialize_cdr(message, msgtype))
    except BaseException:
        shutil.rmtree(path, ignore_errors=True)
        raise
