"""What every vs-suite node's ``main()`` shares: init, spin, clean shutdown (ros2/demos style).

``run(factory)`` prepares the environment (Fast DDS profile, log dir), makes sim time the default
(``use_sim_time:=true`` unless the command line says otherwise), builds the node, spins it, and shuts
down cleanly on Ctrl-C (SIGINT) or SIGTERM. A node whose parameters are invalid raises ``ValueError`` from
its constructor: ``run`` logs it as one clear error line and exits with status 2 before anything runs.

A callback that raises (for example rclpy's time source on a ``/clock`` with negative seconds) does not
kill the node: the exception is logged (throttled, counted) and the node keeps spinning.

``BadInput`` keeps the count of rejected messages per kind and logs one throttled line per kind.
"""
from __future__ import annotations

import sys
import time
from collections import Counter
from typing import Callable

from .runtime import prepare_environment


def _with_sim_time_default(argv: list[str], sim_time: bool) -> list[str]:
    if not sim_time:
        return argv
    # A first --ros-args section with the default; a later -p use_sim_time:=... from the user wins.
    return [argv[0], "--ros-args", "-p", "use_sim_time:=true"] + list(argv[1:])


def run(factory: Callable[[], object], args: list[str] | None = None, *, sim_time: bool = True) -> int:
    prepare_environment()
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    argv = list(sys.argv if args is None else args)
    rclpy.init(args=_with_sim_time_default(argv, sim_time))
    node = None
    try:
        try:
            node = factory()
        except ValueError as exc:  # invalid parameters: refuse to start
            rclpy.logging.get_logger(argv[0].rsplit("/", 1)[-1]).error(f"refusing to start: {exc}")
            return 2
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        guard = BadInput(node.get_logger(), period=5.0)
        while rclpy.ok():
            try:
                executor.spin_once(timeout_sec=0.5)
            except (KeyboardInterrupt, ExternalShutdownException):
                break
            except Exception as exc:  # noqa: BLE001 - a bad message must not kill the node
                # e.g. rclpy's own /clock subscriber raises on a negative stamp; log it and keep running
                guard.reject(f"callback:{type(exc).__name__}", f"a callback raised {exc!r}; message dropped", "error")
        return 0
    finally:
        if node is not None:
            close = getattr(node, "close", None)
            if callable(close):
                close()
            node.destroy_node()
        rclpy.try_shutdown()


def declare_parameters(node, specs, defaults: dict | None = None) -> dict:
    """Declare every parameter of a table (``vs_interfaces.params.ParamSpec``) on ``node``, with its
    description, constraints and (for a number with both bounds finite) its ROS range, and return the values
    given at start (``defaults`` overrides a spec's default, e.g. limits read from the URDF). Ints are
    accepted for float parameters (dynamic typing; the table's checker cleans them). A value outside a ROS
    range raises ``ValueError`` naming the parameter (exit code 2 in ``run``)."""
    from rcl_interfaces.msg import ParameterDescriptor
    from rclpy.exceptions import InvalidParameterValueException

    values = {}
    for spec in specs:
        desc = ParameterDescriptor(description=spec.description, additional_constraints=spec.constraints,
                                   dynamic_typing=True, **ros_range(spec))
        default = (defaults or {}).get(spec.name, spec.default)
        try:
            values[spec.name] = node.declare_parameter(spec.name, default, desc).value
        except InvalidParameterValueException:  # the descriptor's range
            raise ValueError(f"parameter {spec.name} is outside [{spec.min:g}, {spec.max:g}]") from None
    return values


def ros_range(spec) -> dict:
    """The descriptor's ``floating_point_range`` / ``integer_range`` of a number spec with finite bounds."""
    import math

    from rcl_interfaces.msg import FloatingPointRange, IntegerRange

    lo, hi = spec.min, spec.max
    if lo is None or hi is None or not (math.isfinite(lo) and math.isfinite(hi)) or spec.choices:
        return {}
    if spec.kind == "float":
        return {"floating_point_range": [FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)]}
    if spec.kind == "int" and lo == int(lo) and hi == int(hi):
        return {"integer_range": [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]}
    return {}


class BadInput:
    """Counts rejected inputs per kind and logs one line per kind at most every ``period`` seconds."""

    def __init__(self, logger, period: float = 2.0):
        self._logger = logger
        self._period = period
        self._last: dict[str, float] = {}
        self.counts: Counter[str] = Counter()

    def reject(self, kind: str, detail: str, level: str = "warn") -> None:
        self.counts[kind] += 1
        now = time.monotonic()
        if now - self._last.get(kind, -1e18) >= self._period:
            self._last[kind] = now
            text = f"[{kind}] {detail} (rejected {self.counts[kind]} so far)"
            # one call site per severity: rclpy refuses a severity change at the same call site
            if level == "error":
                self._logger.error(text)
            elif level == "info":
                self._logger.info(text)
            else:
                self._logger.warning(text)

    def total(self) -> int:
        return sum(self.counts.values())
