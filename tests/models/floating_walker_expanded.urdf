<?xml version="1.0"?>
<!-- floating_walker.urdf with its floating joint written out as the documented chain. -->
<robot name="floating_walker_expanded">
  <link name="world"/>
  <joint name="base_x" type="prismatic"><parent link="world"/><child link="base_x_link"/><origin xyz="0.1 -0.2 0.9" rpy="0 0 0.3"/><axis xyz="1 0 0"/><limit effort="0" velocity="0"/></joint>
  <link name="base_x_link"/>
  <joint name="base_y" type="prismatic"><parent link="base_x_link"/><child link="base_y_link"/><axis xyz="0 1 0"/><limit effort="0" velocity="0"/></joint>
  <link name="base_y_link"/>
  <joint name="base_z" type="prismatic"><parent link="base_y_link"/><child link="base_z_link"/><axis xyz="0 0 1"/><limit effort="0" velocity="0"/></joint>
  <link name="base_z_link"/>
  <joint name="base_yaw" type="continuous"><parent link="base_z_link"/><child link="base_yaw_link"/><axis xyz="0 0 1"/></joint>
  <link name="base_yaw_link"/>
  <joint name="base_pitch" type="continuous"><parent link="base_yaw_link"/><child link="base_pitch_link"/><axis xyz="0 1 0"/></joint>
  <link name="base_pitch_link"/>
  <joint name="base_roll" type="continuous"><parent link="base_pitch_link"/><child link="pelvis"/><axis xyz="1 0 0"/></joint>
  <link name="pelvis"><inertial><origin xyz="0.01 0 0.1" rpy="0.1 -0.05 0.2"/><mass value="10.0"/><inertia ixx="0.15" ixy="0.002" ixz="-0.003" iyy="0.12" iyz="0.001" izz="0.1"/></inertial></link>
  <joint name="left_hip_roll" type="revolute"><parent link="pelvis"/><child link="left_hip"/><origin xyz="0 0.1 -0.05" rpy="0 0 0"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="100" velocity="10"/></joint>
  <link name="left_hip"><inertial><origin xyz="0 0 -0.02" rpy="0.1 -0.05 0.2"/><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <joint name="left_hip_pitch" type="revolute"><parent link="left_hip"/><child link="left_thigh"/><origin xyz="0 0 -0.04"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="100" velocity="10"/></joint>
  <link name="left_thigh"><inertial><origin xyz="0.01 0 -0.2" rpy="0.1 -0.05 0.2"/><mass value="4.0"/><inertia ixx="0.06" ixy="0.001" ixz="-0.002" iyy="0.06" iyz="0.0005" izz="0.01"/></inertial></link>
  <joint name="left_knee" type="revolute"><parent link="left_thigh"/><child link="left_shank"/><origin xyz="0 0 -0.4"/><axis xyz="0 1 0"/><limit lower="0" upper="2.5" effort="100" velocity="10"/></joint>
  <link name="left_shank"><inertial><origin xyz="0 0.005 -0.2" rpy="0.1 -0.05 0.2"/><mass value="2.5"/><inertia ixx="0.04" ixy="0" ixz="0.001" iyy="0.04" iyz="0" izz="0.005"/></inertial></link>
  <joint name="left_ankle" type="revolute"><parent link="left_shank"/><child link="left_foot"/><origin xyz="0 0 -0.4"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="100" velocity="10"/></joint>
  <link name="left_foot"><inertial><origin xyz="0.05 0 -0.04" rpy="0.1 -0.05 0.2"/><mass value="1.0"/><inertia ixx="0.002" ixy="0" ixz="0.0003" iyy="0.006" iyz="0" izz="0.007"/></inertial></link>
  <joint name="left_sole_joint" type="fixed"><parent link="left_foot"/><child link="left_sole"/><origin xyz="0.03 0 -0.07"/></joint>
  <link name="left_sole"/>
  <joint name="right_hip_roll" type="revolute"><parent link="pelvis"/><child link="right_hip"/><origin xyz="0 -0.1 -0.05" rpy="0 0 0"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="100" velocity="10"/></joint>
  <link name="right_hip"><inertial><origin xyz="0 0 -0.02" rpy="0.1 -0.05 0.2"/><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <joint name="right_hip_pitch" type="revolute"><parent link="right_hip"/><child link="right_thigh"/><origin xyz="0 0 -0.04"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="100" velocity="10"/></joint>
  <link name="right_thigh"><inertial><origin xyz="0.01 0 -0.2" rpy="0.1 -0.05 0.2"/><mass value="4.0"/><inertia ixx="0.06" ixy="0.001" ixz="-0.002" iyy="0.06" iyz="0.0005" izz="0.01"/></inertial></link>
  <joint name="right_knee" type="revolute"><parent link="right_thigh"/><child link="right_shank"/><origin xyz="0 0 -0.4"/><axis xyz="0 1 0"/><limit lower="0" upper="2.5" effort="100" velocity="10"/></joint>
  <link name="right_shank"><inertial><origin xyz="0 0.005 -0.2" rpy="0.1 -0.05 0.2"/><mass value="2.5"/><inertia ixx="0.04" ixy="0" ixz="0.001" iyy="0.04" iyz="0" izz="0.005"/></inertial></link>
  <joint name="right_ankle" type="revolute"><parent link="right_shank"/><child link="right_foot"/><origin xyz="0 0 -0.4"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="100" velocity="10"/></joint>
  <link name="right_foot"><inertial><origin xyz="0.05 0 -0.04" rpy="0.1 -0.05 0.2"/><mass value="1.0"/><inertia ixx="0.002" ixy="0" ixz="0.0003" iyy="0.006" iyz="0" izz="0.007"/></inertial></link>
  <joint name="right_sole_joint" type="fixed"><parent link="right_foot"/><child link="right_sole"/><origin xyz="0.03 0 -0.07"/></joint>
  <link name="right_sole"/>
</robot>
