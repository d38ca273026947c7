"""The reproduction's plots (vs_analysis.results_plots) on synthetic results: E2 from results.json alone, E1 and E3
from a tiny MCAP of the ground-truth and goal topics they read (written here with mcap_ros2's writer, no ROS
graph); a plot whose data are absent is skipped (None), and make_all reports what it made. Matplotlib's Agg
backend (results_plots selects it)."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib
import numpy as np
import pinocchio as pin
import pytest

from vs_analysis import results_plots as rp
from vs_analysis import runs as rn
from vs_analysis.results_doc import complete
from vs_interfaces.contract import TOPICS, W_T_E0
from vs_interfaces.mcap_core import ros2msg_definition

matplotlib.use("Agg")

POSE = "geometry_msgs/msg/PoseStamped"


def _pose_msg(stamp_ns: int, T: pin.SE3) -> dict:
    q = pin.Quaternion(T.rotation)
    p = T.translation
    return {
        "header": {"stamp": {"sec": stamp_ns // 1_000_000_000, "nanosec": stamp_ns % 1_000_000_000}, "frame_id": "w"},
        "pose": {
            "position": {"x": float(p[0]), "y": float(p[1]), "z": float(p[2])},
            "orientation": {"x": float(q.x), "y": float(q.y), "z": float(q.z), "w": float(q.w)},
        },
    }


def write_mcap(path: Path, frames: int = 20, dt_ns: int = 33_333_333) -> Path:
    """A few frames of the topics the E1 and E3 plots read: the true hand (ʷT_C) approaching its goal, the true
    marker (ʷT_M) turning about z_W, and the servo's active goal (ᶜᵈT_M)."""
    from mcap_ros2.writer import Writer

    schema_text = ros2msg_definition(POSE)
    e0 = pin.SE3(np.asarray(W_T_E0)[:3, :3], np.asarray(W_T_E0)[:3, 3])
    cd_T_m = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.5]))
    with open(path, "wb") as f:
        w = Writer(f)
        schema = w.register_msgdef(POSE, schema_text)
        for i in range(frames):
            s = 1_000_000_000 + i * dt_ns
            yaw = math.radians(2.0 * i)
            w_T_m = pin.SE3(pin.utils.rpyToMatrix(0.0, 0.0, yaw), np.zeros(3)) * e0 * cd_T_m  # turning about z_W
            w_T_cd = w_T_m * cd_T_m.inverse()
            w_T_c = w_T_cd * pin.SE3(np.eye(3), np.array([0.05 * (1 - i / frames), 0.0, 0.0]))
            for topic, T in ((TOPICS.gt_w_T_c, w_T_c), (TOPICS.gt_w_T_m, w_T_m), (TOPICS.servo_active_goal, cd_T_m)):
                w.write_message(topic, schema, _pose_msg(s, T), log_time=s, publish_time=s)
        w.finish()
    return path


def _run(preset: str, key: str, variant: str, seed: int, mcap: Path | None) -> dict:
    k = 0.01 * seed + (0.3 if preset == "paper" else 0.0)
    return {
        "preset": preset,
        "key": key,
        "variant": variant,
        "seed": seed,
        "name": f"{preset}/{key}-{variant}-seed{seed}",
        "run": {"git_commit": "a" * 40, "duration": "20.0"},
        "fitness_mean": 0.85 - k,
        "hand_error": {"rms_whole": {c: 2.0 + 100 * k for c in ("x", "y", "z", "eps1", "eps2", "eps3")}},
        "settling": {"position_s": 5.0, "orientation_s": 4.0},
        "tracking_lag_s": {"x": 0.5},
        "estimates": {"invalid_fraction": 0.1},
        "wall_s": 40.0,
        "exit_code": 0,
        "mcap": str(mcap) if mcap else str(Path("/nonexistent") / f"{key}-{variant}-{seed}.mcap"),
    }


def _results(mcap: Path | None, keys=("e1", *rn.E2_KEYS, "e3")) -> dict:
    runs = [
        _run(p, key, v, seed, mcap)
        for p, variants in (("paper", ("no_mff", "mff")), ("suite", ("no_mff", "mff", "mff_ff")))
        for key in keys
        for v in variants
        for seed in (1, 2)
    ]
    return {"runs": runs, "jobs": 1, "expected_commit": "a" * 40}


def _png(path: Path | str | None) -> Path:
    assert path is not None
    p = Path(path)
    assert p.is_file() and p.stat().st_size > 1000 and p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    return p


@pytest.fixture(scope="module")
def mcap(tmp_path_factory) -> Path:
    return write_mcap(tmp_path_factory.mktemp("mcap") / "run.mcap")


def test_the_synthetic_mcap_reads_as_a_run(mcap):
    from vs_analysis.history import load_recording
    from vs_analysis.metrics import hand_pose_error

    h = hand_pose_error(load_recording(mcap))
    assert len(h) == 20 and h.e0_psi_d.shape == (20, 6)
    assert np.linalg.norm(h.e0_dpsi[-1, :3]) == pytest.approx(0.0025, abs=1e-6)  # the hand 2.5 mm off its goal
    assert np.linalg.norm(h.e0_dpsi[-1, 3:]) == pytest.approx(0.0, abs=1e-6)


def test_make_all_draws_every_plot_from_the_results_and_their_mcaps(mcap, tmp_path):
    made = rp.make_all(_results(mcap), tmp_path / "plots")
    assert set(made) == {"e1_hand_pose.png", "e2_table3.png", "e3_turn.png"}
    for name, path in made.items():
        assert Path(path).parent == tmp_path / "plots", name
        _png(path)


def test_without_mcaps_the_mcap_plots_are_skipped_and_e2_is_drawn(tmp_path, capsys):
    made = rp.make_all(_results(None), tmp_path)
    assert made["e1_hand_pose.png"] is None and made["e3_turn.png"] is None
    _png(made["e2_table3.png"])
    assert not (tmp_path / "e1_hand_pose.png").exists() and not (tmp_path / "e3_turn.png").exists()
    assert "e1_hand_pose.png: not made" in capsys.readouterr().out


def test_each_plot_returns_none_without_its_data(mcap, tmp_path):
    e1_only = _results(mcap, keys=("e1",))
    completed = complete(e1_only)
    assert rp.plot_e2(completed, tmp_path / "e2.png") is None  # no E2 runs
    assert rp.plot_e3(e1_only, completed, tmp_path / "e3.png") is None  # no E3 runs
    _png(rp.plot_e1(e1_only, tmp_path / "e1.png"))
    none = {"runs": [], "jobs": 1}
    assert rp.plot_e1(none, tmp_path / "x.png") is None and rp.plot_e3(none, complete(none), tmp_path / "y.png") is None
    assert not (tmp_path / "e2.png").exists() and not (tmp_path / "x.png").exists()


@pytest.fixture
def saved():
    """{"fig": the last matplotlib Figure saved}: the plot functions save and close their figure; this keeps it."""
    seen: dict = {}
    real_savefig = matplotlib.figure.Figure.savefig

    def savefig(fig, *a, **kw):
        seen["fig"] = fig
        return real_savefig(fig, *a, **kw)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(matplotlib.figure.Figure, "savefig", savefig)
        yield seen


def test_e2_plot_shows_every_bar_and_tells_the_sources_apart(tmp_path, saved):
    """The F̄ axis reaches below the lowest bar (the paper preset's F̄ is far below the paper's), and each
    (source, variant) pair has its own bar style and a legend entry naming the preset."""
    completed = complete(_results(None, keys=rn.E2_KEYS))
    _png(rp.plot_e2(completed, tmp_path / "e2.png"))
    ax = saved["fig"].axes[0]
    lows = [b.get_y() + b.get_height() for b in ax.patches if b.get_height() == b.get_height()]
    assert ax.get_ylim()[0] <= min(lows) and ax.get_ylim()[1] == 1.0
    styles = {}
    for container in ax.containers:
        if hasattr(container, "patches") and container.patches:
            b = container.patches[0]
            styles[container.get_label()] = (tuple(b.get_facecolor()), b.get_hatch())
    labels = list(styles)
    assert "ours, preset paper, no MFF" in labels and "ours, preset suite, no MFF" in labels
    assert any(lb.startswith(rn.PAPER_ROW) for lb in labels)
    assert len(set(styles.values())) == len(styles)  # every (source, variant) looks different


def test_fbar_axis_starts_below_the_lowest_bar():
    assert rp.fbar_ylim([(0.36, 0.3), (0.9, 0.0)]) == (0.0, 1.0)
    assert rp.fbar_ylim([(0.59, 0.0), (0.9, 0.01)]) == (0.5, 1.0)
    lo, hi = rp.fbar_ylim([(0.84, 0.002), (0.86, 0.002)])
    assert lo == 0.7 and hi == 1.0
    assert rp.fbar_ylim([(math.nan, 0.0)]) == (0.0, 1.0)


def test_e1_plot_draws_the_goal_for_position_and_orientation(mcap, tmp_path, saved):
    _png(rp.plot_e1(_results(mcap, keys=("e1",)), tmp_path / "e1.png"))
    pos, eps = saved["fig"].axes[0], saved["fig"].axes[1]
    for ax in (pos, eps):
        assert any(line.get_linestyle() == ":" and line.get_color() == "grey" for line in ax.lines)
