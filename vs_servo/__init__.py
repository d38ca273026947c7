"""vs_servo: the position-based visual servo controller of Song & Minami (Sec. 3, Eq. 4-12).

* ``control``  — the pure core (no rclpy): ``ServoController.step()`` -> ``ServoResult`` (q̇_d + status),
  and one small function per equation (pose error, its rate, angular-velocity error, quaternion error,
  the PD law, the damped pseudo-inverse).
* ``safety``   — singularity, joint-velocity and joint-position limits, null-space joint-limit avoidance.
* ``goals``    — the servo goal ᶜᵈT_M(t): constant, the sinusoid of Eq. (19), or from a topic.
* ``params``   — every parameter of the node in one table (default, range, description).
* ``node``     — the thin ROS 2 node ``vs-servo``.

The pure-kinematic closed loop and the gain tuning are experiments on this core: ``vs_analysis.kinematic_loop``
and ``python -m vs_analysis.tuning``.
"""
