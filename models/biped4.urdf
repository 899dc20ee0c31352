<?xml version="1.0"?>
<!--
  The planar four-link biped of the PGM/DGM paper, Table I (total mass 75 kg, height 1.8 m).

  Conventions (ROS REP-103): x forward, z up; the sagittal plane is x-z. Every joint turns about
  axis 0 -1 0, so a positive angle turns +x toward +z: q is the paper's DH theta unchanged
  (theta_1 = pi/2 is the stance leg upright). The root link is the stance foot, fixed to the
  ground, its origin at the stance ankle. Point masses sit at c_i * l_i from the proximal joint;
  the upper-body mass m_2 sits 0.005 m along the hip link (c_2 * l_2) and 0.4 m perpendicular to
  it (the paper's local y_2, here z), rigidly attached to link 2.
-->
<robot name="biped4">
  <link name="stance_foot"/>

  <joint name="stance_ankle" type="revolute">
    <parent link="stance_foot"/>
    <child link="stance_leg"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="1000" velocity="20"/>
  </joint>
  <link name="stance_leg">
    <!-- l1 = 0.90, c1 = 0.674 -->
    <inertial>
      <origin xyz="0.6066 0 0"/>
      <mass value="13.9"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

  <joint name="stance_hip" type="revolute">
    <parent link="stance_leg"/>
    <child link="pelvis"/>
    <origin xyz="0.9 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="2000" velocity="20"/>
  </joint>
  <link name="pelvis">
    <!-- l2 = 0.01, c2 = 0.5; torso mass 0.4 m above the hip link (local y2) -->
    <inertial>
      <origin xyz="0.005 0 0.4"/>
      <mass value="47.2"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="torso_joint" type="fixed">
    <parent link="pelvis"/>
    <child link="torso"/>
    <origin xyz="0.005 0 0.4"/>
  </joint>
  <!-- A massless frame at the torso point mass m2 (Figs 9, 13). -->
  <link name="torso"/>

  <joint name="swing_hip" type="revolute">
    <parent link="pelvis"/>
    <child link="swing_thigh"/>
    <origin xyz="0.01 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="2000" velocity="20"/>
  </joint>
  <link name="swing_thigh">
    <!-- l3 = 0.43, c3 = 0.445 -->
    <inertial>
      <origin xyz="0.19135 0 0"/>
      <mass value="10.6"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

  <joint name="swing_knee" type="revolute">
    <parent link="swing_thigh"/>
    <child link="swing_shank"/>
    <origin xyz="0.43 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159" upper="0" effort="2000" velocity="20"/>
  </joint>
  <link name="swing_shank">
    <!-- l4 = 0.47, c4 = 0.405 -->
    <inertial>
      <origin xyz="0.19035 0 0"/>
      <mass value="3.3"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

  <joint name="swing_ankle_joint" type="fixed">
    <parent link="swing_shank"/>
    <child link="swing_ankle"/>
    <origin xyz="0.47 0 0"/>
  </joint>
  <!-- The swing ankle, the paper's p_4 (constraints 24-25). -->
  <link name="swing_ankle"/>
</robot>
