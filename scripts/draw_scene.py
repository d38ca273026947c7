"""Draw what a 3D panel shows for one frame of a vs-run recording, from the MCAP alone, with matplotlib.

Everything comes from the recorded topics: the TF tree (/tf, /tf_static) composed to world for the PA-10's links
(drawn as the chain base_link → … → camera), the camera frustums (/stereo/frustums, in the optical frames), the
recogniser's markers (/recognition/markers, in camera: the model at the estimate, the GA population coloured by
fitness, the elite) and the true marker (/tf world → marker_true, drawn as three rings). This is not a Foxglove
screenshot (there is no Foxglove app on this machine); it shows the same data in the same frames.

    .venv/bin/python scripts/draw_scene.py runs/e1/run.mcap --frame 30 --out docs/images/scene_from_mcap.png
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pinocchio as pin

from vs_interfaces.contract import MARKER_BALLS, TOPICS
from vs_testing.harness import read_mcap_messages

CHAIN = ["base_link", "link1", "link2", "link3", "link4", "link5", "link6", "link7", "flange", "camera"]


def _T(ts) -> pin.SE3:
    t, q = ts.transform.translation, ts.transform.rotation
    return pin.XYZQUATToSE3(np.array([t.x, t.y, t.z, q.x, q.y, q.z, q.w]))


def _ns(s) -> int:
    return s.sec * 1_000_000_000 + s.nanosec


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("mcap", type=Path)
    ap.add_argument("--frame", type=int, default=30, help="index of the marker array (frame) to draw")
    ap.add_argument("--out", type=Path, default=Path("docs/images/scene_from_mcap.png"))
    a = ap.parse_args()
    msgs = read_mcap_messages(a.mcap)
    static = {t.child_frame_id: (t.header.frame_id, _T(t)) for m in msgs[TOPICS.tf_static] for t in m.transforms}
    arrays = msgs[TOPICS.recognition_markers]
    arr = arrays[min(a.frame, len(arrays) - 1)]
    stamp = _ns(arr.markers[0].header.stamp)
    dyn = {
        t.child_frame_id: (t.header.frame_id, _T(t))
        for m in msgs[TOPICS.tf]
        for t in m.transforms
        if _ns(t.header.stamp) == stamp
    }

    def w_T(frame: str) -> pin.SE3:
        T = pin.SE3.Identity()
        while frame != "world":
            parent, T_pc = dyn.get(frame) or static[frame]
            T, frame = T_pc * T, parent
        return T

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(8, 7))
    ax = fig.add_subplot(111, projection="3d")
    arm = np.array([w_T(f).translation for f in CHAIN])
    ax.plot(arm[:, 0], arm[:, 1], arm[:, 2], "-o", color="0.35", lw=4, ms=4, label="PA-10 links (TF)")
    for m in msgs[TOPICS.camera_frustums][0].markers:
        T = w_T(m.header.frame_id)
        p = np.array([T.act(np.array([q.x, q.y, q.z])) for q in m.points])
        for i in range(0, len(p), 2):
            ax.plot(*p[i : i + 2].T, color=(m.color.r, m.color.g, m.color.b), lw=0.8)
    w_T_c = w_T("camera")
    by_ns = {m.ns: m for m in arr.markers}
    pop = by_ns["population"]
    pp = np.array([w_T_c.act(np.array([q.x, q.y, q.z])) for q in pop.points])
    ax.scatter(*pp.T, c=[(c.r, c.g, c.b) for c in pop.colors], s=6, label="GA population (blue F=0 … red F=1)")
    model = by_ns["model"]
    mp = np.array([w_T_c.act(np.array([q.x, q.y, q.z])) for q in model.points])
    ax.scatter(*mp.T, c=[(c.r, c.g, c.b) for c in model.colors], s=120, edgecolors="k", label="model at the estimate")
    if "marker_true" in dyn:
        w_T_m = w_T("marker_true")
        tp = np.array([w_T_m.act(MARKER_BALLS[k]) for k in ("red", "green", "blue")])
        ax.scatter(*tp.T, s=260, facecolors="none", edgecolors=["r", "g", "b"], label="true marker (marker_true)")
    ax.set_xlabel("x_W [m]")
    ax.set_ylabel("y_W [m]")
    ax.set_zlabel("z_W [m]")
    ax.set_box_aspect((1, 1, 1))
    lo, hi = np.min(np.vstack([arm, mp]), axis=0) - 0.2, np.max(np.vstack([arm, mp]), axis=0) + 0.2
    c, r = (lo + hi) / 2, np.max(hi - lo) / 2
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_zlim(max(0.0, c[2] - r), c[2] + r)
    ax.view_init(elev=18, azim=-120)
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(
        f"{a.mcap.name}, frame at t = {stamp * 1e-9:.3f} s: drawn from /tf, /tf_static, /recognition/markers, "
        "/stereo/frustums",
        fontsize=8,
    )
    a.out.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
