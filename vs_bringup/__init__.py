"""vs_bringup: process graphs (own ROS domain, localhost discovery), the orchestrator (``vs-run``), the
reproduction of the paper (``vs-run reproduce``), the recorder (``vs-record``) and a small ``ros2 topic``
substitute (``vs-topic``). It may import vs_analysis (to summarise a run); vs_analysis never imports it."""
