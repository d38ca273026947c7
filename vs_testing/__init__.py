"""vs_testing: the suite's test harness, a package of its own (not part of any runtime package).

* ``harness`` — ``RosGraph``: real node processes in their own ROS domain plus an rclpy node in the test
  process (usable outside pytest: ``with RosGraph() as g: ...``), and ``read_mcap_messages`` (an independent
  MCAP reader for assertions).
* ``plugin``  — the pytest plugin ``vs_harness`` (fixtures ``ros_graph``, ``ros_graph_factory``,
  ``shared_ros_graph``), registered by the suite's ``pytest11`` entry point. Loading it changes nothing; a fixture
  sets the DDS environment for its own test(s) and restores it at teardown.
* ``tiers``   — the test tiers' markers (``graph``, ``docs`` set from where a test is and what it uses) and the
  guard that fails a test starting a process without the ``process`` marker (hooks for tests/conftest.py).

Layering: vs_testing may import every package of the suite; no suite package imports vs_testing.
"""

from .harness import NodeProcess, RosGraph, read_mcap_messages

__all__ = ["NodeProcess", "RosGraph", "read_mcap_messages"]
