"""Does the renderer change change behaviour? E1 in lockstep (same scenario, same seed) with the floor drawn as
geometry over the whole image (``render_floor:=tiled``, session 2's render) and with the default render (painted
floor, cropped to the marker and the arm's moving links), images recorded; every recorded topic compared
message by message (scripts/compare_recordings.py) and the images pixel by pixel.

    .venv/bin/python benchmarks/bench_render_identity.py [--duration 6]   # -> results/render_identity.json
    .venv/bin/python benchmarks/bench_render_identity.py --docs-only      # the sentence in docs/performance.md

Lockstep figures do not depend on the machine's load (the graph waits for each answer).
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RESULT = ROOT / "benchmarks" / "results" / "render_identity.json"
VS_RUN = str(Path(sys.executable).parent / "vs-run")
IMAGES = ("/stereo/left/image_raw", "/stereo/right/image_raw")


def images(mcap: Path, topic: str) -> dict[int, np.ndarray]:
    from mcap_ros2.reader import read_ros2_messages

    out: dict[int, np.ndarray] = {}
    for m in read_ros2_messages(str(mcap), topics=[topic]):
        msg = m.ros_msg
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        out.setdefault(stamp, np.frombuffer(bytes(msg.data), np.uint8).reshape(msg.height, msg.width, 3))
    return out


DOC = ROOT / "docs" / "performance.md"
BLOCK = "bench_render_identity"  # <!-- bench_render_identity:begin --> ... :end -->


def docs_block(doc: dict) -> str:
    from vs_interfaces.provenance import provenance_line

    f = doc["figures"]
    same = sum(1 for t, s in f["topics"].items() if s.startswith("same"))
    img = "; ".join(
        f"{t}: {v['frames_differing']} of {v['frames']} frames differ, at most {v['max_pixels_differing_in_a_frame']} "
        f"pixel(s) in one, {v['pixels_over_1_grey_level_in_all']} pixel(s) by more than 1 grey level in all "
        f"(max {v['max_diff']}; {v.get('of_them_background_vs_floor', '?')} of them white background in one image "
        "and floor in the other: the floor's far edge)"
        for t, v in f["images"].items()
    )
    if f["non_image_topics_identical"]:
        verdict = (
            "every other recorded topic (joint states, estimates, commands, servo status, ...) is identical message "
            "for message over the run: no behaviour change"
        )
    else:
        odd = {t: v for t, v in f["topics"].items() if t not in f["images"] and not v.startswith("same")}
        listed = "; ".join(f"{t}: {re.sub(r'^.*common +', '', v)}" for t, v in sorted(odd.items()))
        arm = ("/arm/joint_velocity_command", "/joint_states")
        moved_alike = all(f["topics"].get(t, "").startswith("same") for t in arm)
        verdict = f"other topics differ too ({listed})" + (
            "; the commands and the joint states are identical message for message: the arm moved alike"
            if moved_alike
            else "; the commands or the joint states differ: the arm did not move alike"
        )
    return (
        f"E1 in lockstep, {f['duration_s']:g} s, session 2's render (`render_floor:=tiled`, whole image) against "
        f"the default (painted floor, cropped): {same} of {len(f['topics'])} recorded topics identical; {img}; "
        f"{verdict} (`.venv/bin/python benchmarks/bench_render_identity.py` -> "
        f"`benchmarks/results/render_identity.json`; {provenance_line(doc)})."
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=6.0, help="sim seconds of E1")
    ap.add_argument("--out", type=Path, default=RESULT)
    ap.add_argument("--docs-only", action="store_true")
    a = ap.parse_args(argv)
    from vs_interfaces.provenance import LoadSampler, read_result, replace_block, write_result

    if a.docs_only:
        replace_block(DOC, BLOCK, docs_block(read_result(a.out)))
        return 0

    with LoadSampler() as load, tempfile.TemporaryDirectory(prefix="vs_render_identity_") as d:
        runs = {}
        for name, sets in (("tiled_whole", ["--set", "nodes.sim.params.render_floor=tiled"]), ("default", [])):
            out = Path(d) / name
            cmd = [VS_RUN, "e1_step", "--quiet", "--out", str(out), "--set", f"duration={a.duration}"]
            subprocess.run([*cmd, "--set", "record.images=all", *sets], check=True)
            runs[name] = out / "run.mcap"
        cmp = subprocess.run(
            [sys.executable, str(ROOT / "scripts" / "compare_recordings.py"), *map(str, runs.values())],
            capture_output=True,
            text=True,
        )
        topics = {}
        for line in cmp.stdout.splitlines():
            parts = line.split()
            if len(parts) >= 2 and parts[0] in ("same", "DIFF", "MISSING"):
                topics[parts[1]] = line.strip()
        pixels = {}
        for topic in IMAGES:
            ia, ib = images(runs["tiled_whole"], topic), images(runs["default"], topic)
            common = sorted(set(ia) & set(ib))
            d_ = [np.abs(ia[k].astype(int) - ib[k].astype(int)).max(axis=2) for k in common]
            # a pixel > 1 grey level off where one image has the white background and the other a grey (floor)
            edge = 0
            for k, x in zip(common, d_):
                for v, u in zip(*np.nonzero(x > 1)):
                    pa, pb = ia[k][v, u], ib[k][v, u]
                    edge += int(any((q == 255).all() for q in (pa, pb)) and all(len(set(q)) == 1 for q in (pa, pb)))
            pixels[topic] = {
                "frames": len(common),
                "frames_differing": sum(int(x.max() > 0) for x in d_),
                "max_diff": int(max(x.max() for x in d_)),
                "max_pixels_differing_in_a_frame": int(max((x > 0).sum() for x in d_)),
                "pixels_over_1_grey_level_in_all": int(sum((x > 1).sum() for x in d_)),
                "of_them_background_vs_floor": edge,
            }
    non_image = {t: s for t, s in topics.items() if t not in IMAGES}
    figures = {
        "duration_s": a.duration,
        "topics": topics,
        "non_image_topics_identical": all(s.startswith("same") for s in non_image.values()) and bool(non_image),
        "images": pixels,
    }
    write_result(a.out, figures, load=load, command=sys.argv)
    print("\n".join(topics.values()))
    print(pixels)
    print(f"every non-image topic identical: {figures['non_image_topics_identical']} -> {a.out}")
    replace_block(DOC, BLOCK, docs_block(read_result(a.out)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
