<?xml version="1.0"?>
<!-- implab 2-DOF planar SCARA (paper 001's simulation robot): two revolute joints about the
     vertical z axis, direct-drive torque motors, a vertical quill with a wrist F/T sensor and a
     tool tip. Every number is a documented choice (the paper prints none): see README.md.
     scara.xml is the same robot in MJCF, built from the same numbers. -->
<robot name="scara">
  <material name="dark_grey"><color rgba="0.30 0.32 0.35 1"/></material>
  <material name="white"><color rgba="0.92 0.92 0.92 1"/></material>
  <material name="sensor_black"><color rgba="0.15 0.15 0.16 1"/></material>
  <material name="tip_blue"><color rgba="0.15 0.45 0.85 1"/></material>

  <!-- fixed base column, 0.45 m high; its mass does not enter the dynamics of the arm -->
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.225" rpy="0 0 0"/>
      <mass value="40"/>
      <inertia ixx="0.819" ixy="0" ixz="0" iyy="0.819" iyz="0" izz="0.288"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.12" length="0.45"/></geometry>
      <material name="dark_grey"/>
    </visual>
  </link>

  <!-- joint 1: vertical axis on top of the column -->
  <joint name="joint_1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0 0 0.45" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="300" velocity="5"/>
    <dynamics damping="1.0" friction="0"/>
  </joint>

  <!-- link 1: l1 = 0.70 m, uniform box 0.70 x 0.16 x 0.10 m, 15 kg -->
  <link name="link_1">
    <inertial>
      <origin xyz="0.35 0 0" rpy="0 0 0"/>
      <mass value="15"/>
      <inertia ixx="0.0445" ixy="0" ixz="0" iyy="0.625" iyz="0" izz="0.6445"/>
    </inertial>
    <visual>
      <origin xyz="0.35 0 0" rpy="0 0 0"/>
      <geometry><box size="0.70 0.16 0.10"/></geometry>
      <material name="white"/>
    </visual>
  </link>

  <!-- joint 2: vertical axis at the end of link 1, link 2 hangs 0.10 m below link 1 -->
  <joint name="joint_2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0.7 0 -0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6179938779914944" upper="2.6179938779914944" effort="100" velocity="6"/>
    <dynamics damping="0.5" friction="0"/>
  </joint>

  <!-- link 2: l2 = 0.50 m, uniform box 0.50 x 0.12 x 0.08 m, 8 kg -->
  <link name="link_2">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="8"/>
      <inertia ixx="0.013866666666666666" ixy="0" ixz="0" iyy="0.17093333333333333" iyz="0" izz="0.17626666666666668"/>
    </inertial>
    <visual>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <geometry><box size="0.50 0.12 0.08"/></geometry>
      <material name="white"/>
    </visual>
  </link>

  <!-- quill + F/T sensor + tool: solid cylinder r = 0.03 m, 0.25 m long, 2 kg, hanging from the
       end of link 2 (no joint: the SCARA's z and roll axes are locked in this planar model) -->
  <joint name="quill_fixed" type="fixed">
    <parent link="link_2"/>
    <child link="quill"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
  </joint>
  <link name="quill">
    <inertial>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.010866666666666667" ixy="0" ixz="0" iyy="0.010866666666666667" iyz="0" izz="0.0009"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.25"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <visual>
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.02"/></geometry>
      <material name="sensor_black"/>
    </visual>
  </link>

  <!-- sensing origin of the wrist F/T sensor, 0.06 m below link 2; z points down, out of the
       flange towards the tool (implab's sensor convention), x along link 2 -->
  <joint name="ft_sensor_fixed" type="fixed">
    <parent link="quill"/>
    <child link="ft_sensor"/>
    <origin xyz="0 0 -0.06" rpy="3.141592653589793 0 0"/>
  </joint>
  <link name="ft_sensor"/>

  <!-- tool point: the tip 0.20 m below the sensing origin (world z = 0.45 - 0.10 - 0.26 = 0.09 m),
       same orientation as the sensor frame -->
  <joint name="tcp_fixed" type="fixed">
    <parent link="ft_sensor"/>
    <child link="tcp"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
  </joint>
  <link name="tcp">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.01"/></geometry>
      <material name="tip_blue"/>
    </visual>
  </link>
</robot>
