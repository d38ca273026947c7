"""vs_bringup: process graphs (own ROS domain, localhost discovery), the test harness, the orchestrator
(``vs-run``), the recorder (``vs-record``) and a small ``ros2 topic`` substitute (``vs-topic``)."""
