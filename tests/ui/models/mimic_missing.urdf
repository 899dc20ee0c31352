<?xml version="1.0"?>
<!-- A small tree with <mimic> joints: j2 follows j1 (x 0.5 + 0.1), the finger follows j1 (x -1). -->
<robot name="mimic_tree">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="a"/>
    <origin xyz="0 0 0.1" rpy="0.2 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="5"/>
  </joint>
  <link name="a"><inertial><origin xyz="0.1 0 0.2"/><mass value="2"/>
    <inertia ixx="0.02" ixy="0.001" ixz="0" iyy="0.025" iyz="0" izz="0.012"/></inertial></link>
  <joint name="j2" type="revolute">
    <parent link="a"/><child link="b"/>
    <origin xyz="0 0.1 0.4" rpy="0 0.3 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="5"/>
    <mimic joint="j1" multiplier="0.5" offset="0.1"/>
  </joint>
  <link name="b"><inertial><origin xyz="0 0 0.15"/><mass value="1"/>
    <inertia ixx="0.01" ixy="0" ixz="0.0005" iyy="0.01" iyz="0" izz="0.005"/></inertial></link>
  <joint name="j3" type="prismatic">
    <parent link="b"/><child link="c"/>
    <origin xyz="0 0 0.3"/><axis xyz="1 0 0"/>
    <limit lower="-0.2" upper="0.2" effort="10" velocity="1"/>
  </joint>
  <link name="c"><inertial><mass value="0.5"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <joint name="finger" type="revolute">
    <parent link="a"/><child link="d"/>
    <origin xyz="0.2 0 0.3"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="5"/>
    <mimic joint="ghost" multiplier="-1"/>
  </joint>
  <link name="d"><inertial><origin xyz="0 0.05 0"/><mass value="0.3"/>
    <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0003"/></inertial></link>
</robot>
