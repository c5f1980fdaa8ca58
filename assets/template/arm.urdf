<?xml version="1.0"?>
<!-- implab's template robot, the model the controller believes: the same arm as arm.xml (every
     number the same), a base yaw and three pitch joints, the AIDIN AFT200-D80 and a wiping pad.
     Link frames are the MJCF's body frames. -->
<robot name="template">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="4"/>
      <inertia ixx="0.009733333333333333" ixy="0" ixz="0" iyy="0.009733333333333333" iyz="0" izz="0.0128"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.1"/></geometry>
    </visual>
  </link>
  <joint name="joint_1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="150" velocity="3"/>
    <dynamics damping="1" friction="0"/>
  </joint>
  <link name="link_1">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.0034666666666666665" ixy="0" ixz="0" iyy="0.0034666666666666665" iyz="0" izz="0.0036"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.1"/></geometry>
    </visual>
  </link>
  <joint name="joint_2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="150" velocity="3"/>
    <dynamics damping="1" friction="0"/>
  </joint>
  <link name="link_2">
    <inertial>
      <origin xyz="0.175 0 0" rpy="0 0 0"/>
      <mass value="3"/>
      <inertia ixx="0.0018" ixy="0" ixz="0" iyy="0.031525" iyz="0" izz="0.031525"/>
    </inertial>
    <visual>
      <origin xyz="0.175 0 0" rpy="0 0 0"/>
      <geometry><box size="0.35 0.06 0.06"/></geometry>
    </visual>
  </link>
  <joint name="joint_3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0.35 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="2.6" effort="80" velocity="3"/>
    <dynamics damping="0.5" friction="0"/>
  </joint>
  <link name="link_3">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.0008333333333333334" ixy="0" ixz="0" iyy="0.015416666666666667" iyz="0" izz="0.015416666666666667"/>
    </inertial>
    <visual>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <geometry><box size="0.3 0.05 0.05"/></geometry>
    </visual>
  </link>
  <joint name="joint_4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="2.6" effort="30" velocity="4"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>
  <link name="link_4">
    <inertial>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.0003333333333333333" ixy="0" ixz="0" iyy="0.0005933333333333333" iyz="0" izz="0.0005933333333333333"/>
    </inertial>
    <visual>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <geometry><box size="0.08 0.05 0.05"/></geometry>
    </visual>
  </link>
  <!-- AIDIN AFT200-D80, robot side: the flange face at the end of link_4, z along the link -->
  <joint name="joint_aft200" type="fixed">
    <parent link="link_4"/>
    <child link="aft200"/>
    <origin xyz="0.08 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>
  <link name="aft200">
    <inertial>
      <origin xyz="0 0 0.005375" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="4.096302083333333e-05" ixy="0" ixz="0" iyy="4.096302083333333e-05" iyz="0" izz="8e-05"/>
    </inertial>
  </link>
  <!-- the sensing frame: the tool-side face centre, axes the flange's -->
  <joint name="joint_ft_sensor" type="fixed">
    <parent link="aft200"/>
    <child link="ft_sensor"/>
    <origin xyz="0 0 0.0215" rpy="0 0 0"/>
  </joint>
  <link name="ft_sensor"/>
  <!-- the tool the sensor weighs: AFT200 tool side, adapter and pad, one inertial -->
  <joint name="joint_wiper" type="fixed">
    <parent link="ft_sensor"/>
    <child link="wiper"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="wiper">
    <inertial>
      <origin xyz="0 0 0.015894228961093642" rpy="0 0 0"/>
      <mass value="0.43536280592892795"/>
      <inertia ixx="0.0002354346897258207" ixy="0" ixz="0" iyy="0.0002354346897258207" iyz="0" izz="0.00023541326266801756"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <geometry><box size="0.06 0.06 0.01"/></geometry>
    </visual>
  </link>
  <!-- the tool point: the pad's face centre -->
  <joint name="joint_tcp" type="fixed">
    <parent link="wiper"/>
    <child link="tcp"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
  </joint>
  <link name="tcp"/>
</robot>
