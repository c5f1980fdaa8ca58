<?xml version="1.0"?>
<!-- Doosan Robotics M1013 + AIDIN AFT200-D80 F/T sensor + wiping tool (implab). See README.md for sources and assumptions. -->
<robot name="m1013">
  <material name="dark_grey"><color rgba="0.35 0.37 0.40 1"/></material>
  <material name="white"><color rgba="0.92 0.92 0.92 1"/></material>
  <material name="flange_grey"><color rgba="0.55 0.57 0.60 1"/></material>
  <material name="sensor_black"><color rgba="0.15 0.15 0.16 1"/></material>
  <material name="aluminium"><color rgba="0.77 0.78 0.80 1"/></material>
  <material name="pad_blue"><color rgba="0.15 0.45 0.85 1"/></material>
  <link name="base_link">
    <inertial>
      <origin xyz="-3.4e-05 -0.004815 0.048482" rpy="0 0 0"/>
      <mass value="4.12"/>
      <inertia ixx="0.016331" ixy="-6.4837e-06" ixz="2.0048e-06" iyy="0.014945" iyz="-0.00051686" izz="0.022577"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0279" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0912" length="0.0558"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0279" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0912" length="0.0558"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 -0.215 0.0225" rpy="0 0 0"/>
      <geometry><box size="0.09 0.268 0.045"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0 -0.215 0.0225" rpy="0 0 0"/>
      <geometry><box size="0.09 0.268 0.045"/></geometry>
    </collision>
  </link>
  <link name="link_1">
    <inertial>
      <origin xyz="0.000119 0.0428 -0.006383" rpy="0 0 0"/>
      <mass value="7.8"/>
      <inertia ixx="0.04506" ixy="4.1126e-05" ixz="-5.2533e-05" iyy="0.029679" iyz="-0.0019959" izz="0.047056"/>
    </inertial>
    <visual>
      <origin xyz="0 0.0107 0.0141" rpy="0 0 0"/>
      <geometry><cylinder radius="0.085" length="0.0576"/></geometry>
      <material name="white"/>
    </visual>
    <visual>
      <origin xyz="0 0.0107 -0.0147" rpy="0 0 0"/>
      <geometry><sphere radius="0.085"/></geometry>
      <material name="white"/>
    </visual>
    <visual>
      <origin xyz="0 0.0107 0.0429" rpy="0 0 0"/>
      <geometry><sphere radius="0.085"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0.0107 0.0141" rpy="0 0 0"/>
      <geometry><cylinder radius="0.085" length="0.0576"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.0107 -0.0147" rpy="0 0 0"/>
      <geometry><sphere radius="0.085"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.0107 0.0429" rpy="0 0 0"/>
      <geometry><sphere radius="0.085"/></geometry>
    </collision>
  </link>
  <link name="link_2">
    <inertial>
      <origin xyz="0.25973 -5.3e-05 0.15782" rpy="0 0 0"/>
      <mass value="10.83"/>
      <inertia ixx="0.037586" ixy="-0.00036999" ixz="-0.0069927" iyy="0.84943" iyz="4.0201e-05" izz="0.85021"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1781" rpy="0 0 0"/>
      <geometry><cylinder radius="0.081" length="0.2196"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.1781" rpy="0 0 0"/>
      <geometry><cylinder radius="0.081" length="0.2196"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.3175 0 0.1625" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.5"/></geometry>
      <material name="white"/>
    </visual>
    <visual>
      <origin xyz="0.0675 0 0.1625" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="white"/>
    </visual>
    <visual>
      <origin xyz="0.5675 0 0.1625" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.3175 0 0.1625" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.5"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.0675 0 0.1625" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.5675 0 0.1625" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.62 0 0.17825" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.1925"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.62 0 0.17825" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.1925"/></geometry>
    </collision>
  </link>
  <link name="link_3">
    <inertial>
      <origin xyz="-1.5e-05 -0.006702 0.044608" rpy="0 0 0"/>
      <mass value="3.68"/>
      <inertia ixx="0.018748" ixy="7.8071e-06" ixz="-5.0324e-06" iyy="0.018972" iyz="-0.00099342" izz="0.011502"/>
    </inertial>
    <visual>
      <origin xyz="0 0.0065 0.0132" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.066" length="0.048"/></geometry>
      <material name="white"/>
    </visual>
    <visual>
      <origin xyz="0 0.0305 0.0132" rpy="0 0 0"/>
      <geometry><sphere radius="0.066"/></geometry>
      <material name="white"/>
    </visual>
    <visual>
      <origin xyz="0 -0.0175 0.0132" rpy="0 0 0"/>
      <geometry><sphere radius="0.066"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0.0065 0.0132" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.066" length="0.048"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.0305 0.0132" rpy="0 0 0"/>
      <geometry><sphere radius="0.066"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.0175 0.0132" rpy="0 0 0"/>
      <geometry><sphere radius="0.066"/></geometry>
    </collision>
  </link>
  <link name="link_4">
    <inertial>
      <origin xyz="7.1e-05 0.091879 -0.18252" rpy="0 0 0"/>
      <mass value="3.82"/>
      <inertia ixx="0.19063" ixy="-1.8037e-05" ixz="-3.8576e-05" iyy="0.17268" iyz="-0.052996" izz="0.030386"/>
    </inertial>
    <visual>
      <origin xyz="0 0.0755 -0.244" rpy="-0.3899178639308521 0 0"/>
      <geometry><cylinder radius="0.05" length="0.39462007"/></geometry>
      <material name="white"/>
    </visual>
    <visual>
      <origin xyz="0 0.0005 -0.4265" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="white"/>
    </visual>
    <visual>
      <origin xyz="0 0.1505 -0.0615" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0.0755 -0.244" rpy="-0.3899178639308521 0 0"/>
      <geometry><cylinder radius="0.05" length="0.39462007"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.0005 -0.4265" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.1505 -0.0615" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0.1618 0" rpy="-1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.057" length="0.1636"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0.1618 0" rpy="-1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.057" length="0.1636"/></geometry>
    </collision>
  </link>
  <link name="link_5">
    <inertial>
      <origin xyz="-0.000273 0.003651 0.032088" rpy="0 0 0"/>
      <mass value="2.82"/>
      <inertia ixx="0.015583" ixy="2.135e-05" ixz="-5.1895e-06" iyy="0.011519" iyz="0.00042553" izz="0.0088671"/>
    </inertial>
    <visual>
      <origin xyz="0 0.0175 0.0135" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.048"/></geometry>
      <material name="white"/>
    </visual>
    <visual>
      <origin xyz="0 0.0415 0.0135" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="white"/>
    </visual>
    <visual>
      <origin xyz="0 -0.0065 0.0135" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0.0175 0.0135" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.048"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.0415 0.0135" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.0065 0.0135" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
  </link>
  <link name="link_6">
    <inertial>
      <origin xyz="-0.000292 7e-06 -0.0539" rpy="0 0 0"/>
      <mass value="1.16"/>
      <inertia ixx="0.0048282" ixy="4.1298e-06" ixz="6.9879e-06" iyy="0.0059519" iyz="4.252e-06" izz="0.0061263"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.02975" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0455" length="0.0595"/></geometry>
      <material name="flange_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.02975" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0455" length="0.0595"/></geometry>
    </collision>
  </link>
  <joint name="joint_1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0 0 0.1525" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="346" velocity="2.0944"/>
    <dynamics damping="5" friction="2"/>
  </joint>
  <joint name="joint_2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0 0.0345 0" rpy="0 -1.5707963267948966 -1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="346" velocity="2.0944"/>
    <dynamics damping="5" friction="2"/>
  </joint>
  <joint name="joint_3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0.62 0 0" rpy="0 0 1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.7925" upper="2.7925" effort="163" velocity="3.1416"/>
    <dynamics damping="3" friction="1"/>
  </joint>
  <joint name="joint_4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0 -0.559 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="50" velocity="3.927"/>
    <dynamics damping="1" friction="0.5"/>
  </joint>
  <joint name="joint_5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="50" velocity="3.927"/>
    <dynamics damping="1" friction="0.5"/>
  </joint>
  <joint name="joint_6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0 -0.121 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="50" velocity="3.927"/>
    <dynamics damping="1" friction="0.5"/>
  </joint>
  <!-- AIDIN AFT200-D80 robot side (flange face = link_6 origin; tool extends along link_6 +z) -->
  <link name="aft200">
    <inertial>
      <origin xyz="0 0 0.005375" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="4.096302083333333e-05" ixy="0" ixz="0" iyy="4.096302083333333e-05" iyz="0" izz="8e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.005375" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.01075"/></geometry>
      <material name="sensor_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.005375" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.01075"/></geometry>
    </collision>
  </link>
  <joint name="joint_aft200" type="fixed">
    <parent link="link_6"/>
    <child link="aft200"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- sensing origin: ASSUMED at the tool-side face centre, axes = flange axes (real offset is in an unpublished drawing) -->
  <link name="ft_sensor"/>
  <joint name="joint_ft_sensor" type="fixed">
    <parent link="aft200"/>
    <child link="ft_sensor"/>
    <origin xyz="0 0 0.0215" rpy="0 0 0"/>
  </joint>
  <!-- wiping tool: AFT200 tool-side half + aluminium adapter + contact pad; one combined inertial -->
  <link name="wiper">
    <inertial>
      <origin xyz="0 0 0.015894228961093642" rpy="0 0 0"/>
      <mass value="0.43536280592892795"/>
      <inertia ixx="0.0002354346897258207" ixy="0" ixz="0" iyy="0.0002354346897258207" iyz="0" izz="0.00023541326266801756"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.005375" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.01075"/></geometry>
      <material name="sensor_black"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.04"/></geometry>
      <material name="aluminium"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <geometry><box size="0.06 0.06 0.01"/></geometry>
      <material name="pad_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.005375" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.01075"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.04"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <geometry><box size="0.06 0.06 0.01"/></geometry>
    </collision>
  </link>
  <joint name="joint_wiper" type="fixed">
    <parent link="ft_sensor"/>
    <child link="wiper"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- tool point: pad face centre -->
  <link name="tcp"/>
  <joint name="joint_tcp" type="fixed">
    <parent link="wiper"/>
    <child link="tcp"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
  </joint>
</robot>
