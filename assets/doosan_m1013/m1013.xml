<!-- Doosan Robotics M1013 + AIDIN AFT200-D80 F/T sensor + wiping tool (implab).
     Robot only (no floor, light or table); see scene_table.xml. Sources and assumptions: README.md.
     Needs MuJoCo 2.2.2 or later. -->
<mujoco model="m1013">
  <compiler angle="radian" autolimits="true"/>

  <worldbody>
    <body name="base_link">
      <inertial pos="-3.4e-05 -0.004815 0.048482" mass="4.12" fullinertia="0.016331 0.014945 0.022577 -6.4837e-06 2.0048e-06 -0.00051686"/>
      <geom name="base_link_c0" type="cylinder" fromto="0 0 0 0 0 0.0558" size="0.0912" contype="2" conaffinity="0" rgba="0.35 0.37 0.40 1"/>
      <geom name="base_link_c1" type="box" pos="0 -0.215 0.0225" size="0.045 0.134 0.0225" contype="2" conaffinity="0" rgba="0.35 0.37 0.40 1"/>
      <body name="link_1" pos="0 0 0.1525">
        <inertial pos="0.000119 0.0428 -0.006383" mass="7.8" fullinertia="0.04506 0.029679 0.047056 4.1126e-05 -5.2533e-05 -0.0019959"/>
        <joint name="joint_1" type="hinge" axis="0 0 1" range="-6.2832 6.2832" armature="4.956" damping="5" frictionloss="2"/>
        <geom name="link_1_c0" type="capsule" fromto="0 0.0107 -0.0147 0 0.0107 0.0429" size="0.085" contype="2" conaffinity="0" rgba="0.92 0.92 0.92 1"/>
        <body name="link_2" pos="0 0.0345 0" quat="0.5 -0.5 -0.5 -0.5">
          <inertial pos="0.25973 -5.3e-05 0.15782" mass="10.83" fullinertia="0.037586 0.84943 0.85021 -0.00036999 -0.0069927 4.0201e-05"/>
          <joint name="joint_2" type="hinge" axis="0 0 1" range="-6.2832 6.2832" armature="4.956" damping="5" frictionloss="2"/>
          <geom name="link_2_c0" type="cylinder" fromto="0 0 0.0683 0 0 0.2879" size="0.081" contype="2" conaffinity="0" rgba="0.92 0.92 0.92 1"/>
          <geom name="link_2_c1" type="capsule" fromto="0.0675 0 0.1625 0.5675 0 0.1625" size="0.05" contype="2" conaffinity="0" rgba="0.92 0.92 0.92 1"/>
          <geom name="link_2_c2" type="cylinder" fromto="0.62 0 0.082 0.62 0 0.2745" size="0.08" contype="2" conaffinity="0" rgba="0.92 0.92 0.92 1"/>
          <body name="link_3" pos="0.62 0 0" quat="0.7071067811865476 0 0 0.7071067811865475">
            <inertial pos="-1.5e-05 -0.006702 0.044608" mass="3.68" fullinertia="0.018748 0.018972 0.011502 7.8071e-06 -5.0324e-06 -0.00099342"/>
            <joint name="joint_3" type="hinge" axis="0 0 1" range="-2.7925 2.7925" armature="1.839" damping="3" frictionloss="1"/>
            <geom name="link_3_c0" type="capsule" fromto="0 0.0305 0.0132 0 -0.0175 0.0132" size="0.066" contype="2" conaffinity="0" rgba="0.92 0.92 0.92 1"/>
            <body name="link_4" pos="0 -0.559 0" quat="0.7071067811865476 0.7071067811865475 0 0">
              <inertial pos="7.1e-05 0.091879 -0.18252" mass="3.82" fullinertia="0.19063 0.17268 0.030386 -1.8037e-05 -3.8576e-05 -0.052996"/>
              <joint name="joint_4" type="hinge" axis="0 0 1" range="-6.2832 6.2832" armature="0.633664" damping="1" frictionloss="0.5"/>
              <geom name="link_4_c0" type="capsule" fromto="0 0.0005 -0.4265 0 0.1505 -0.0615" size="0.05" contype="2" conaffinity="0" rgba="0.92 0.92 0.92 1"/>
              <geom name="link_4_c1" type="cylinder" fromto="0 0.08 0 0 0.2436 0" size="0.057" contype="2" conaffinity="0" rgba="0.92 0.92 0.92 1"/>
              <body name="link_5" pos="0 0 0" quat="0.7071067811865476 -0.7071067811865475 0 0">
                <inertial pos="-0.000273 0.003651 0.032088" mass="2.82" fullinertia="0.015583 0.011519 0.0088671 2.135e-05 -5.1895e-06 0.00042553"/>
                <joint name="joint_5" type="hinge" axis="0 0 1" range="-6.2832 6.2832" armature="0.633664" damping="1" frictionloss="0.5"/>
                <geom name="link_5_c0" type="capsule" fromto="0 0.0415 0.0135 0 -0.0065 0.0135" size="0.06" contype="2" conaffinity="0" rgba="0.92 0.92 0.92 1"/>
                <body name="link_6" pos="0 -0.121 0" quat="0.7071067811865476 0.7071067811865475 0 0">
                  <inertial pos="-0.000292 7e-06 -0.0539" mass="1.16" fullinertia="0.0048282 0.0059519 0.0061263 4.1298e-06 6.9879e-06 4.252e-06"/>
                  <joint name="joint_6" type="hinge" axis="0 0 1" range="-6.2832 6.2832" armature="0.63424" damping="1" frictionloss="0.5"/>
                  <geom name="link_6_c0" type="cylinder" fromto="0 0 -0.0595 0 0 0" size="0.0455" contype="2" conaffinity="0" rgba="0.55 0.57 0.60 1"/>
                  <site name="flange" pos="0 0 0" size="0.005" rgba="1 0.5 0 1" group="3"/>
                  <!-- AIDIN AFT200-D80, robot-side half (flange face = link_6 origin) -->
                  <body name="aft200" pos="0 0 0">
                    <inertial pos="0 0 0.005375" mass="0.1" fullinertia="4.096302083333333e-05 4.096302083333333e-05 8e-05 0 0 0"/>
                    <geom name="aft200_robot_side" type="cylinder" pos="0 0 0.005375" size="0.04 0.005375" contype="2" conaffinity="0" rgba="0.15 0.15 0.16 1"/>
                    <!-- tool side: AFT200 tool-side half + aluminium adapter + pad; one combined inertial (same as URDF link wiper) -->
                    <body name="wiper" pos="0 0 0.0215">
                      <inertial pos="0 0 0.015894228961093642" mass="0.43536280592892795" fullinertia="0.0002354346897258207 0.0002354346897258207 0.00023541326266801756 0 0 0"/>
                      <site name="ft_sensor" pos="0 0 0" size="0.006" rgba="1 0 0 1" group="3"/>
                      <geom name="aft200_tool_side" type="cylinder" pos="0 0 -0.005375" size="0.04 0.005375" contype="2" conaffinity="0" rgba="0.22 0.22 0.24 1"/>
                      <geom name="tool_adapter" type="cylinder" pos="0 0 0.02" size="0.03 0.02" contype="2" conaffinity="0" rgba="0.77 0.78 0.80 1"/>
                      <geom name="tool_pad" type="box" pos="0 0 0.045" size="0.03 0.03 0.005" contype="2" conaffinity="0" rgba="0.15 0.45 0.85 1"/>
                      <site name="tcp" pos="0 0 0.05" size="0.005" rgba="0 1 0 1" group="3"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="act_1" joint="joint_1" gear="1" ctrllimited="true" ctrlrange="-346 346"/>
    <motor name="act_2" joint="joint_2" gear="1" ctrllimited="true" ctrlrange="-346 346"/>
    <motor name="act_3" joint="joint_3" gear="1" ctrllimited="true" ctrlrange="-163 163"/>
    <motor name="act_4" joint="joint_4" gear="1" ctrllimited="true" ctrlrange="-50 50"/>
    <motor name="act_5" joint="joint_5" gear="1" ctrllimited="true" ctrlrange="-50 50"/>
    <motor name="act_6" joint="joint_6" gear="1" ctrllimited="true" ctrlrange="-50 50"/>
  </actuator>

  <sensor>
    <force name="ft_force" site="ft_sensor"/>
    <torque name="ft_torque" site="ft_sensor"/>
    <framepos name="tcp_pos" objtype="site" objname="tcp"/>
    <framequat name="tcp_quat" objtype="site" objname="tcp"/>
  </sensor>
</mujoco>
