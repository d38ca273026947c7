"""Save the stereo pair the simulator renders at a start pose as PNG files (no ROS).

    python -m vs_sim.snapshot [--out docs/images] [--prefix e1_start] [--c-psi-m x y z e1 e2 e3]
                              [--width 320 --height 240]

Frame 0 of a ``Simulator`` with the arm at q_e0 (ʷT_E0, Eq. 15) and the marker placed so that ᶜψ_M(0) is
the given pose (default: E1's start); prints what it wrote and where each ball centre projects.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np

from vs_interfaces.contract import MARKER_BALLS
from vs_interfaces.paper import E1_START_C_PSI_M

from .core import SimConfig, Simulator, marker_pose_from_start


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="docs/images")
    ap.add_argument("--prefix", default="e1_start")
    ap.add_argument("--c-psi-m", type=float, nargs=6, default=list(E1_START_C_PSI_M))
    ap.add_argument("--width", type=int, default=320)
    ap.add_argument("--height", type=int, default=240)
    a = ap.parse_args(argv)
    sim = Simulator(SimConfig(width=a.width, height=a.height))
    try:
        sim.set_marker_pose(marker_pose_from_start(a.c_psi_m))
        f = sim.render_frame()
        out = Path(a.out)
        out.mkdir(parents=True, exist_ok=True)
        for side, img in (("left", f.left), ("right", f.right)):
            path = out / f"{a.prefix}_{side}.png"
            cv2.imwrite(str(path), np.ascontiguousarray(img[:, :, ::-1]))  # rgb8 -> OpenCV's BGR
            print(f"wrote {path} ({img.shape[1]}x{img.shape[0]})")
        for name, m_p in MARKER_BALLS.items():
            uv_l, uv_r = sim.rig.project(f.c_T_m.act(m_p))
            print(
                f"{name:5s} ball: left ({uv_l[0]:6.1f}, {uv_l[1]:6.1f}) px, right ({uv_r[0]:6.1f}, {uv_r[1]:6.1f}) px, "
                f"disparity {uv_l[0] - uv_r[0]:5.1f} px"
            )
    finally:
        sim.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
