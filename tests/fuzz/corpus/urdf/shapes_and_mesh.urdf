<?xml version="1.0"?>
<robot name="fuzz">
  <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
  <link name="base_footprint"/>
  <link name="base_link">
    <visual>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <geometry><box size="1.0 0.6 0.3"/></geometry>
      <material name="grey"/>
    </visual>
    <visual>
      <geometry><mesh filename="package://fuzz/box.stl" scale="0.2 0.2 0.2"/></geometry>
    </visual>
  </link>
  <link name="front_left_wheel">
    <visual>
      <origin xyz="0 0 0" rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.15" length="0.1"/></geometry>
      <material name="black"><color rgba="0 0 0 1"/></material>
    </visual>
  </link>
  <link name="sensor">
    <visual><geometry><sphere radius="0.05"/></geometry></visual>
  </link>
  <joint name="footprint" type="fixed">
    <parent link="base_footprint"/><child link="base_link"/>
    <origin xyz="0 0 0.1"/>
  </joint>
  <joint name="front_left_wheel_joint" type="continuous">
    <parent link="base_link"/><child link="front_left_wheel"/>
    <origin xyz="0.5 0.35 0"/><axis xyz="0 1 0"/>
  </joint>
  <joint name="sensor_joint" type="fixed">
    <parent link="base_link"/><child link="sensor"/>
    <origin xyz="0.4 0 0.5" rpy="0 0.2 0"/>
  </joint>
</robot>
