<?xml version="1.0"?>
<!-- A 3D test tree: branches, a prismatic joint, rotated origins, skewed axes, full inertia
     tensors with products, inertial origins with rpy, a fixed joint carrying mass, and a
     massless intermediate link. Not a physical robot: it exercises every path of the compiler. -->
<robot name="tree3d">
  <link name="base">
    <inertial><origin xyz="0 0 0.05"/><mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>

  <joint name="yaw" type="continuous">
    <parent link="base"/><child link="trunk"/>
    <origin xyz="0.01 -0.02 0.1" rpy="0.1 -0.2 0.3"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="trunk">
    <inertial><origin xyz="0.02 0.01 0.3" rpy="0.3 0.2 -0.1"/><mass value="5.0"/>
      <inertia ixx="0.30" ixy="0.01" ixz="-0.02" iyy="0.40" iyz="0.03" izz="0.50"/></inertial>
  </link>

  <joint name="left_shoulder" type="revolute">
    <parent link="trunk"/><child link="left_upper"/>
    <origin xyz="0.0 0.2 0.5" rpy="1.2 0.0 -0.4"/>
    <axis xyz="1 1 0"/>
    <limit lower="-2" upper="2" effort="100" velocity="5"/>
  </joint>
  <link name="left_upper">
    <inertial><origin xyz="0 0 -0.15" rpy="0.05 0.1 0.2"/><mass value="1.5"/>
      <inertia ixx="0.02" ixy="-0.001" ixz="0.002" iyy="0.025" iyz="-0.0015" izz="0.01"/></inertial>
  </link>
  <joint name="left_slide" type="prismatic">
    <parent link="left_upper"/><child link="left_lower"/>
    <origin xyz="0.0 0.0 -0.3" rpy="0 0.5 0"/>
    <axis xyz="0.2 -0.3 1.0"/>
    <limit lower="-0.1" upper="0.1" effort="100" velocity="1"/>
  </joint>
  <link name="left_lower">
    <inertial><origin xyz="0.01 0 -0.1"/><mass value="0.8"/>
      <inertia ixx="0.008" ixy="0.0005" ixz="0" iyy="0.009" iyz="0.0004" izz="0.003"/></inertial>
  </link>
  <joint name="left_hand_mount" type="fixed">
    <parent link="left_lower"/><child link="left_hand"/>
    <origin xyz="0.0 0.05 -0.2" rpy="0.3 0.2 0.1"/>
  </joint>
  <link name="left_hand">
    <inertial><origin xyz="0 0.02 -0.03" rpy="0.4 0 0.2"/><mass value="0.4"/>
      <inertia ixx="0.001" ixy="0.0001" ixz="0.0002" iyy="0.0012" iyz="0" izz="0.0009"/></inertial>
  </link>

  <joint name="right_shoulder" type="revolute">
    <parent link="trunk"/><child link="right_connector"/>
    <origin xyz="0.0 -0.2 0.5" rpy="-1.2 0.1 0.4"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="100" velocity="5"/>
  </joint>
  <link name="right_connector"/>
  <joint name="right_twist" type="revolute">
    <parent link="right_connector"/><child link="right_arm"/>
    <origin xyz="0.0 -0.05 0.0" rpy="0 0 1.5707963267948966"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-2" upper="2" effort="100" velocity="5"/>
  </joint>
  <link name="right_arm">
    <inertial><origin xyz="0.0 0.0 -0.2" rpy="0 0.3 0"/><mass value="2.0"/>
      <inertia ixx="0.05" ixy="0.002" ixz="-0.003" iyy="0.06" iyz="0.001" izz="0.02"/></inertial>
  </link>

  <joint name="neck" type="revolute">
    <parent link="trunk"/><child link="head"/>
    <origin xyz="0.0 0.0 0.65"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="5"/>
  </joint>
  <link name="head">
    <inertial><origin xyz="0.03 0 0.1"/><mass value="3.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0.001" iyy="0.02" iyz="0" izz="0.015"/></inertial>
  </link>
</robot>
