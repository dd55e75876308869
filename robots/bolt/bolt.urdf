<?xml version="1.0" encoding="utf-8"?>
<!-- gaitlab Bolt: kinematics, masses, COM offsets, inertias and limits of ODRI Bolt
     (robot_properties_bolt, BSD-3-Clause; see ../../../shared/reference/robots/bolt). Differences: no meshes,
     primitive collision shapes. The upstream joint limits (+-10 rad, 1000 Nm, 1000 rad/s) are placeholders
     kept as they are: the upstream PyBullet simulation does not clip torques either.
     Collision: base box; shoulder, upper and lower leg boxes; foot sphere r = 0.025 (upstream foot offset)
     centred on the FOOT frame (the ankle). Joint order: FL_HAA, FL_HFE, FL_KFE, FR_HAA, FR_HFE, FR_KFE. -->
<robot name="bolt">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.61436936"/>
      <inertia ixx="0.00578574" ixy="0.0" ixz="0.0" iyy="0.01938108" iyz="0.0" izz="0.02476124"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.12 0.1 0.08"/></geometry>
    </collision>
  </link>
  <joint name="FL_HAA" type="revolute">
    <origin xyz="0 0.0636 0" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="FL_SHOULDER"/>
    <axis xyz="1 0 0"/>
    <limit lower="-10" upper="10" effort="1000" velocity="1000"/>
  </joint>
  <link name="FL_SHOULDER">
    <inertial>
      <origin xyz="0.01708256 -0.00446892 -0.01095830" rpy="0 0 0"/>
      <mass value="0.14004265"/>
      <inertia ixx="0.00007443" ixy="0.00000148" ixz="0.00002154" iyy="0.00013847" iyz="-0.00001096" izz="0.00009002"/>
    </inertial>
    <collision>
      <origin xyz="0.0 0.008 -0.02" rpy="0 0 0"/>
      <geometry><box size="0.05 0.03 0.05"/></geometry>
    </collision>
  </link>
  <joint name="FL_HFE" type="revolute">
    <origin xyz="0 0.0145 -0.0386" rpy="0 0 0"/>
    <parent link="FL_SHOULDER"/>
    <child link="FL_UPPER_LEG"/>
    <axis xyz="0 1 0"/>
    <limit lower="-10" upper="10" effort="1000" velocity="1000"/>
  </joint>
  <link name="FL_UPPER_LEG">
    <inertial>
      <origin xyz="0.00001377 0.01935853 -0.11870700" rpy="0 0 0"/>
      <mass value="0.14853845"/>
      <inertia ixx="0.00041107" ixy="0.00000000" ixz="0.00000009" iyy="0.00041193" iyz="-0.00004671" izz="0.00003024"/>
    </inertial>
    <collision>
      <origin xyz="0 0.0187 -0.1" rpy="0 0 0"/>
      <geometry><box size="0.02 0.02 0.16"/></geometry>
    </collision>
  </link>
  <joint name="FL_KFE" type="revolute">
    <origin xyz="0 0.0374 -0.2" rpy="0 0 0"/>
    <parent link="FL_UPPER_LEG"/>
    <child link="FL_LOWER_LEG"/>
    <axis xyz="0 1 0"/>
    <limit lower="-10" upper="10" effort="1000" velocity="1000"/>
  </joint>
  <link name="FL_LOWER_LEG">
    <inertial>
      <origin xyz="0.0 0.00836718 -0.11591877" rpy="0 0 0"/>
      <mass value="0.03117243"/>
      <inertia ixx="0.00011487" ixy="0.00000000" ixz="0.00000000" iyy="0.00011556" iyz="-0.00000190" izz="0.00000220"/>
    </inertial>
    <collision>
      <origin xyz="0 0.008 -0.09" rpy="0 0 0"/>
      <geometry><box size="0.015 0.015 0.15"/></geometry>
    </collision>
  </link>
  <joint name="FL_ANKLE" type="fixed">
    <origin xyz="0 0.008 -0.2" rpy="0 0 0"/>
    <parent link="FL_LOWER_LEG"/>
    <child link="FL_FOOT"/>
  </joint>
  <link name="FL_FOOT">
    <inertial>
      <origin xyz="0 0 0.00035767" rpy="0 0 0"/>
      <mass value="0.0"/>
      <inertia ixx="0.00000057" ixy="0.0" ixz="0.0" iyy="0.00000084" iyz="0.0" izz="0.00000053"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
  </link>
  <joint name="FR_HAA" type="revolute">
    <origin xyz="0 -0.0636 0" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="FR_SHOULDER"/>
    <axis xyz="1 0 0"/>
    <limit lower="-10" upper="10" effort="1000" velocity="1000"/>
  </joint>
  <link name="FR_SHOULDER">
    <inertial>
      <origin xyz="0.01708233 0.00447099 -0.01095846" rpy="0 0 0"/>
      <mass value="0.14004412"/>
      <inertia ixx="0.00007442" ixy="-0.00000148" ixz="0.00002154" iyy="0.00013848" iyz="0.00001095" izz="0.00009001"/>
    </inertial>
    <collision>
      <origin xyz="0.0 -0.008 -0.02" rpy="0 0 0"/>
      <geometry><box size="0.05 0.03 0.05"/></geometry>
    </collision>
  </link>
  <joint name="FR_HFE" type="revolute">
    <origin xyz="0 -0.0145 -0.0386" rpy="0 0 0"/>
    <parent link="FR_SHOULDER"/>
    <child link="FR_UPPER_LEG"/>
    <axis xyz="0 1 0"/>
    <limit lower="-10" upper="10" effort="1000" velocity="1000"/>
  </joint>
  <link name="FR_UPPER_LEG">
    <inertial>
      <origin xyz="-0.00001377 -0.01935853 -0.11870700" rpy="0 0 0"/>
      <mass value="0.14853845"/>
      <inertia ixx="0.00041107" ixy="0.00000000" ixz="-0.00000009" iyy="0.00041193" iyz="0.00004671" izz="0.00003024"/>
    </inertial>
    <collision>
      <origin xyz="0 -0.0187 -0.1" rpy="0 0 0"/>
      <geometry><box size="0.02 0.02 0.16"/></geometry>
    </collision>
  </link>
  <joint name="FR_KFE" type="revolute">
    <origin xyz="0 -0.0374 -0.2" rpy="0 0 0"/>
    <parent link="FR_UPPER_LEG"/>
    <child link="FR_LOWER_LEG"/>
    <axis xyz="0 1 0"/>
    <limit lower="-10" upper="10" effort="1000" velocity="1000"/>
  </joint>
  <link name="FR_LOWER_LEG">
    <inertial>
      <origin xyz="0.0 -0.00836718 -0.11591877" rpy="0 0 0"/>
      <mass value="0.03117243"/>
      <inertia ixx="0.00011487" ixy="0.00000000" ixz="0.00000000" iyy="0.00011556" iyz="0.00000190" izz="0.00000220"/>
    </inertial>
    <collision>
      <origin xyz="0 -0.008 -0.09" rpy="0 0 0"/>
      <geometry><box size="0.015 0.015 0.15"/></geometry>
    </collision>
  </link>
  <joint name="FR_ANKLE" type="fixed">
    <origin xyz="0 -0.008 -0.2" rpy="0 0 0"/>
    <parent link="FR_LOWER_LEG"/>
    <child link="FR_FOOT"/>
  </joint>
  <link name="FR_FOOT">
    <inertial>
      <origin xyz="0 0 0.00035767" rpy="0 0 0"/>
      <mass value="0.0"/>
      <inertia ixx="0.00000057" ixy="0.0" ixz="0.0" iyy="0.00000084" iyz="0.0" izz="0.00000053"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
  </link>
</robot>
