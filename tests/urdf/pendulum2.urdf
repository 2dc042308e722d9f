<?xml version="1.0"?>
<!-- a 2-DOF arm in the x-z plane (both joints about y) -->
<robot name="pendulum2">
  <link name="base"/>
  <link name="l1">
    <inertial><origin xyz="0 0 -0.2" rpy="0 0 0"/><mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.001"/></inertial>
  </link>
  <link name="l2">
    <inertial><origin xyz="0 0 -0.15" rpy="0 0 0"/><mass value="0.7"/>
      <inertia ixx="0.006" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.001"/></inertial>
  </link>
  <link name="tip"/>
  <joint name="j1" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/><parent link="base"/><child link="l1"/>
    <axis xyz="0 1 0"/><limit lower="-2.5" upper="2.5" effort="20" velocity="2"/>
  </joint>
  <joint name="j2" type="revolute">
    <origin xyz="0 0 -0.4" rpy="0 0 0"/><parent link="l1"/><child link="l2"/>
    <axis xyz="0 1 0"/><limit lower="-2.5" upper="2.5" effort="20" velocity="2"/>
  </joint>
  <joint name="tip_frame" type="fixed"><origin xyz="0 0 -0.3" rpy="0 0 0"/><parent link="l2"/><child link="tip"/></joint>
</robot>
