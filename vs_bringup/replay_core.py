"""What ``vs-replay`` plays, without rclpy: the lockstep schedule of a recorded run (which messages go out for each
recorded frame, in which order) and the recogniser's parameters for the replay.

The schedule (``plan``) has one entry per recorded camera frame, in stamp order: every stamp that has a left and a
right image. A frame re-published at start-up (same stamp again; ``vs_analysis.history.PER_FRAME_TOPICS``) is
played once, with its first messages. Each frame plays, in this order:

1. ``/clock`` at the frame stamp (written here, ``vs_interfaces.cdr.clock``: the recogniser's "now" for its stamp
   checks);
2. the evaluation topics, for the replay's own analysis: ``/ground_truth/*`` and ``/servo/active_goal`` (the goal the
   servo used for the frame; with the ground truth it gives the hand error of the motion as recorded). Each message
   goes with the first frame stamped at or after it; one stamped after the last frame is not played;
3. the frame joint state (``/stereo/joint_states`` stamped at the frame: the q, q̇ that MFF and the target-motion
   filter read), when the recording holds it;
4. both camera infos (the ones stamped at the frame, else the newest before it);
5. the left image, then the right one (the pair completes the frame at the recogniser).

``frames`` streams the scheduled messages (serialized CDR, as recorded) frame by frame from a second pass over the
file, holding only those read ahead of their frame. ``recogniser_params`` takes the recogniser's parameters from the
recording's metadata (what vs-run started it with) and applies ``--set`` overrides through the scenario code
(``vs_bringup.scenario.from_data``), so they are checked as vs-run checks them.
"""

from __future__ import annotations

import bisect
import json
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from vs_interfaces import cdr
from vs_interfaces.contract import TOPIC_TYPES, TOPICS
from vs_interfaces.mcap_core import TolerantReader

from . import scenario as sc

MCAP_MAGIC = b"\x89MCAP0\r\n"
#: The evaluation topics played beside the frames (what the replay's analysis compares the estimates with).
EVALUATION_PREFIX = "/ground_truth/"
EVALUATION_TOPICS = frozenset({TOPICS.servo_active_goal})
FRAME_INPUTS = (TOPICS.frame_joint_states, TOPICS.left_info, TOPICS.right_info, TOPICS.left_image, TOPICS.right_image)
#: Per-frame topics whose repeated stamp is played once (as ``vs_analysis.history.PER_FRAME_TOPICS`` keeps them).
ONCE_PER_STAMP = frozenset({*FRAME_INPUTS, TOPICS.gt_w_T_c, TOPICS.gt_w_T_m, TOPICS.gt_c_T_m, TOPICS.servo_active_goal})
RECORD_IMAGES_HINT = (
    "record the run with images: vs-run records them unless the scenario says record.images: off "
    "(vs-run SCENARIO --set record.images=all)"
)


class ReplayError(ValueError):
    """A recording that cannot be replayed, or a ``--set`` the replay cannot take; the message says why."""


def is_evaluation(topic: str) -> bool:
    return topic.startswith(EVALUATION_PREFIX) or topic in EVALUATION_TOPICS


@dataclass(frozen=True)
class FramePlan:
    stamp_ns: int
    #: (topic, ordinal of the message in the file's message order), in play order (after the frame's /clock)
    items: tuple[tuple[str, int], ...]

    def topics(self) -> list[str]:
        return [TOPICS.clock] + [t for t, _ in self.items]


@dataclass
class Schedule:
    path: Path
    frames: list[FramePlan]
    types: dict[str, str]  #: type name of every played topic (/clock included)
    metadata: dict[str, dict[str, str]]
    truncated: bool
    repeats: dict[str, int] = field(default_factory=dict)  #: messages of an already seen stamp, not played
    missing: dict[str, int] = field(default_factory=dict)  #: frames without a message of the topic at their stamp
    warnings: list[str] = field(default_factory=list)

    @property
    def run_info(self) -> dict[str, Any]:
        """The recording's ``run`` metadata (what vs-run wrote), its JSON values decoded."""
        from vs_analysis.history import Recording

        return Recording(self.path, {}, self.metadata, self.truncated).run_info


@dataclass(frozen=True)
class Frame:
    stamp_ns: int
    messages: list[tuple[str, bytes]]  #: (topic, serialized CDR) in play order, /clock first


def _stamp_ns(data: bytes) -> int:
    """The header stamp of a serialized message that starts with a std_msgs/Header."""
    sec, nanosec = cdr.Reader(data).stamp()
    return sec * 1_000_000_000 + nanosec


def check_mcap(path: Path) -> None:
    if not path.is_file():
        raise ReplayError(f"no such file: {path}")
    with open(path, "rb") as f:
        head = f.read(len(MCAP_MAGIC))
    if head != MCAP_MAGIC:
        raise ReplayError(f"{path} is not an MCAP file (it does not start with the MCAP magic bytes)")


def plan(path: str | Path) -> Schedule:
    """The lockstep schedule of the recording at ``path`` (``ReplayError``: not an MCAP file, no images, no camera
    infos)."""
    path = Path(path)
    check_mcap(path)
    reader = TolerantReader(path)
    types: dict[str, str] = {TOPICS.clock: TOPIC_TYPES[TOPICS.clock]}
    inputs: dict[str, dict[int, int]] = {t: {} for t in FRAME_INPUTS}  # topic -> stamp -> first ordinal
    evaluation: list[tuple[int, str, int]] = []  # (stamp, topic, ordinal)
    seen_eval: dict[str, set[int]] = {}
    repeats: dict[str, int] = {}
    for ordinal, (schema, channel, message) in enumerate(reader.messages()):
        topic = channel.topic
        if topic not in inputs and not is_evaluation(topic):
            continue
        types.setdefault(topic, schema.name if schema is not None else TOPIC_TYPES.get(topic, "?"))
        stamp = _stamp_ns(bytes(message.data))
        if topic in inputs:
            if stamp in inputs[topic]:
                repeats[topic] = repeats.get(topic, 0) + 1
            else:
                inputs[topic][stamp] = ordinal
            continue
        if topic in ONCE_PER_STAMP:
            seen = seen_eval.setdefault(topic, set())
            if stamp in seen:
                repeats[topic] = repeats.get(topic, 0) + 1
                continue
            seen.add(stamp)
        evaluation.append((stamp, topic, ordinal))
    left, right = inputs[TOPICS.left_image], inputs[TOPICS.right_image]
    if not left or not right:
        absent = [t for t in (TOPICS.left_image, TOPICS.right_image) if not inputs[t]]
        raise ReplayError(
            f"{path} holds no {' and no '.join(absent)}: it was recorded without images; {RECORD_IMAGES_HINT}"
        )
    for info in (TOPICS.left_info, TOPICS.right_info):
        if not inputs[info]:
            raise ReplayError(
                f"{path} holds no {info}: the recogniser needs the camera infos (the stereo rig); record the run "
                f"with every topic (the scenario's record.topics empty, vs-run's default)"
            )
    stamps = sorted(set(left) & set(right))
    sched = Schedule(path, [], types, reader.metadata, reader.truncated, repeats=repeats)
    if not stamps:
        raise ReplayError(f"{path}: no frame has both a left and a right image (no stereo pair to replay)")
    frames_in_recording = len(set(inputs[TOPICS.left_info]) | set(left) | set(right))
    if len(stamps) < frames_in_recording:
        sched.warnings.append(
            f"{path}: {len(stamps)} of {frames_in_recording} recorded frames have both images (record.images "
            f"every_n, or images lost): only those are replayed, and the estimates cannot match the recorded ones"
        )
    info_stamps = {t: sorted(inputs[t]) for t in (TOPICS.left_info, TOPICS.right_info)}
    by_frame: dict[int, list[tuple[str, int]]] = {s: [] for s in stamps}
    for stamp, topic, ordinal in sorted(evaluation, key=lambda e: e[2]):  # file order within a frame
        i = bisect.bisect_left(stamps, stamp)
        if i < len(stamps):
            by_frame[stamps[i]].append((topic, ordinal))
    missing: dict[str, int] = {}
    for s in stamps:
        items = by_frame[s]
        joint = inputs[TOPICS.frame_joint_states].get(s)
        if joint is None:
            missing[TOPICS.frame_joint_states] = missing.get(TOPICS.frame_joint_states, 0) + 1
        else:
            items.append((TOPICS.frame_joint_states, joint))
        for info in (TOPICS.left_info, TOPICS.right_info):
            own = inputs[info].get(s)
            if own is None:
                missing[info] = missing.get(info, 0) + 1
                k = bisect.bisect_right(info_stamps[info], s)
                if k == 0:
                    continue  # none before it yet: the recogniser skips the frame until one comes
                own = inputs[info][info_stamps[info][k - 1]]
            items.append((info, own))
        items += [(TOPICS.left_image, left[s]), (TOPICS.right_image, right[s])]
        sched.frames.append(FramePlan(s, tuple(items)))
    sched.missing = missing
    if sched.run_info.get("clock_mode") == "realtime":
        sched.warnings.append(
            f"{path}: the run was recorded with clock_mode realtime, where the recogniser skips the frames that come "
            f"while it is busy (PoseEstimate.dropped_frames); the replay answers every frame, so its estimates are not "
            f"expected to match the recorded ones"
        )
    if missing.get(TOPICS.frame_joint_states):
        sched.warnings.append(
            f"{path}: {missing[TOPICS.frame_joint_states]} of {len(stamps)} frames have no {TOPICS.frame_joint_states} "
            f"at their stamp: the recogniser skips MFF (and the target-motion update) there"
        )
    return sched


def frames(schedule: Schedule) -> Iterator[Frame]:
    """The scheduled messages frame by frame (a second pass over the file; only messages read ahead of their frame
    are held)."""
    last_use: dict[int, int] = {}  # ordinal -> index of the last frame that plays it
    for k, f in enumerate(schedule.frames):
        for _topic, ordinal in f.items:
            last_use[ordinal] = k
    held: dict[int, bytes] = {}
    messages = enumerate(TolerantReader(schedule.path).messages())
    read = -1
    for k, f in enumerate(schedule.frames):
        need = max(o for _t, o in f.items)
        while read < need:
            read, (_schema, _channel, message) = next(messages)
            if read in last_use:
                held[read] = bytes(message.data)
        sec, nanosec = divmod(f.stamp_ns, 1_000_000_000)
        yield Frame(f.stamp_ns, [(TOPICS.clock, cdr.clock(sec, nanosec))] + [(t, held[o]) for t, o in f.items])
        for _t, o in f.items:
            if last_use[o] == k:
                held.pop(o, None)


# -- the recogniser's parameters -------------------------------------------------------------------------------
RECOGNISER = "vs-recognition"


@dataclass(frozen=True)
class ReplayParams:
    node: str  #: the recogniser's node name in the recorded scenario
    params: dict[str, Any]  #: what the replay starts it with: the recorded parameters, then the overrides
    overrides: dict[str, Any]  #: the parameters the ``--set`` items changed
    scenario: dict[str, Any]  #: the recorded scenario with the ``--set`` items applied (validated)


def recogniser_params(run_info: dict[str, Any], sets: list[str], source: str) -> ReplayParams:
    """The recogniser's parameters for the replay: those the recorded run started it with (the ``run`` metadata's
    ``parameters``), with what the ``--set`` items change in them. A ``--set`` takes vs-run's keys:
    ``nodes.<recogniser>.params.<name>=<value>`` or one of the scenario-wide keys vs-run passes to the recogniser
    (``mff``, ``seed``, ``start_c_psi_m``); it is checked against the recogniser's table and settings as vs-run
    checks it. ``ReplayError`` when the recording has no run metadata or a ``--set`` is not the recogniser's."""
    text = run_info.get("scenario_resolved")
    recorded = run_info.get("parameters")
    if not text or not isinstance(recorded, dict):
        raise ReplayError(
            f"{source} has no run metadata (the MCAP metadata record 'run' with scenario_resolved and parameters, "
            "which vs-run writes): vs-replay needs it to start the recogniser as the run did"
        )
    data = yaml.safe_load(text)
    names = [n for n, sp in (data.get("nodes") or {}).items() if sp.get("executable") == RECOGNISER]
    if len(names) != 1:
        raise ReplayError(f"{source}: the recorded scenario has {len(names)} {RECOGNISER} nodes; vs-replay needs one")
    name = names[0]
    tops = sorted(set(sc.FROM_TOP_KEYS[RECOGNISER].values()))
    for item in sets:
        parts, _value = sc.parse_set(item)
        mine = parts[:3] == ["nodes", name, "params"] and len(parts) >= 3
        if not (mine or (len(parts) == 1 and parts[0] in tops)):
            raise ReplayError(
                f"--set {item!r}: vs-replay runs only the recogniser (node {name!r}); its keys are "
                f"nodes.{name}.params.<name> and {', '.join(tops)}"
            )
    where = f"{source} (its run metadata)"
    try:
        before = sc.validate(data, where)
        after = sc.from_data(data, where, sets=sets)
    except sc.ScenarioError as exc:
        raise ReplayError(str(exc)) from None
    old, new = sc.node_params(before, name), sc.node_params(after, name)
    overrides = {k: v for k, v in new.items() if k not in old or old[k] != v}
    params = {**recorded.get(name, old), **overrides}
    return ReplayParams(name, params, overrides, after)


def replay_metadata(run_info_raw: dict[str, str], rp: ReplayParams, source: Path, sets: list[str]) -> dict[str, str]:
    """The replay recording's ``run`` metadata: the recorded run's, with the recogniser's parameters as the replay
    ran them, its mff and seed, and what was replayed with which ``--set``."""
    meta = dict(run_info_raw)
    try:
        params = json.loads(meta.get("parameters", "{}"))
    except ValueError:
        params = {}
    params[rp.node] = rp.params
    meta["parameters"] = json.dumps(params, sort_keys=True)
    for key in ("mff", "seed"):
        if key in rp.params:
            meta[key] = str(rp.params[key])
    meta["replay_of"] = str(source)
    meta["replay_sets"] = json.dumps(sets)
    return meta


# -- the side-by-side figures ----------------------------------------------------------------------------------
#: (label, path into ``vs_analysis.compute_figures``'s dict) of each row of the side-by-side table
FIGURE_ROWS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("F̄ (fitness_mean, Eq. 14)", ("fitness_mean",)),
    ("estimates", ("estimates", "frames")),
    ("invalid fraction", ("estimates", "invalid_fraction")),
    ("position error median [mm]", ("recognition", "position_error_mm", "median")),
    ("position error p95 [mm]", ("recognition", "position_error_mm", "p95")),
    ("orientation error median [deg]", ("recognition", "orientation_error_deg", "median")),
    ("orientation error p95 [deg]", ("recognition", "orientation_error_deg", "p95")),
)


def _at(figures: dict[str, Any], path: tuple[str, ...]) -> Any:
    v: Any = figures
    for k in path:
        if not isinstance(v, dict) or k not in v:
            return None
        v = v[k]
    return v


def side_by_side(original: dict[str, Any], replay: dict[str, Any]) -> list[dict[str, Any]]:
    """The rows of ``FIGURE_ROWS`` for two runs' figures (None where a run has no such figure)."""
    return [
        {"figure": label, "key": ".".join(path), "original": _at(original, path), "replay": _at(replay, path)}
        for label, path in FIGURE_ROWS
    ]


def format_table(rows: list[dict[str, Any]]) -> str:
    def cell(v: Any) -> str:
        return "-" if v is None else f"{v:.4f}" if isinstance(v, float) else str(v)

    width = max(len(r["figure"]) for r in rows)
    lines = [f"{'':<{width}}  {'original':>10}  {'replay':>10}"]
    lines += [f"{r['figure']:<{width}}  {cell(r['original']):>10}  {cell(r['replay']):>10}" for r in rows]
    return "\n".join(lines)
