"""vs_mobile_target: the two-wheeled robot that carries the marker in experiment E3 (Eq. 20-25).

Pure cores (no rclpy): ``drive`` (the robot's URDF and differential-drive kinematics), ``odometry`` (wheel
odometry), ``profiles`` (still / turn, Eq. 21 / line / circle), ``controller`` (Eq. 22-23 and a trajectory
tracker), ``world`` (its own PyBullet world), ``target`` (``MobileTarget``: the core advanced by sim time),
``params`` (the parameter table). ``node`` is the thin ROS 2 node behind ``vs-mobile-target``.
"""
