"""Write docs/foxglove-layout.json: a Foxglove layout for a vs-run recording or the live vs-foxglove server.

Built with foxglove-sdk's own layout types (``foxglove.layouts``), so the file has the structure the Foxglove app
loads (Layouts -> Import). Panels: a 3D panel (TF, the PA-10 from /robot_description, the mobile robot, the
recogniser's markers and the camera frustums, fixed frame ``world``), the two camera images with the
recogniser's debug images (model overlay), plots of the servo's pose error and of the best fitness, and the
diagnostics summary.

    .venv/bin/python scripts/make_foxglove_layout.py [--out docs/foxglove-layout.json]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import foxglove.layouts as fl

from vs_interfaces.contract import FRAME_CAMERA, FRAME_WORLD, TOPICS


def layout() -> fl.Layout:
    three_d = fl.ThreeDeePanel(
        title="scene (TF, robots, estimate, GA population)",
        config=fl.ThreeDeeConfig(
            fixed_frame=FRAME_WORLD,
            follow_tf=FRAME_WORLD,
            topics={
                TOPICS.recognition_markers: fl.BaseRendererRosMarkerTopicSettings(visible=True),
                TOPICS.camera_frustums: fl.BaseRendererRosMarkerTopicSettings(visible=True),
            },
            layers={
                "pa10": fl.BaseRendererUrdfLayerSettings(source_type="topic", topic=TOPICS.robot_description),
                "mobile": fl.BaseRendererUrdfLayerSettings(source_type="topic", topic=TOPICS.mobile_robot_description),
                "grid": fl.BaseRendererGridLayerSettings(frame_id=FRAME_WORLD),
            },
        ),
    )

    def image(title, topic, info):
        return fl.ImagePanel(
            title=title, config=fl.ImageConfig(image_mode=fl.ImageModeConfig(image_topic=topic, calibration_topic=info))
        )

    def plot(title, values):
        return fl.PlotPanel(
            title=title,
            config=fl.PlotConfig(paths=[fl.PlotSeries(value=v, timestamp_method="headerStamp") for v in values]),
        )

    err = [f"{TOPICS.servo_status}.position_error.{a}" for a in "xyz"]
    images = fl.SplitContainer(
        direction="column",
        items=[
            fl.SplitItem(content=image("left camera", TOPICS.left_image, TOPICS.left_info)),
            fl.SplitItem(content=image("right camera", TOPICS.right_image, TOPICS.right_info)),
            fl.SplitItem(content=image("model in the left image", TOPICS.recognition_debug, TOPICS.left_info)),
            fl.SplitItem(content=image("model in the right image", TOPICS.recognition_debug_right, TOPICS.right_info)),
        ],
    )
    plots = fl.SplitContainer(
        direction="column",
        items=[
            fl.SplitItem(content=plot("servo pose error [m] (Eq. 6)", err)),
            fl.SplitItem(content=plot("best fitness F", [f"{TOPICS.pose_estimate}.fitness"])),
            fl.SplitItem(content=fl.DiagnosticsSummaryPanel(title="diagnostics")),
        ],
    )
    return fl.Layout(
        content=fl.SplitContainer(
            direction="row",
            items=[
                fl.SplitItem(proportion=2, content=three_d),
                fl.SplitItem(proportion=1, content=images),
                fl.SplitItem(proportion=1, content=plots),
            ],
        )
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--out", type=Path, default=Path(__file__).resolve().parent.parent / "docs" / "foxglove-layout.json"
    )
    a = ap.parse_args()
    text = json.dumps(json.loads(layout().to_json()), indent=1) + "\n"
    a.out.write_text(text)
    print(f"wrote {a.out} ({len(text)} bytes; camera frame {FRAME_CAMERA!r} children: the estimate and the markers)")


if __name__ == "__main__":
    main()
