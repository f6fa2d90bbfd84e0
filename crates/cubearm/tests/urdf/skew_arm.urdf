<?xml version="1.0"?>
<!-- A made-up arm exercising every case of the URDF import: a tilted base, non-unit and skew
     axes, a prismatic and a continuous joint, exactly parallel and intersecting axes, fixed links
     with bodies (merged), an off-chain gripper (a prismatic finger, a mimic finger, a fixed
     camera), inertias with rotated origins, and box, cylinder and sphere collision shapes. -->
<robot name="skew_arm">
  <link name="world"/>
  <link name="base">
    <inertial><origin xyz="0 0 0.05" rpy="0 0 0.3"/><mass value="4"/>
      <inertia ixx="0.02" ixy="0.001" ixz="0" iyy="0.03" iyz="0" izz="0.04"/></inertial>
    <collision><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.08" length="0.1"/></geometry></collision>
  </link>
  <joint name="mount" type="fixed">
    <parent link="world"/><child link="base"/>
    <origin xyz="0.1 -0.2 0.3" rpy="0.05 -0.1 0.7"/>
  </joint>

  <link name="l1">
    <inertial><origin xyz="0.01 0.02 0.1" rpy="0.2 0.1 -0.3"/><mass value="3"/>
      <inertia ixx="0.03" ixy="-0.002" ixz="0.001" iyy="0.025" iyz="0.0005" izz="0.01"/></inertial>
    <collision><origin xyz="0 0 0.1" rpy="0.1 0 0"/><geometry><box size="0.1 0.12 0.2"/></geometry></collision>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.12" rpy="0.02 0.03 0"/><axis xyz="0.3 0.2 1"/>
    <limit lower="-2.5" upper="2.5" effort="80" velocity="2.1"/>
    <dynamics damping="0.7" friction="1.2"/>
  </joint>

  <link name="l2">
    <inertial><origin xyz="0.1 0 0"/><mass value="2"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <collision><origin xyz="0.1 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.04" length="0.25"/></geometry></collision>
  </link>
  <joint name="j2" type="prismatic">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0.05 0.03 0.25" rpy="0.4 -0.2 0.1"/><axis xyz="1 0 0.2"/>
    <limit lower="-0.1" upper="0.3" effort="300" velocity="0.5"/>
  </joint>

  <link name="l3">
    <inertial><origin xyz="0 0.1 0.02" rpy="0.5 0.4 0.3"/><mass value="1.5"/>
      <inertia ixx="0.006" ixy="0.0002" ixz="-0.0001" iyy="0.002" iyz="0.0003" izz="0.006"/></inertial>
  </link>
  <joint name="j3" type="continuous">
    <parent link="l2"/><child link="l3"/>
    <origin xyz="0.2 0.07 -0.04" rpy="1.1 0.3 -0.6"/><axis xyz="0 1 0"/>
    <limit effort="40" velocity="3"/>
  </joint>

  <!-- a fixed link on the chain: merged into l3 -->
  <link name="l3_cover">
    <inertial><origin xyz="0 0.05 0.05"/><mass value="0.4"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0004"/></inertial>
    <collision><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <joint name="cover" type="fixed">
    <parent link="l3"/><child link="l3_cover"/>
    <origin xyz="0.03 0.2 0" rpy="0 0 0.9"/>
  </joint>

  <!-- j4 parallel to j3 (same axis direction, the frame only translated) -->
  <link name="l4">
    <inertial><origin xyz="0.12 0 0"/><mass value="1.2"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/></inertial>
    <collision><origin xyz="0.12 0 0"/><geometry><box size="0.24 0.05 0.05"/></geometry></collision>
  </link>
  <joint name="j4" type="revolute">
    <parent link="l3_cover"/><child link="l4"/>
    <origin xyz="0.3 0.1 0.05" rpy="0 0 -0.9"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="30" velocity="3"/>
  </joint>

  <!-- j5 intersects j4's axis (origin on it, axis across it) -->
  <link name="l5">
    <inertial><origin xyz="0 0 0.03"/><mass value="0.6"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0003"/></inertial>
    <collision><origin xyz="0 0 0.03"/><geometry><cylinder radius="0.03" length="0.08"/></geometry></collision>
  </link>
  <joint name="j5" type="revolute">
    <parent link="l4"/><child link="l5"/>
    <origin xyz="0 0.15 0" rpy="0.3 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="4"/>
  </joint>

  <!-- the gripper: palm fixed, one prismatic finger, one mimic finger, a camera -->
  <link name="palm">
    <inertial><origin xyz="0 0 0.02"/><mass value="0.5"/>
      <inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0002"/></inertial>
    <collision><origin xyz="0 0 0.02"/><geometry><box size="0.08 0.06 0.04"/></geometry></collision>
  </link>
  <joint name="palm_joint" type="fixed">
    <parent link="l5"/><child link="palm"/>
    <origin xyz="0 0 0.08" rpy="0 0 0.4"/>
  </joint>
  <link name="finger_a">
    <inertial><origin xyz="0 0 0.02"/><mass value="0.05"/>
      <inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="5e-6"/></inertial>
    <collision><origin xyz="0 0 0.02"/><geometry><box size="0.01 0.02 0.04"/></geometry></collision>
  </link>
  <joint name="finger_a_joint" type="prismatic">
    <parent link="palm"/><child link="finger_a"/>
    <origin xyz="0 0 0.04"/><axis xyz="0 1 0"/>
    <limit lower="0.005" upper="0.04" effort="20" velocity="0.2"/>
  </joint>
  <link name="finger_b">
    <inertial><origin xyz="0 0 0.02"/><mass value="0.05"/>
      <inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="5e-6"/></inertial>
  </link>
  <joint name="finger_b_joint" type="prismatic">
    <parent link="palm"/><child link="finger_b"/>
    <origin xyz="0 0 0.04"/><axis xyz="0 -1 0"/>
    <limit lower="0.005" upper="0.04" effort="20" velocity="0.2"/>
    <mimic joint="finger_a_joint" multiplier="1" offset="0.001"/>
  </joint>
  <link name="camera">
    <inertial><mass value="0.1"/>
      <inertia ixx="2e-5" ixy="0" ixz="0" iyy="2e-5" iyz="0" izz="2e-5"/></inertial>
  </link>
  <joint name="camera_joint" type="fixed">
    <parent link="l4"/><child link="camera"/>
    <origin xyz="0.1 0 0.04" rpy="0 -0.5 0"/>
  </joint>
  <link name="tcp"/>
  <joint name="tcp_joint" type="fixed">
    <parent link="palm"/><child link="tcp"/>
    <origin xyz="0.01 0 0.12" rpy="0.1 0.2 0.3"/>
  </joint>
</robot>
