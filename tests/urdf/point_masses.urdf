<?xml version="1.0"?>
<!-- a 3-DOF arm as published URDFs come: l2 a point mass (zero inertia, as iCub's l_wrist_1), l3 a thin
     rod (one principal moment 0), and an off-chain sensor merged into l1 whose inertia is round-off
     alone (ixz = 2.4e-35: principal moments ±2.4e-35, as iCub's head) -->
<robot name="point_masses">
  <link name="base"/>
  <link name="l1">
    <inertial><origin xyz="0.05 0 0.1" rpy="0 0 0"/><mass value="1.2"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.012" iyz="0" izz="0.004"/></inertial>
  </link>
  <link name="sensor">
    <inertial><origin xyz="0.02 0.01 0" rpy="0 0 0"/><mass value="0.3"/>
      <inertia ixx="0" ixy="0" ixz="2.4e-35" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
  <link name="l2">
    <inertial><origin xyz="0.25 0 0" rpy="0 0 0"/><mass value="0.8"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
  <link name="l3">
    <inertial><origin xyz="0.1 0 0" rpy="0 0 0"/><mass value="0.4"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.0013" iyz="0" izz="0.0013"/></inertial>
  </link>
  <link name="tip"/>
  <joint name="j1" type="revolute">
    <origin xyz="0 0 0.2" rpy="0 0 0"/><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-2.5" upper="2.5" effort="40" velocity="2"/>
  </joint>
  <joint name="sensor_mount" type="fixed">
    <origin xyz="0 0.05 0.15" rpy="0.3 0 0"/><parent link="l1"/><child link="sensor"/>
  </joint>
  <joint name="j2" type="revolute">
    <origin xyz="0 0 0.2" rpy="1.5708 0 0"/><parent link="l1"/><child link="l2"/>
    <axis xyz="0 0 1"/><limit lower="-2.5" upper="2.5" effort="40" velocity="2"/>
  </joint>
  <joint name="j3" type="revolute">
    <origin xyz="0.5 0 0" rpy="0 0 0"/><parent link="l2"/><child link="l3"/>
    <axis xyz="0 0 1"/><limit lower="-2.5" upper="2.5" effort="40" velocity="2"/>
  </joint>
  <joint name="tip_frame" type="fixed"><origin xyz="0.2 0 0" rpy="0 0 0"/><parent link="l3"/><child link="tip"/></joint>
</robot>
