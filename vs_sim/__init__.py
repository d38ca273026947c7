"""vs_sim: the PA-10 and its hand-eye stereo cameras, emulated in PyBullet, as a ROS 2 node.

Pure cores (no rclpy): ``arm`` (the suite's URDF in PyBullet), ``amplifier`` (servo amplifier, Eq. 13, and the
motor model with the rotor inertia), the stereo renderer in ``camera`` (the GL camera of each view),
``scene`` (the bodies it sees; ``scene.MarkerScene`` renders on its own) and ``effects`` (the sensor),
``world`` (arm + floor + marker), ``core`` (the simulator: clock, command safety, frames; lockstep/realtime
decisions), ``params`` (the node's parameter table). The thin ROS node is ``node`` (``vs-sim``);
``responder`` is an instant responder for tests and benchmarks; ``python -m vs_sim.snapshot`` saves a
rendered stereo pair as PNG.
"""
