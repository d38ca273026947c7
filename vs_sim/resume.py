"""The simulator's state at a frame, to go on from (no ROS): what a respawned vs-sim continues from.

``SimState`` holds what the next physics steps depend on: the step (sim time), the arm's q and q̇, the motor
torque, the amplifier's integral (Eq. 13), the commands queued and active (with their stamps: the watchdog's
``command_timeout`` counts from them) and the marker pose of the last frame. ``Simulator.snapshot`` takes it
and ``Simulator.restore`` puts it into a fresh simulator built with the same configuration; stepping on gives
the states the first one would have given. ``write`` replaces the file atomically (a kill leaves the previous
state or the new one, never half of one); ``read`` raises ``ValueError`` naming what is wrong.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

VERSION = 1


@dataclass
class SimState:
    step: int
    q: list[float]
    q_dot: list[float]
    tau: list[float]
    integral: list[float]
    q_dot_d: list[float]
    #: queued and active commands as (apply_step, stamp_step, q̇_d)
    pending: list[tuple[int, int, list[float]]] = field(default_factory=list)
    active: tuple[int, int, list[float]] | None = None
    stale_episode: bool = False
    #: (t [s], ʷT_M as 16 numbers row by row) at the last frame
    last_marker: tuple[float, list[float]] | None = None
    #: ʷT_M the world holds (16 numbers; the hidden pose when hidden)
    w_T_m: list[float] | None = None
    frame_stamp_ns: int = 0
    #: the compliant camera mount's state (vs_sim.rig.MountVibration.state; [] when rigid)
    mount: list[float] = field(default_factory=list)

    def to_json(self) -> str:
        return json.dumps({"version": VERSION, **self.__dict__})

    @staticmethod
    def from_json(text: str) -> SimState:
        try:
            d = json.loads(text)
        except ValueError as exc:
            raise ValueError(f"not a vs-sim state (no JSON: {exc})") from None
        if not isinstance(d, dict) or d.get("version") != VERSION:
            raise ValueError(f"not a vs-sim state of version {VERSION}")
        del d["version"]
        try:
            st = SimState(**d)
        except TypeError as exc:
            raise ValueError(f"not a vs-sim state: {exc}") from None
        st.pending = [(int(a), int(s), list(v)) for a, s, v in st.pending]
        if st.active is not None:
            a, s, v = st.active
            st.active = (int(a), int(s), list(v))
        if st.last_marker is not None:
            st.last_marker = (float(st.last_marker[0]), list(st.last_marker[1]))
        return st


def write(path: str | Path, state: SimState) -> None:
    """Replace ``path`` with ``state`` atomically (write a temporary file beside it, then rename)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(state.to_json())
    os.replace(tmp, path)


def read(path: str | Path) -> SimState:
    return SimState.from_json(Path(path).read_text())
