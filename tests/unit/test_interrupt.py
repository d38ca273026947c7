"""vs-run's StopRequest: a Ctrl-C while the graph runs is acted on at a safe point, a second one at once."""

import os
import signal

import pytest

from vs_bringup.interrupt import StopRequest


@pytest.fixture
def installed():
    old = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    req = StopRequest()
    req.install()
    yield req
    signal.signal(signal.SIGINT, old[0])
    signal.signal(signal.SIGTERM, old[1])


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_armed_first_signal_is_counted_and_raised_once_at_the_check(installed, signum):
    installed.armed = True
    os.kill(os.getpid(), signum)  # the handler runs here, in the main thread: it must not raise
    assert installed.requested
    with pytest.raises(KeyboardInterrupt):
        installed.check()
    installed.check()  # once: the clean stop that follows spins without being interrupted again


def test_armed_second_signal_raises_at_once(installed):
    installed.armed = True
    os.kill(os.getpid(), signal.SIGINT)
    with pytest.raises(KeyboardInterrupt):
        os.kill(os.getpid(), signal.SIGINT)


def test_not_armed_every_signal_raises_at_once(installed):
    with pytest.raises(KeyboardInterrupt):
        os.kill(os.getpid(), signal.SIGINT)
    with pytest.raises(KeyboardInterrupt):
        os.kill(os.getpid(), signal.SIGTERM)


def test_no_signal_check_does_nothing():
    req = StopRequest()
    req.armed = True
    req.check()
    assert not req.requested


def test_install_replaces_an_ignored_sigint(installed):
    assert signal.getsignal(signal.SIGINT) == installed.handler
    assert signal.getsignal(signal.SIGTERM) == installed.handler
