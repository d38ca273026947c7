"""Why vs-run does not let Ctrl-C raise inside rclpy (vs_bringup/interrupt.py), with the real rclpy.

A KeyboardInterrupt raised while ``take_message`` builds the message's Python object comes out as pybind11's
RuntimeError, the error a fresh-clone run's vs-run died of at 6739c5e. The signal is made to land exactly there,
deterministically: the message's ``__init__`` sends SIGINT to this process, and the handler runs in it.
"""

import os
import signal
import time

import pytest

from vs_bringup.graph import ProcessGraph
from vs_bringup.interrupt import StopRequest
from vs_bringup.run import Observer
from vs_interfaces.contract import TOPICS, qos
from vs_interfaces.msg import ServoStatus

pytestmark = pytest.mark.graph


@pytest.fixture
def sigint_inside_conversion(monkeypatch):
    """ServoStatus.__init__ sends SIGINT to this process once armed: the signal lands inside take_message."""
    init = ServoStatus.__init__
    armed = {"on": False, "sent": 0}

    def init_with_sigint(self, **kw):
        if armed["on"]:
            armed["on"] = False
            armed["sent"] += 1
            os.kill(os.getpid(), signal.SIGINT)
        init(self, **kw)

    monkeypatch.setattr(ServoStatus, "__init__", init_with_sigint)
    old = signal.getsignal(signal.SIGINT)
    yield armed
    signal.signal(signal.SIGINT, old)


def _observer_with_one_status_waiting(tmp_path, stop):
    graph = ProcessGraph(tmp_path)
    obs = Observer(graph, stop)
    pub = obs.node.create_publisher(ServoStatus, TOPICS.servo_status, qos("state"))
    deadline = time.monotonic() + 10.0
    while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
        time.sleep(0.05)
    assert pub.get_subscription_count() == 1
    pub.publish(ServoStatus())
    time.sleep(0.5)  # the sample reaches the reader; the next spin_once takes it
    return graph, obs


def test_default_handler_inside_take_message_becomes_pybind11_runtime_error(tmp_path, sigint_inside_conversion):
    signal.signal(signal.SIGINT, signal.default_int_handler)
    graph, obs = _observer_with_one_status_waiting(tmp_path, None)
    try:
        sigint_inside_conversion["on"] = True
        with pytest.raises(RuntimeError, match="Unable to convert call argument"):
            obs.executor.spin_once(timeout_sec=2.0)
        assert sigint_inside_conversion["sent"] == 1
    finally:
        obs.close()
        graph.close()


def test_stop_request_turns_the_same_signal_into_a_keyboard_interrupt_at_the_safe_point(
    tmp_path, sigint_inside_conversion
):
    stop = StopRequest()
    stop.install()
    stop.armed = True
    graph, obs = _observer_with_one_status_waiting(tmp_path, stop)
    try:
        sigint_inside_conversion["on"] = True
        with pytest.raises(KeyboardInterrupt):
            obs.spin(2.0)
        assert sigint_inside_conversion["sent"] == 1
        assert obs.status is not None  # the message was taken and delivered, not lost to the interrupt
        obs.spin(0.1)  # acted on once: the clean stop's spins go on
    finally:
        stop.armed = False
        obs.close()
        graph.close()
