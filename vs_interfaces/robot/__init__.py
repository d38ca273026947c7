"""The suite's robot descriptions (like ``*_description`` packages), shipped with the contract so that every
node package may load them without importing another node package:

* ``pa10.urdf``: the 7-DoF arm with its stereo camera (``PA10_URDF``; ``vs_interfaces.kinematics.urdf_path()``);
* ``mobile_robot.urdf``: the two-wheeled robot that carries the marker in E3 (``MOBILE_ROBOT_URDF``), simulated
  by vs_mobile_target and drawn by vs_sim.
"""

from importlib import resources

PA10_URDF: str = str(resources.files("vs_interfaces").joinpath("robot", "pa10.urdf"))
MOBILE_ROBOT_URDF: str = str(resources.files("vs_interfaces").joinpath("robot", "mobile_robot.urdf"))
