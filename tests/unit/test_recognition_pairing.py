"""vs_recognition.pairing: exact-stamp stereo pairing, the frame joint-state buffer, newest-wins slot."""

import threading
import time

import numpy as np
import pytest

from vs_recognition.pairing import JointStateBuffer, LatestSlot, StereoPairer

F = 33_333_333  # one frame [ns]


def test_pairs_by_exact_stamp_in_either_order():
    p = StereoPairer()
    assert p.add("left", F, "L1") == (None, [])
    pair, rej = p.add("right", F, "R1")
    assert (pair.stamp_ns, pair.left, pair.right) == (F, "L1", "R1") and rej == []
    pair, _ = p.add("right", 2 * F, "R2")
    assert pair is None
    pair, _ = p.add("left", 2 * F, "L2")
    assert (pair.left, pair.right) == ("L2", "R2")


def test_unpaired_out_of_order_and_duplicate_images_are_rejected():
    p = StereoPairer()
    p.add("left", F, "L1")  # its right image never comes
    pair, rej = p.add("left", 2 * F, "L2")
    assert pair is None and rej == []
    pair, rej = p.add("right", 2 * F, "R2")
    assert pair.left == "L2" and [r.kind for r in rej] == ["unpaired"] and str(F) in rej[0].detail
    _, rej = p.add("right", F, "R1 late")  # older than the last pair
    assert [r.kind for r in rej] == ["out_of_order"]
    # a re-sent frame (same stamp as the last pair) pairs again; the consumer decides what to do with it
    assert p.add("left", 2 * F, "L2 again") == (None, [])
    pair, rej = p.add("right", 2 * F, "R2 again")
    assert (pair.stamp_ns, pair.left, rej) == (2 * F, "L2 again", [])
    p.add("left", 3 * F, "L3")
    _, rej = p.add("left", 3 * F, "L3 twice")
    assert [r.kind for r in rej] == ["duplicate"]


def test_waiting_images_are_bounded():
    p = StereoPairer(max_pending=3)
    kinds = []
    for k in range(1, 6):
        kinds += [r.kind for r in p.add("left", k * F, k)[1]]
    assert kinds == ["unpaired", "unpaired"] and sorted(p.pending["left"]) == [3 * F, 4 * F, 5 * F]
    with pytest.raises(ValueError):
        p.add("middle", F, None)


def test_joint_state_buffer_exact_lookup_waits_and_forgets_the_oldest():
    b = JointStateBuffer(capacity=3)
    for k in range(5):
        b.add(k * F, np.full(7, k), np.zeros(7))
    assert b.at(0) is None and b.at(4 * F).q[0] == 4 and b.newest_ns() == 4 * F
    assert b.at(4 * F + 1) is None  # exact stamps only
    threading.Timer(0.05, lambda: b.add(5 * F, np.full(7, 5), np.zeros(7))).start()
    t0 = time.monotonic()
    got = b.at(5 * F, wait=5.0)
    assert got is not None and got.q[0] == 5 and time.monotonic() - t0 < 4.0


def test_latest_slot_keeps_the_newest_and_counts_the_dropped():
    s = LatestSlot()
    assert s.take(timeout=0.01) is None
    assert s.put("a") is False and s.put("b") is True and s.put("c") is True
    assert s.take(timeout=0.01) == ("c", 2)
    s.put("d")
    assert s.take(timeout=0.01) == ("d", 0)
    s.close()
    assert s.take(timeout=None) is None  # close wakes a waiting consumer


def test_a_rejected_joint_state_is_not_waited_for():
    import time

    from vs_recognition.pairing import JointStateBuffer

    buf = JointStateBuffer()
    buf.reject(5)
    t0 = time.monotonic()
    assert buf.at(5, wait=5.0) is None
    assert time.monotonic() - t0 < 2.0  # answered at once, not after the 5 s wait
    buf.add(6, [0.0] * 7, [0.0] * 7)
    assert buf.at(6, wait=5.0).stamp_ns == 6
