"""vs_sim: the PA-10 and its hand-eye stereo cameras, emulated in PyBullet, as a ROS 2 node.

Pure cores (no rclpy): ``arm`` (the URDF in PyBullet), ``amplifier`` (servo amplifier, Eq. 13, and the motor
model), ``render`` (stereo renderer, usable on its own: ``MarkerScene``), ``world`` (arm + floor + marker),
``core`` (the simulator: clock, command safety, frames). The thin ROS node is ``node`` (``vs-sim``).
"""
