"""vs_bringup.loss_count: the recorder's count of samples it never received, from DDS sequence numbers."""

from vs_bringup.loss_count import SequenceLossCounter


def feed(c, seqs, total=1):
    for s in seqs:
        c.sample(s, total)


def test_one_writer_counts_what_came_before_the_first_sample_and_the_gaps():
    c = SequenceLossCounter()
    feed(c, [4, 5, 6, 9, 10])  # matched late (1-3 lost), 7 and 8 lost in between
    assert (c.before_first, c.gaps, c.writers_seen, c.multi, c.lost) == (3, 2, 1, False, 5)


def test_a_respawned_writer_is_counted_while_the_dead_one_is_still_matched():
    c = SequenceLossCounter()
    feed(c, [1, 2, 3], total=1)
    # the node dies and is respawned: the reader matched a second writer (total 2) while the dead one's
    # match lingers; the new writer's first two samples were published before that match
    feed(c, [3, 4, 5], total=2)
    assert not c.multi and c.writers_seen == 2 and c.before_first == 2 and c.lost == 2


def test_several_live_writers_make_the_topic_not_counted():
    c = SequenceLossCounter()
    c.sample(7, 6)  # /diagnostics: six nodes' writers matched from the start
    c.sample(3, 6)  # another writer's number, no new match
    assert c.multi and c.lost == 0
    c.sample(9, 7)  # once multi, always multi
    assert c.multi and c.lost == 0


def test_numbers_the_rmw_does_not_provide_are_ignored():
    c = SequenceLossCounter()
    for bad in (None, 0, -1, 2**63, 2**64 - 1, "3", 1.5):
        c.sample(bad, 1)
    assert (c.writers_seen, c.lost, c.multi) == (0, 0, False)
