<?xml version="1.0"?>
<!-- the third joint turns about the upper arm's own axis; the tip (the elbow) on that axis -->
<robot name="roll_arm">
  <link name="base"/>
  <link name="shoulder">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1.0"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/></inertial>
  </link>
  <link name="upper">
    <inertial><origin xyz="0 0 0.15" rpy="0 0 0"/><mass value="1.5"/>
      <inertia ixx="0.012" ixy="0" ixz="0" iyy="0.012" iyz="0" izz="0.002"/></inertial>
  </link>
  <link name="roll">
    <inertial><origin xyz="0 0 0.1" rpy="0 0 0"/><mass value="0.8"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.001"/></inertial>
  </link>
  <link name="elbow"/>
  <joint name="shoulder_yaw" type="revolute">
    <origin xyz="0 0 0.3" rpy="0 0 0"/><parent link="base"/><child link="shoulder"/>
    <axis xyz="0 0 1"/><limit lower="-2.5" upper="2.5" effort="20" velocity="2"/>
  </joint>
  <joint name="shoulder_pitch" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/><parent link="shoulder"/><child link="upper"/>
    <axis xyz="0 1 0"/><limit lower="-2.0" upper="2.0" effort="20" velocity="2"/>
  </joint>
  <joint name="upper_arm_roll" type="revolute">
    <origin xyz="0 0 0.3" rpy="0 0 0"/><parent link="upper"/><child link="roll"/>
    <axis xyz="0 0 1"/><limit lower="-2.5" upper="2.5" effort="20" velocity="2"/>
  </joint>
  <joint name="elbow_frame" type="fixed"><origin xyz="0 0 0.25" rpy="0 0 0"/><parent link="roll"/><child link="elbow"/></joint>
</robot>
