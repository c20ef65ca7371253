<?xml version="1.0"?>
<!-- promptnav's LoCoBot-like differential-drive robot.
     Frame: base_link origin on the floor under the base centre, x forward, z up.
     A base disc of radius 0.18 m, two driven wheels, two passive casters, a camera mast and a
     camera on a tilt joint whose optical centre is 0.8698 m above the floor.
     The tilt joint angle is the camera pitch, positive looking down (AI2-THOR's horizon). -->
<robot name="promptnav_locobot">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.06"/>
      <mass value="4.0"/>
      <inertia ixx="0.035" ixy="0" ixz="0" iyy="0.035" iyz="0" izz="0.065"/>
    </inertial>
    <visual name="base_plate">
      <origin xyz="0 0 0.06"/>
      <geometry><cylinder radius="0.18" length="0.09"/></geometry>
      <material name="base_grey"><color rgba="0.25 0.25 0.28 1"/></material>
    </visual>
    <collision name="base_plate">
      <origin xyz="0 0 0.06"/>
      <geometry><cylinder radius="0.18" length="0.09"/></geometry>
    </collision>
    <visual name="mast">
      <origin xyz="-0.02 0 0.46"/>
      <geometry><box size="0.04 0.04 0.71"/></geometry>
      <material name="mast_black"><color rgba="0.1 0.1 0.1 1"/></material>
    </visual>
    <collision name="mast">
      <origin xyz="-0.02 0 0.46"/>
      <geometry><box size="0.04 0.04 0.71"/></geometry>
    </collision>
  </link>

  <link name="left_wheel">
    <inertial>
      <mass value="0.2"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0001"/>
    </inertial>
    <visual name="tyre">
      <origin rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.035" length="0.02"/></geometry>
      <material name="tyre_black"><color rgba="0.05 0.05 0.05 1"/></material>
    </visual>
    <collision name="tyre">
      <origin rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.035" length="0.02"/></geometry>
    </collision>
  </link>
  <joint name="left_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="left_wheel"/>
    <origin xyz="0 0.115 0.035"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.001"/>
  </joint>

  <link name="right_wheel">
    <inertial>
      <mass value="0.2"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0001"/>
    </inertial>
    <visual name="tyre">
      <origin rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.035" length="0.02"/></geometry>
      <material name="tyre_black"><color rgba="0.05 0.05 0.05 1"/></material>
    </visual>
    <collision name="tyre">
      <origin rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.035" length="0.02"/></geometry>
    </collision>
  </link>
  <joint name="right_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="right_wheel"/>
    <origin xyz="0 -0.115 0.035"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.001"/>
  </joint>

  <link name="front_caster">
    <inertial>
      <mass value="0.05"/>
      <inertia ixx="0.00001" ixy="0" ixz="0" iyy="0.00001" iyz="0" izz="0.00001"/>
    </inertial>
    <collision name="ball">
      <geometry><sphere radius="0.015"/></geometry>
    </collision>
  </link>
  <joint name="front_caster_mount" type="fixed">
    <parent link="base_link"/>
    <child link="front_caster"/>
    <origin xyz="0.13 0 0.015"/>
  </joint>

  <link name="rear_caster">
    <inertial>
      <mass value="0.05"/>
      <inertia ixx="0.00001" ixy="0" ixz="0" iyy="0.00001" iyz="0" izz="0.00001"/>
    </inertial>
    <collision name="ball">
      <geometry><sphere radius="0.015"/></geometry>
    </collision>
  </link>
  <joint name="rear_caster_mount" type="fixed">
    <parent link="base_link"/>
    <child link="rear_caster"/>
    <origin xyz="-0.13 0 0.015"/>
  </joint>

  <link name="camera_link">
    <inertial>
      <mass value="0.2"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/>
    </inertial>
    <visual name="camera_box">
      <origin xyz="-0.02 0 0"/>
      <geometry><box size="0.04 0.12 0.04"/></geometry>
      <material name="camera_grey"><color rgba="0.3 0.3 0.35 1"/></material>
    </visual>
  </link>
  <joint name="camera_tilt" type="revolute">
    <parent link="base_link"/>
    <child link="camera_link"/>
    <origin xyz="0.02 0 0.8698"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5235988" upper="1.0471976" effort="5" velocity="3"/>
    <dynamics damping="0.05"/>
  </joint>
</robot>
