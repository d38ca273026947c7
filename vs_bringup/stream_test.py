"""Publish a synthetic stereo image stream (two rgb8 topics) at a fixed rate, for DDS transport checks
and benchmarks: ``python -m vs_bringup.stream_test --size 640x480 --rate 30 --count 90``.

Each image's ``header.frame_id`` carries its sequence number so a subscriber can count losses. The
publisher waits until ``--wait-subscribers`` readers are matched on both topics before streaming.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from vs_interfaces.runtime import prepare_environment


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--size", default="640x480")
    ap.add_argument("--rate", type=float, default=30.0)
    ap.add_argument("--count", type=int, default=90)
    ap.add_argument("--topics", default="/stream/left,/stream/right")
    ap.add_argument("--wait-subscribers", type=int, default=1)
    a = ap.parse_args(argv)
    w, h = (int(v) for v in a.size.split("x"))
    prepare_environment()
    import rclpy
    from sensor_msgs.msg import Image

    from vs_interfaces.contract import qos
    from vs_interfaces.conversions import ndarray_to_image, ns_to_stamp

    rclpy.init()
    node = rclpy.create_node("vs_stream_test")
    pubs = [node.create_publisher(Image, t, qos("sensor")) for t in a.topics.split(",")]
    try:
        end = time.monotonic() + 60.0
        while any(p.get_subscription_count() < a.wait_subscribers for p in pubs):
            if time.monotonic() > end:
                print("no subscriber matched within 60 s", file=sys.stderr)
                return 1
            rclpy.spin_once(node, timeout_sec=0.05)
        rng = np.random.default_rng(0)
        base = rng.integers(0, 255, size=(h, w, 3), dtype=np.uint8)
        t0 = time.monotonic()
        for i in range(a.count):
            for p in pubs:
                msg = ndarray_to_image(base, ns_to_stamp(i * 33_333_333), str(i))
                p.publish(msg)
            next_t = t0 + (i + 1) / a.rate
            while (dt := next_t - time.monotonic()) > 0:
                rclpy.spin_once(node, timeout_sec=dt)
        time.sleep(1.0)  # let the last samples drain before the participant goes away
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
