"""The suite's robot description: ``pa10.urdf`` (path: ``vs_interfaces.kinematics.urdf_path()``)."""
