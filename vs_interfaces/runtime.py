"""The process environment every vs-suite node starts with (no rclpy import).

``prepare_environment()`` is called by each node's ``main()`` before ``rclpy.init``:

* Fast DDS profile: unless ``FASTRTPS_DEFAULT_PROFILES_FILE`` is already set, it points at the suite's
  profile (a 16 MB shared-memory segment plus UDPv4), so that 640x480 images are not fragmented.
  Override: set ``FASTRTPS_DEFAULT_PROFILES_FILE`` to your own XML, or ``VS_FASTDDS_PROFILE=default``
  to keep Fast DDS's built-in transports, or ``VS_FASTDDS_PROFILE=udp`` for the UDP-only profile (nodes in
  different network namespaces or hosts, where shared memory must not be used).
* ``ROS_LOG_DIR``: rclpy needs a log directory; without ``HOME`` or ``ROS_LOG_DIR`` one is made in /tmp.
* Who can reach the graph: unless ``ROS_AUTOMATIC_DISCOVERY_RANGE`` is set, a node discovers (and is
  discovered) on this host only (``LOCALHOST``), also when started by hand. The Fast DDS of the PyPI wheels
  has no DDS-Security: any participant that discovers the graph can publish a joint command. To span hosts,
  opt in on a trusted network only: ``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET`` (multicast discovery on the
  segment) or keep ``LOCALHOST`` and list the other hosts in ``ROS_STATIC_PEERS``, with
  ``VS_FASTDDS_PROFILE=udp`` (docs/RELIABILITY.md). ``ROS_LOCALHOST_ONLY`` (deprecated) is honoured when set.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Mapping
from importlib import resources

PROFILES = {"shm": "fastdds_profile.xml", "udp": "fastdds_profile_udp.xml"}


def profile_path(kind: str = "shm") -> str:
    """Absolute path of one of the suite's shipped Fast DDS profiles."""
    try:
        name = PROFILES[kind]
    except KeyError:
        raise ValueError(f"unknown Fast DDS profile {kind!r}; expected one of {sorted(PROFILES)}") from None
    return str(resources.files("vs_interfaces").joinpath(name))


def dds_environment(env: Mapping[str, str] | None = None) -> dict[str, str]:
    """Return a copy of ``env`` (default ``os.environ``) with the suite's DDS settings filled in."""
    out = dict(os.environ if env is None else env)
    choice = out.get("VS_FASTDDS_PROFILE", "shm")
    if "FASTRTPS_DEFAULT_PROFILES_FILE" not in out and choice != "default":
        out["FASTRTPS_DEFAULT_PROFILES_FILE"] = profile_path(choice)
    out.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    if "ROS_LOCALHOST_ONLY" not in out:
        out.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")  # opt in to a network explicitly
    if "ROS_LOG_DIR" not in out and not out.get("HOME"):
        out["ROS_LOG_DIR"] = tempfile.mkdtemp(prefix="vs_ros_log_")
    return out


def prepare_environment() -> None:
    """Apply ``dds_environment()`` to this process (call before ``rclpy.init``)."""
    os.environ.update(dds_environment())
