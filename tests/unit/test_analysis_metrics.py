"""vs_analysis on synthetic MCAP files written by the test with known errors."""

import numpy as np
import pytest
from mcap_setup import FRAME_NS, N, known_error, write_synthetic

from vs_analysis import MissingTopicError, compute_figures, load_recording, rms, settling_time
from vs_analysis.metrics import overshoot
from vs_interfaces.contract import TOPICS


def test_a_frame_published_again_counts_once(tmp_path):
    """Frame 0 re-published at start-up (and answered again) leaves the figures as they are without it: each
    per-frame topic keeps the first message of a stamp, ``repeats`` counts the others."""
    plain = compute_figures(load_recording(write_synthetic(tmp_path / "plain.mcap")))
    rec = load_recording(write_synthetic(tmp_path / "again.mcap", repeat_first=3))
    assert rec.repeats == {t: 3 for t in (TOPICS.gt_w_T_c, TOPICS.gt_w_T_m, TOPICS.servo_active_goal,
                                          TOPICS.pose_estimate, TOPICS.gt_c_T_m)}  # fmt: skip
    assert len(rec.stream(TOPICS.pose_estimate)) == N
    assert {**compute_figures(rec), "file": None} == {**plain, "file": None}


def test_rms_and_settling_primitives():
    np.testing.assert_allclose(rms(np.array([[3.0, -4.0], [-3.0, 4.0]])), [3.0, 4.0])
    t = np.arange(10.0)
    e = np.array([9, 9, 1, 9, 1, 1, 1, 1, 1, 1.0])
    assert settling_time(t, e, [2.0]) == 4.0
    assert settling_time(t, np.ones(10), [2.0]) == 0.0
    assert settling_time(t, e[::-1], [2.0]) is None


def test_overshoot_is_how_far_past_zero_against_the_start():
    err = np.array([[0.020, -0.010], [-0.005, 0.002], [0.001, 0.0]])
    np.testing.assert_allclose(overshoot(err), [0.005, 0.002])


def test_figures_of_synthetic_run_are_exact(tmp_path):
    h = load_recording(write_synthetic(tmp_path / "run.mcap"))
    assert not h.truncated
    fig = compute_figures(h)
    assert fig["fitness_mean"] == pytest.approx(0.9, abs=1e-12)  # Eq. (14)
    errs = np.array([known_error(k) for k in range(N)])
    expected = rms(errs)
    got = fig["hand_error"]["rms_whole"]
    for i, c in enumerate(("x", "y", "z")):
        assert got[c] == pytest.approx(1000 * expected[i], abs=1e-3)
    for i, c in enumerate(("eps1", "eps2", "eps3")):
        assert got[c] == pytest.approx(expected[3 + i], abs=1e-5)
    assert fig["hand_error"]["final"]["x"] == pytest.approx(3.0, abs=1e-3)
    assert fig["hand_error"]["overshoot_position_mm"] == 0.0  # the synthetic error never crosses zero
    first_settled = next(k for k in range(N) if k * FRAME_NS * 1e-9 >= 2.0)
    assert fig["settling"]["position_s"] == pytest.approx(first_settled * FRAME_NS * 1e-9, abs=1e-9)
    assert fig["settling"]["orientation_s"] == pytest.approx(first_settled * FRAME_NS * 1e-9, abs=1e-9)
    assert fig["recognition"]["position_error_mm"]["median"] == pytest.approx(4.0, abs=1e-6)
    assert fig["recognition"]["orientation_error_deg"]["max"] == pytest.approx(0.0, abs=1e-6)
    assert fig["recognition"]["near"] == {"position_m": 0.005, "eps": 0.005, "fraction": 1.0, "acquired_s": 0.0,
                                          "fraction_after_acquisition": 1.0}  # 4 mm off: near  # fmt: skip


def test_near_truth_counts_from_the_first_near_frame():
    """Acquisition is the first frame within 5 mm and 0.005; the fraction after it counts every later frame."""
    from vs_analysis.metrics import near_truth

    t = np.arange(6) / 30.0
    truth = np.zeros((6, 6))
    seen = np.zeros((6, 6))
    seen[0, 0] = 0.050  # 50 mm off: not yet acquired
    seen[1, 3] = 0.006  # ε 0.006 off: still not
    seen[2, :3] = 0.0028  # |d| = 4.85 mm: near
    seen[4, 2] = 0.0051  # 5.1 mm: a drop-out after acquisition
    got = near_truth(t, seen, truth)
    assert got["acquired_s"] == pytest.approx(2 / 30.0, abs=1e-6)
    assert got["fraction"] == pytest.approx(3 / 6, abs=1e-5)
    assert got["fraction_after_acquisition"] == pytest.approx(3 / 4, abs=1e-5)
    assert near_truth(t, seen + 1.0, truth)["acquired_s"] is None


def test_missing_topic_is_named(tmp_path):
    h = load_recording(write_synthetic(tmp_path / "run.mcap", n=20, skip_topic=TOPICS.servo_active_goal))
    with pytest.raises(MissingTopicError, match="/servo/active_goal"):
        compute_figures(h)


def test_truncated_file_is_analysed_with_a_warning(tmp_path):
    h = load_recording(write_synthetic(tmp_path / "cut.mcap", n=90, close=False))
    assert h.truncated
    fig = compute_figures(h)
    assert fig["generations"] == 90
    assert any("without a footer" in w for w in fig["warnings"])


def test_report_files_written(tmp_path):
    from vs_analysis.report import analyze_to

    fig = analyze_to(write_synthetic(tmp_path / "run.mcap", n=60), tmp_path / "out")
    for p in fig["plots"]:
        assert (tmp_path / "out" / p.split("/")[-1]).stat().st_size > 1000
    assert (tmp_path / "out" / "run_figures.json").exists()
    assert "Eq. 14" in (tmp_path / "out" / "run_summary.md").read_text()


def test_recording_losses_say_what_the_recording_lacks():
    from types import SimpleNamespace

    from vs_analysis.metrics import recording_losses
    from vs_analysis.report import short_summary

    tim = {"frames": 90, "image_to_pose_missing_frames": 4, "image_to_command_missing_frames": 0}
    lossy = SimpleNamespace(metadata={"lost": {"total": "7", "/clock": '{"before_first": 5, "gaps": 2}'}})
    out = recording_losses(lossy, tim)
    assert out["lost_total"] == 7 and out["lost_by_topic"] == {"/clock": {"before_first": 5, "gaps": 2}}
    assert (out["frames_without_estimate"], out["frames_without_command"]) == (4, 0)
    assert out["warnings"] == [
        "the recorder lost 7 messages: {'/clock': {'before_first': 5, 'gaps': 2}}",
        "4 of 90 recorded frames have no estimate in the recording",
    ]
    clean = recording_losses(SimpleNamespace(metadata={"lost": {"total": "0"}}), {"frames": 90})
    assert clean["lost_total"] == 0 and clean["warnings"] == []
    unknown = recording_losses(SimpleNamespace(metadata={}), {"frames": 90})
    assert unknown["lost_total"] is None and "no 'lost' record" in unknown["warnings"][0]
    # vs-run's summary line: the counts, zeros and unknowns included
    fig = {"fitness_mean": 0.9, "generations": 90, "hand_error": {"unavailable": "x"}, "settling": {}}
    line = short_summary(fig | {"recording": out, "timing": tim, "warnings": out["warnings"]}).splitlines()
    assert (
        "recording: messages the recorder lost 7; of 90 recorded frames, without an estimate 4, without a command 0"
        in line
    )
    line = short_summary(fig | {"recording": unknown, "timing": {"frames": 90}, "warnings": []})
    assert "messages the recorder lost unknown;" in line


def test_figures_carry_e1_s_oscillation_and_the_steady_window_f_bar(tmp_path):
    """hand_error.oscillation (band exits after the first entry, first entry to last return, largest error after
    it) and fitness_mean_steady (F̄ over the second half), as the claims read them."""
    rec = load_recording(write_synthetic(tmp_path / "run.mcap"))
    fig = compute_figures(rec)
    osc = fig["hand_error"]["oscillation"]
    assert set(osc) == {"band_mm", "first_entry_s", "band_exits", "duration_s", "amplitude_mm"}
    assert osc["band_mm"] == 5.0
    stamps, _, fit, _ = rec.estimates()
    t = (stamps - stamps[0]) * 1e-9
    assert fig["fitness_mean_steady"] == pytest.approx(float(np.mean(fit[t >= t[-1] / 2])), abs=1e-5)


def test_oscillation_counts_band_exits_after_the_first_entry():
    from vs_analysis.metrics import _oscillation

    t = np.arange(8) * 1.0
    err = np.zeros((8, 3))
    err[:, 0] = [20, 4, 7, -6, 3, 2, 1, 0]  # enters at 1 s, out at 2 and 3 s, back at 4 s
    osc = _oscillation(t, err)
    assert (osc["first_entry_s"], osc["band_exits"], osc["duration_s"], osc["amplitude_mm"]) == (1.0, 1, 3.0, 7.0)
    never = _oscillation(t, np.full((8, 3), 9.0))
    assert never["first_entry_s"] is None and never["band_exits"] is None


def test_the_moving_window_starts_when_the_desired_pose_moves():
    """E3's target stands still while the hand converges: the turn's figures start when the desired pose moves."""
    from vs_analysis.metrics import MOVING_POSITION_M, moving_from

    t = np.arange(100) / 30.0
    desired = np.zeros((100, 6))
    assert moving_from(t, desired) is None  # E1: a constant goal never moves
    desired[40:, 0] = np.linspace(0.0, 0.05, 60)  # still until frame 40, then sideways
    k = int(np.argmax(np.abs(desired[:, 0]) > MOVING_POSITION_M))
    assert k > 40 and moving_from(t, desired) == pytest.approx(t[k])
    desired[:, 0] = 0.0
    desired[70:, 3] = 0.01  # a turn alone counts too
    assert moving_from(t, desired) == pytest.approx(t[70])
