<?xml version="1.0"?>
<!-- Written by models/make_human.py (sources there): 75 kg, segment lengths for a 1.75 m stature; standing hip joint centres 0.929 m, vertex 1.668 m above the soles. Foot 0.2594 m long (0.0649 m behind the ankle), 0.0963 m wide. -->
<robot name="human">
  <link name="pelvis">
    <inertial>
      <origin xyz="0 0 0.0568971" rpy="0 0 0"/>
      <mass value="8.3775"/>
      <inertia ixx="0.0679614" ixy="0" ixz="0" iyy="0.0545526" iyz="0" izz="0.0619139"/>
    </inertial>
  </link>
  <link name="lumbar_flexion_link"/>
  <link name="lumbar_bending_link"/>
  <link name="trunk">
    <inertial>
      <origin xyz="0 0 0.223229" rpy="0 0 0"/>
      <mass value="36.8325"/>
      <inertia ixx="1.65623" ixy="0" ixz="0" iyy="1.28224" iyz="6.93889e-18" izz="0.526057"/>
    </inertial>
  </link>
  <link name="left_hip_flexion_link"/>
  <link name="left_hip_adduction_link"/>
  <link name="left_thigh">
    <inertial>
      <origin xyz="0 0 -0.173785" rpy="0 0 0"/>
      <mass value="10.62"/>
      <inertia ixx="0.207029" ixy="0" ixz="0" iyy="0.207029" iyz="0" izz="0.0424631"/>
    </inertial>
  </link>
  <link name="left_shank">
    <inertial>
      <origin xyz="0 0 -0.194521" rpy="0 0 0"/>
      <mass value="3.2475"/>
      <inertia ixx="0.0401872" ixy="0" ixz="0" iyy="0.0383183" iyz="0" izz="0.00655664"/>
    </inertial>
  </link>
  <link name="left_ankle_link"/>
  <link name="left_foot">
    <inertial>
      <origin xyz="0.0496817 0 -0.034125" rpy="0 0 0"/>
      <mass value="1.0275"/>
      <inertia ixx="0.00106336" ixy="0" ixz="0" iyy="0.00415115" iyz="0" izz="0.00456775"/>
    </inertial>
  </link>
  <link name="left_sole"/>
  <link name="right_hip_flexion_link"/>
  <link name="right_hip_adduction_link"/>
  <link name="right_thigh">
    <inertial>
      <origin xyz="0 0 -0.173785" rpy="0 0 0"/>
      <mass value="10.62"/>
      <inertia ixx="0.207029" ixy="0" ixz="0" iyy="0.207029" iyz="0" izz="0.0424631"/>
    </inertial>
  </link>
  <link name="right_shank">
    <inertial>
      <origin xyz="0 0 -0.194521" rpy="0 0 0"/>
      <mass value="3.2475"/>
      <inertia ixx="0.0401872" ixy="0" ixz="0" iyy="0.0383183" iyz="0" izz="0.00655664"/>
    </inertial>
  </link>
  <link name="right_ankle_link"/>
  <link name="right_foot">
    <inertial>
      <origin xyz="0.0496817 0 -0.034125" rpy="0 0 0"/>
      <mass value="1.0275"/>
      <inertia ixx="0.00106336" ixy="0" ixz="0" iyy="0.00415115" iyz="0" izz="0.00456775"/>
    </inertial>
  </link>
  <link name="right_sole"/>
  <joint name="lumbar_flexion" type="revolute">
    <parent link="pelvis"/>
    <child link="lumbar_flexion_link"/>
    <origin xyz="0 0 0.146453" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.436332" upper="1.39626" effort="250" velocity="20"/>
  </joint>
  <joint name="lumbar_bending" type="revolute">
    <parent link="lumbar_flexion_link"/>
    <child link="lumbar_bending_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.610865" upper="0.610865" effort="150" velocity="20"/>
  </joint>
  <joint name="lumbar_rotation" type="revolute">
    <parent link="lumbar_bending_link"/>
    <child link="trunk"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.785398" upper="0.785398" effort="80" velocity="20"/>
  </joint>
  <joint name="left_hip_flexion" type="revolute">
    <parent link="pelvis"/>
    <child link="left_hip_flexion_link"/>
    <origin xyz="0 0.09 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.523599" upper="2.0944" effort="250" velocity="20"/>
  </joint>
  <joint name="left_hip_adduction" type="revolute">
    <parent link="left_hip_flexion_link"/>
    <child link="left_hip_adduction_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-0.785398" upper="0.523599" effort="150" velocity="20"/>
  </joint>
  <joint name="left_hip_rotation" type="revolute">
    <parent link="left_hip_adduction_link"/>
    <child link="left_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-0.785398" upper="0.785398" effort="80" velocity="20"/>
  </joint>
  <joint name="left_knee" type="revolute">
    <parent link="left_thigh"/>
    <child link="left_shank"/>
    <origin xyz="0 0 -0.424383" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="2.35619" effort="250" velocity="20"/>
  </joint>
  <joint name="left_ankle_dorsiflexion" type="revolute">
    <parent link="left_shank"/>
    <child link="left_ankle_link"/>
    <origin xyz="0 0 -0.436244" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.872665" upper="0.349066" effort="200" velocity="20"/>
  </joint>
  <joint name="left_ankle_inversion" type="revolute">
    <parent link="left_ankle_link"/>
    <child link="left_foot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-0.261799" upper="0.610865" effort="50" velocity="20"/>
  </joint>
  <joint name="left_sole_joint" type="fixed">
    <parent link="left_foot"/>
    <child link="left_sole"/>
    <origin xyz="0 0 -0.06825" rpy="0 0 0"/>
  </joint>
  <joint name="right_hip_flexion" type="revolute">
    <parent link="pelvis"/>
    <child link="right_hip_flexion_link"/>
    <origin xyz="0 -0.09 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.523599" upper="2.0944" effort="250" velocity="20"/>
  </joint>
  <joint name="right_hip_adduction" type="revolute">
    <parent link="right_hip_flexion_link"/>
    <child link="right_hip_adduction_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.785398" upper="0.523599" effort="150" velocity="20"/>
  </joint>
  <joint name="right_hip_rotation" type="revolute">
    <parent link="right_hip_adduction_link"/>
    <child link="right_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.785398" upper="0.785398" effort="80" velocity="20"/>
  </joint>
  <joint name="right_knee" type="revolute">
    <parent link="right_thigh"/>
    <child link="right_shank"/>
    <origin xyz="0 0 -0.424383" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="2.35619" effort="250" velocity="20"/>
  </joint>
  <joint name="right_ankle_dorsiflexion" type="revolute">
    <parent link="right_shank"/>
    <child link="right_ankle_link"/>
    <origin xyz="0 0 -0.436244" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.872665" upper="0.349066" effort="200" velocity="20"/>
  </joint>
  <joint name="right_ankle_inversion" type="revolute">
    <parent link="right_ankle_link"/>
    <child link="right_foot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.261799" upper="0.610865" effort="50" velocity="20"/>
  </joint>
  <joint name="right_sole_joint" type="fixed">
    <parent link="right_foot"/>
    <child link="right_sole"/>
    <origin xyz="0 0 -0.06825" rpy="0 0 0"/>
  </joint>
</robot>
