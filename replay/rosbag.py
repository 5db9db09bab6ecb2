"""A replayed profile as ROS 2 ``geometry_msgs/msg/Twist`` messages in a rosbag2 (``rosbags``).

One message per profile sample on ``topic`` (default ``/cmd_vel``): ``linear.x`` the replayed
speed (m/s), ``angular.z`` the yaw rate (rad/s, 0 unless given), stamped ``start_ns + t * 1e9``.
The bag is rosbag2 version 8 with the sqlite3 storage plugin, readable by ``ros2 bag play`` on
Humble and later. All of ``rosbags`` is behind this module.
"""

from __future__ import annotations

__all__ = ["TWIST", "read_twist_bag", "write_twist_bag"]

from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from ontology.errors import InputError
from replay.errors import ReplayError
from replay.replay import ReplayedProfile

TWIST = "geometry_msgs/msg/Twist"


def _typestore() -> Any:
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_HUMBLE)


def write_twist_bag(
    profile: ReplayedProfile,
    path: str | Path,
    *,
    topic: str = "/cmd_vel",
    yaw_rate: npt.NDArray[np.float64] | None = None,
    start_ns: int = 0,
) -> Path:
    """Write ``profile`` to a new rosbag2 directory ``path``.

    Raises
    ------
    InputError
        When ``path`` exists already (rosbag2 never overwrites) or ``yaw_rate`` has the wrong
        length.
    ReplayError
        When ``rosbags`` cannot write the bag.
    """
    from rosbags.rosbag2 import Writer, WriterError

    p = Path(path)
    if p.exists():
        raise InputError("exists already: a rosbag2 is a new directory", source=str(p))
    if yaw_rate is not None and len(yaw_rate) != len(profile.v):
        raise InputError(
            f"yaw rate has {len(yaw_rate)} samples, the profile {len(profile.v)}", source="yaw"
        )
    store = _typestore()
    twist = store.types[TWIST]
    vector3 = store.types["geometry_msgs/msg/Vector3"]
    try:
        with Writer(p, version=8) as writer:
            conn = writer.add_connection(topic, TWIST, typestore=store)
            for k, (t, v) in enumerate(zip(profile.t, profile.v, strict=True)):
                w = float(yaw_rate[k]) if yaw_rate is not None else 0.0
                msg = twist(linear=vector3(float(v), 0.0, 0.0), angular=vector3(0.0, 0.0, w))
                stamp = start_ns + round(float(t) * 1e9)
                writer.write(conn, stamp, store.serialize_cdr(msg, TWIST))
    except WriterError as exc:
        raise ReplayError(f"cannot write the rosbag2 {p}: {exc}") from exc
    return p


def read_twist_bag(
    path: str | Path, *, topic: str = "/cmd_vel"
) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Timestamps (ns), ``linear.x`` and ``angular.z`` of the Twist messages on ``topic``.

    Raises
    ------
    InputError
        When ``path`` is not a readable rosbag2.
    """
    from rosbags.rosbag2 import Reader, ReaderError

    store = _typestore()
    stamps: list[int] = []
    linear: list[float] = []
    angular: list[float] = []
    try:
        with Reader(Path(path)) as reader:
            conns = [c for c in reader.connections if c.topic == topic and c.msgtype == TWIST]
            # no connection: nothing to read (an empty list would mean all of them)
            for conn, stamp, raw in reader.messages(connections=conns) if conns else ():
                msg = store.deserialize_cdr(raw, conn.msgtype)
                stamps.append(int(stamp))
                linear.append(float(msg.linear.x))
                angular.append(float(msg.angular.z))
    except (ReaderError, FileNotFoundError) as exc:
        raise InputError(f"not a readable rosbag2: {exc}", source=str(path)) from exc
    return (
        np.array(stamps, dtype=np.int64),
        np.array(linear, dtype=np.float64),
        np.array(angular, dtype=np.float64),
    )
