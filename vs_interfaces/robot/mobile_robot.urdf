<?xml version="1.0"?>
<!--
  The two-wheeled differential-drive robot that carries the 3-D marker (paper Sec. 4.3.3, Eq. 20-25).
  Written for vs-suite (not copied from any model). Units: metres, kilograms, radians.

  Frames
    mobile_base (Σ_R)  on the floor, midway between the two wheel contact points; x_R forward, z_R up.
                       The robot turns on the spot about z_R.
    marker_mount (Σ_M) the marker's joining centre, fixed at ᴿT_M of Eq. (20): 300 mm ahead along x_R,
                       455 mm up, z_M along x_R (the same numbers as vs_interfaces.contract.R_T_M; a unit test
                       checks that they agree). The balls themselves are drawn by vs_sim, not here.

  Parts
    chassis   a 0.60 x 0.30 x 0.10 m box from x = -0.20 to +0.40 m, 50 mm above the floor (6.0 kg), and a
              light mast (0.3 kg, visual only) that rises behind the marker (seen from a camera on -x_R) and
              holds it by a short stub.
    wheels    two driven wheels, radius 0.075 m, 0.04 m wide, centres at y = +-0.17 m (track 0.34 m),
              continuous joints about y_R; driven by velocity-controlled motors (the robot's "hardware").
              The tyre's contact is modelled as a sphere of the wheel's radius (one contact point under the
              hub, like a narrow rounded tyre): Bullet's cylinder-plane contact gave unequal normal forces on
              the two wheels, a 1 mm collision-margin lift and a jolt at spawn. The visual is the cylinder.
    caster    one ball caster, radius 0.025 m, at x = +0.35 m, modelled as a rigid sphere whose contact with
              the floor has (almost) no friction, so it slides freely in every direction.
  The base's combined centre of mass (chassis + mast) is at x = 0.112 m, between the axle and the caster.
-->
<robot name="vs_mobile_target">
  <material name="body_grey"><color rgba="0.35 0.36 0.38 1"/></material>
  <material name="mast_grey"><color rgba="0.55 0.55 0.55 1"/></material>
  <material name="tyre_black"><color rgba="0.08 0.08 0.08 1"/></material>
  <material name="caster_steel"><color rgba="0.7 0.7 0.72 1"/></material>

  <link name="mobile_base">
    <!-- chassis + mast, combined (pinocchio.Inertia.FromBox / FromCylinder, summed) -->
    <inertial>
      <origin xyz="0.112381 0 0.109643" rpy="0 0 0"/>
      <mass value="6.3"/>
      <inertia ixx="0.064053" ixy="0" ixz="-0.015043" iyy="0.218367" iyz="0" izz="0.244336"/>
    </inertial>
    <visual>
      <origin xyz="0.10 0 0.10" rpy="0 0 0"/>
      <geometry><box size="0.60 0.30 0.10"/></geometry>
      <material name="body_grey"/>
    </visual>
    <visual>
      <origin xyz="0.36 0 0.3025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.012" length="0.305"/></geometry>
      <material name="mast_grey"/>
    </visual>
    <visual>
      <origin xyz="0.33 0 0.455" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.008" length="0.06"/></geometry>
      <material name="mast_grey"/>
    </visual>
    <collision>
      <origin xyz="0.10 0 0.10" rpy="0 0 0"/>
      <geometry><box size="0.60 0.30 0.10"/></geometry>
    </collision>
  </link>

  <link name="wheel_left">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.00076979" ixy="0" ixz="0" iyy="0.00140625" iyz="0" izz="0.00076979"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.075" length="0.04"/></geometry>
      <material name="tyre_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
    </collision>
  </link>
  <joint name="wheel_left_joint" type="continuous">
    <parent link="mobile_base"/>
    <child link="wheel_left"/>
    <origin xyz="0 0.17 0.075" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="5.0" velocity="20.0"/>
  </joint>

  <link name="wheel_right">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.00076979" ixy="0" ixz="0" iyy="0.00140625" iyz="0" izz="0.00076979"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.075" length="0.04"/></geometry>
      <material name="tyre_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
    </collision>
  </link>
  <joint name="wheel_right_joint" type="continuous">
    <parent link="mobile_base"/>
    <child link="wheel_right"/>
    <origin xyz="0 -0.17 0.075" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="5.0" velocity="20.0"/>
  </joint>

  <link name="caster">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.0000125" ixy="0" ixz="0" iyy="0.0000125" iyz="0" izz="0.0000125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="caster_steel"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
  </link>
  <joint name="caster_joint" type="fixed">
    <parent link="mobile_base"/>
    <child link="caster"/>
    <origin xyz="0.35 0 0.025" rpy="0 0 0"/>
  </joint>

  <!-- Σ_M: the marker's joining centre, Eq. (20). 0.1 kg for the three balls and their hub. -->
  <link name="marker_mount">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.000036" ixy="0" ixz="0" iyy="0.000036" iyz="0" izz="0.000036"/>
    </inertial>
  </link>
  <joint name="marker_mount_joint" type="fixed">
    <parent link="mobile_base"/>
    <child link="marker_mount"/>
    <origin xyz="0.300 0 0.455" rpy="-1.5707963267948966 0 -1.5707963267948966"/>
  </joint>
</robot>
