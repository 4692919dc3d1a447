<?xml version="1.0"?>
<!-- A 6-joint arm written from scratch for unified_ic's benchmarks and tests (no meshes:
     cylinders; UR-like kinematics, its own lengths and masses). Units: SI. -->
<robot name="six_joint_arm">
  <link name="base_link">
    <inertial><origin xyz="0 0 0.075" rpy="0 0 0"/><mass value="4"/>
      <inertia ixx="0.0124" ixy="0" ixz="0" iyy="0.0124" iyz="0" izz="0.0098"/></inertial>
    <collision><origin xyz="0 0 0.075" rpy="0 0 0"/><geometry><cylinder radius="0.07" length="0.15"/></geometry></collision>
  </link>
  <link name="shoulder_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="3"/>
      <inertia ixx="0.0063" ixy="0" ixz="0" iyy="0.0063" iyz="0" izz="0.0054"/></inertial>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.12"/></geometry></collision>
  </link>
  <link name="upper_arm_link">
    <inertial><origin xyz="0 0 0.2" rpy="0 0 0"/><mass value="4"/>
      <inertia ixx="0.0558333" ixy="0" ixz="0" iyy="0.0558333" iyz="0" izz="0.005"/></inertial>
    <collision><origin xyz="0 0 0.2" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.4"/></geometry></collision>
  </link>
  <link name="forearm_link">
    <inertial><origin xyz="0 0 0.175" rpy="0 0 0"/><mass value="2"/>
      <inertia ixx="0.0212167" ixy="0" ixz="0" iyy="0.0212167" iyz="0" izz="0.0016"/></inertial>
    <collision><origin xyz="0 0 0.175" rpy="0 0 0"/><geometry><cylinder radius="0.04" length="0.35"/></geometry></collision>
  </link>
  <link name="wrist_1_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.8"/>
      <inertia ixx="0.000986667" ixy="0" ixz="0" iyy="0.00064" iyz="0" izz="0.000986667"/></inertial>
    <collision><origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.04" length="0.1"/></geometry></collision>
  </link>
  <link name="wrist_2_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.8"/>
      <inertia ixx="0.000986667" ixy="0" ixz="0" iyy="0.000986667" iyz="0" izz="0.00064"/></inertial>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.04" length="0.1"/></geometry></collision>
  </link>
  <link name="wrist_3_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.3"/>
      <inertia ixx="0.00021" ixy="0" ixz="0" iyy="0.00024" iyz="0" izz="0.00021"/></inertial>
    <collision><origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.04" length="0.06"/></geometry></collision>
  </link>
  <link name="flange">
    <inertial><origin xyz="0 0 0.005" rpy="0 0 0"/><mass value="0.05"/>
      <inertia ixx="1.5e-05" ixy="0" ixz="0" iyy="1.5e-05" iyz="0" izz="2.5e-05"/></inertial>
  </link>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/><child link="shoulder_link"/>
    <origin xyz="0 0 0.15" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185" upper="6.283185" effort="150" velocity="3.14"/>
  </joint>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/><child link="upper_arm_link"/>
    <origin xyz="0 0.10 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-6.283185" upper="6.283185" effort="150" velocity="3.14"/>
  </joint>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/><child link="forearm_link"/>
    <origin xyz="0 -0.09 0.40" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3.141593" upper="3.141593" effort="80" velocity="3.14"/>
  </joint>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/><child link="wrist_1_link"/>
    <origin xyz="0 0 0.35" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-6.283185" upper="6.283185" effort="25" velocity="3.14"/>
  </joint>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/><child link="wrist_2_link"/>
    <origin xyz="0 0.08 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185" upper="6.283185" effort="25" velocity="3.14"/>
  </joint>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/><child link="wrist_3_link"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-6.283185" upper="6.283185" effort="25" velocity="3.14"/>
  </joint>
  <joint name="flange_joint" type="fixed">
    <parent link="wrist_3_link"/><child link="flange"/>
    <origin xyz="0 0.03 0" rpy="-1.5707963267948966 0 0"/>
  </joint>
</robot>
