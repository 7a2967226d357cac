<?xml version="1.0"?>
<!--
  six-axis: a hand-written 6R industrial arm (the shape of a 10 kg-class
  robot: base swivel, shoulder and elbow pitch, and a spherical wrist of
  roll-pitch-roll), kinematics only (no meshes, no inertia). Lengths in m,
  angles in rad.

  The arm stands on a mount that is turned 0.5 rad about z and shifted
  0.1 m along x from the world origin, so that the base transform is not
  the identity. The flange frame `tool0` has its z axis along the last
  (roll) axis, as ROS-Industrial arms do. The tree is one serial chain, so
  the default base is `world` and the default tip `tool0`.

  Used by nik-kinematics' tests (tests/pose.rs): FK against central
  differences, FK/IK round trips of full poses.
-->
<robot name="six-axis">
  <link name="world"/>
  <link name="base_link"/>
  <link name="link1"/>
  <link name="link2"/>
  <link name="link3"/>
  <link name="link4"/>
  <link name="link5"/>
  <link name="link6"/>
  <link name="tool0"/>

  <joint name="mount" type="fixed">
    <parent link="world"/>
    <child link="base_link"/>
    <origin xyz="0.1 0 0" rpy="0 0 0.5"/>
  </joint>

  <!-- Base swivel about the vertical axis. -->
  <joint name="joint_1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.400" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967" upper="2.967" effort="1000" velocity="3.0"/>
  </joint>

  <!-- Shoulder pitch, 0.025 m in front of the swivel axis. -->
  <joint name="joint_2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.025 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.745" upper="2.356" effort="1000" velocity="3.0"/>
  </joint>

  <!-- Elbow pitch at the end of the 0.455 m upper arm. -->
  <joint name="joint_3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0 0.455" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.618" upper="2.618" effort="600" velocity="3.5"/>
  </joint>

  <!-- Forearm roll: the forearm reaches 0.420 m along x, 0.035 m up. -->
  <joint name="joint_4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.420 0 0.035" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.054" upper="3.054" effort="300" velocity="6.0"/>
  </joint>

  <!-- Wrist pitch; the three wrist axes meet in one point. -->
  <joint name="joint_5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.094" upper="2.094" effort="300" velocity="6.0"/>
  </joint>

  <!-- Flange roll, 0.080 m beyond the wrist centre. -->
  <joint name="joint_6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0.080 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.109" upper="6.109" effort="150" velocity="7.0"/>
  </joint>

  <!-- The flange frame: z along the roll axis. -->
  <joint name="flange" type="fixed">
    <parent link="link6"/>
    <child link="tool0"/>
    <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>
</robot>
