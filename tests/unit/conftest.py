"""Fixtures shared by the unit tests (one instance per test module, as each module had its own before)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from vs_interfaces.kinematics import ArmKinematics
from vs_sim.scene import MarkerScene


@pytest.fixture(scope="module")
def kin() -> ArmKinematics:
    """The PA-10's kinematics (Pinocchio, from the URDF)."""
    return ArmKinematics()


@pytest.fixture(scope="module")
def scene() -> Iterator[MarkerScene]:
    """A marker scene that renders the stereo pair of a marker pose (closed after the module)."""
    s = MarkerScene()
    yield s
    s.close()
