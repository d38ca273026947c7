<?xml version="1.0"?>
<!--
  Mitsubishi PA-10 (7 DoF, PA10-7C "geometry A": 0.317 / 0.45 / 0.48 / 0.07 m) with a hand-eye stereo head.
  Written for vs-suite from ../shared/PA10.md (public figures; no public model file was copied).
  Loaded by PyBullet (vs_sim) and by Pinocchio (vs_interfaces.kinematics, vs_servo): keep this one file.

  Joints S1..W2 = roll, pitch, roll, pitch, roll, pitch, roll (z, y, z, y, z, y, z); at q = 0 the arm
  points straight up and the flange is 1.317 m above the base.
  Limits: position +-177/94/174/137/255/165/255 deg; effort caps 200/200/80/80/15/15/10 N m (one lab's
  software limits); velocity 1/1/2/2/2pi/2pi/2pi rad/s (plausible, unverified; vs_sim makes them parameters).
  Masses and centres of mass: manufacturer values as republished; inertias: solid-cylinder estimates.
  Motor (rotor) inertia referred to the joints (armature 0.75, 0.75, 0.2125, 0.2125, 0.00575 x3 kg m^2) is
  NOT in this file (URDF has no field for it): vs_sim adds it in its motor model and Pinocchio users may set
  model.armature (vs_interfaces.kinematics.ARMATURE).
  Joint damping and friction are zero: the servo amplifier (Eq. 13) is the only joint-level force.

  Hand and cameras (not given by the paper; chosen by the suite):
    flange                 fixed, at link7's origin.
    camera (Sigma_C)       the hand = camera frame, 0.10 m in front of the flange along its normal, optical
                           convention: z_C along the flange normal (the optical axis), x_C = x_flange (image
                           right), y_C = y_flange (image down). It carries the stereo head: 1.0 kg assumed
                           (bracket + two cameras), a 0.22 x 0.06 x 0.06 m box whose front face holds the two
                           optical centres (z_C = 0) and whose centre is 0.03 m behind them.
    camera_left_optical    at -STEREO_BASELINE/2 = -0.075 m along x_C, same orientation as Sigma_C.
    camera_right_optical   at +0.075 m along x_C (vs_sim's `baseline` parameter may move them in its renderer).
-->
<robot name="pa10">
  <material name="pa10_white"><color rgba="0.92 0.92 0.90 1"/></material>
  <material name="pa10_blue"><color rgba="0.25 0.35 0.65 1"/></material>
  <material name="camera_black"><color rgba="0.12 0.12 0.12 1"/></material>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <mass value="3.04"/>
      <inertia ixx="0.0193" ixy="0" ixz="0" iyy="0.0193" iyz="0" izz="0.0184"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.10" rpy="0 0 0"/>
      <geometry><cylinder radius="0.11" length="0.20"/></geometry>
      <material name="pa10_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.10" rpy="0 0 0"/>
      <geometry><cylinder radius="0.11" length="0.20"/></geometry>
    </collision>
  </link>

  <!-- S1: shoulder roll -->
  <joint name="S1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.200" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.089232776029963" upper="3.089232776029963" effort="200" velocity="1.0"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 -0.052" rpy="0 0 0"/>
      <mass value="9.78"/>
      <inertia ixx="0.0362" ixy="0" ixz="0" iyy="0.0362" iyz="0" izz="0.0489"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><cylinder radius="0.10" length="0.12"/></geometry>
      <material name="pa10_white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><cylinder radius="0.10" length="0.12"/></geometry>
    </collision>
  </link>

  <!-- S2: shoulder pitch -->
  <joint name="S2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.117" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6406094968746698" upper="1.6406094968746698" effort="200" velocity="1.0"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0 0 0.063" rpy="0 0 0"/>
      <mass value="8.41"/>
      <inertia ixx="0.0625" ixy="0" ixz="0" iyy="0.0625" iyz="0" izz="0.0151"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.14" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.28"/></geometry>
      <material name="pa10_white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.14" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.28"/></geometry>
    </collision>
  </link>

  <!-- S3: upper-arm roll -->
  <joint name="S3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0 0.280" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.036872898470133" upper="3.036872898470133" effort="80" velocity="2.0"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0 0 0.081" rpy="0 0 0"/>
      <mass value="3.51"/>
      <inertia ixx="0.0116" ixy="0" ixz="0" iyy="0.0116" iyz="0" izz="0.0063"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.085" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.17"/></geometry>
      <material name="pa10_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.085" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.17"/></geometry>
    </collision>
  </link>

  <!-- E1: elbow pitch -->
  <joint name="E1" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 0 0.170" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.3911010752322315" upper="2.3911010752322315" effort="80" velocity="2.0"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0 0 0.046" rpy="0 0 0"/>
      <mass value="4.31"/>
      <inertia ixx="0.0251" ixy="0" ixz="0" iyy="0.0251" iyz="0" izz="0.0054"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.25"/></geometry>
      <material name="pa10_white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.25"/></geometry>
    </collision>
  </link>

  <!-- E2: forearm roll -->
  <joint name="E2" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0.250" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.450589592585541" upper="4.450589592585541" effort="15" velocity="6.283185307179586"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="link5">
    <inertial>
      <origin xyz="0 0 0.065" rpy="0 0 0"/>
      <mass value="3.45"/>
      <inertia ixx="0.0174" ixy="0" ixz="0" iyy="0.0174" iyz="0" izz="0.0043"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.115" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.23"/></geometry>
      <material name="pa10_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.115" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.23"/></geometry>
    </collision>
  </link>

  <!-- W1: wrist pitch -->
  <joint name="W1" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0 0 0.230" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.8797932657906435" upper="2.8797932657906435" effort="15" velocity="6.283185307179586"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="link6">
    <inertial>
      <origin xyz="0 0 -0.030" rpy="0 0 0"/>
      <mass value="1.46"/>
      <inertia ixx="0.0020" ixy="0" ixz="0" iyy="0.0020" iyz="0" izz="0.0015"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.10"/></geometry>
      <material name="pa10_white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.10"/></geometry>
    </collision>
  </link>

  <!-- W2: flange roll -->
  <joint name="W2" type="revolute">
    <parent link="link6"/>
    <child link="link7"/>
    <origin xyz="0 0 0.070" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.450589592585541" upper="4.450589592585541" effort="10" velocity="6.283185307179586"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="link7">
    <inertial>
      <origin xyz="0 0 -0.029" rpy="0 0 0"/>
      <mass value="0.24"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0002"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.02"/></geometry>
      <material name="pa10_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.02"/></geometry>
    </collision>
  </link>

  <!-- the tool flange: a frame at link7's origin (tiny explicit inertial so every parser agrees on it) -->
  <joint name="flange_joint" type="fixed">
    <parent link="link7"/>
    <child link="flange"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="flange">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/>
    </inertial>
  </link>

  <!-- Sigma_C: the hand/camera frame, 0.10 m in front of the flange; carries the stereo head -->
  <joint name="camera_joint" type="fixed">
    <parent link="flange"/>
    <child link="camera"/>
    <origin xyz="0 0 0.10" rpy="0 0 0"/>
  </joint>
  <link name="camera">
    <inertial>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.0006" ixy="0" ixz="0" iyy="0.004333" iyz="0" izz="0.004333"/>
    </inertial>
    <visual>
      <!-- bracket + cameras: its front face (z_C = 0) holds the optical centres -->
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.22 0.06 0.06"/></geometry>
      <material name="camera_black"/>
    </visual>
    <visual>
      <!-- post from the flange to the bracket -->
      <origin xyz="0 0 -0.08" rpy="0 0 0"/>
      <geometry><cylinder radius="0.015" length="0.04"/></geometry>
      <material name="camera_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.22 0.06 0.06"/></geometry>
    </collision>
  </link>

  <joint name="camera_left_joint" type="fixed">
    <parent link="camera"/>
    <child link="camera_left_optical"/>
    <origin xyz="-0.075 0 0" rpy="0 0 0"/>
  </joint>
  <link name="camera_left_optical">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/>
    </inertial>
  </link>

  <joint name="camera_right_joint" type="fixed">
    <parent link="camera"/>
    <child link="camera_right_optical"/>
    <origin xyz="0.075 0 0" rpy="0 0 0"/>
  </joint>
  <link name="camera_right_optical">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/>
    </inertial>
  </link>
</robot>
