<!-- Franka Emika Panda (FER) + AIDIN AFT200-D80 F/T sensor + wiping tool (implab): the robot MuJoCo simulates.
     Robot only (no floor, light or table); see scene_table.xml. Written from the project's Panda fact sheet;
     sources, choices and checks: README.md. Needs MuJoCo 2.2.2 or later. -->
<mujoco model="panda">
  <compiler angle="radian" autolimits="true"/>

  <worldbody>
    <body name="link0">
      <inertial pos="-0.041018 -0.00014 0.049974" mass="0.629769" fullinertia="0.00315 0.00388 0.004285 8.2904e-07 0.00015 8.2299e-06"/>
      <geom name="link0_c0" type="cylinder" fromto="0 0 0 0 0 0.12" size="0.09" contype="2" conaffinity="0" rgba="0.25 0.26 0.28 1"/>
      <geom name="link0_c1" type="box" pos="-0.09 0 0.05" size="0.05 0.06 0.05" contype="2" conaffinity="0" rgba="0.25 0.26 0.28 1"/>
      <body name="link1" pos="0 0 0.333">
        <inertial pos="0.003875 0.002081 -0.04762" mass="4.970684" fullinertia="0.70337 0.70661 0.009117 -0.000139 0.006772 0.019169"/>
        <joint name="joint1" type="hinge" axis="0 0 1" range="-2.8973 2.8973" armature="0" damping="0.2441" frictionloss="0.0771"/>
        <geom name="link1_c0" type="capsule" fromto="0 0 -0.2 0 0 -0.02" size="0.06" contype="2" conaffinity="0" rgba="0.93 0.93 0.93 1"/>
        <body name="link2" pos="0 0 0" quat="0.7071067811865476 -0.7071067811865475 0 0">
          <inertial pos="-0.003141 -0.02872 0.003495" mass="0.646926" fullinertia="0.007962 0.02811 0.025995 -0.003925 0.010254 0.000704"/>
          <joint name="joint2" type="hinge" axis="0 0 1" range="-1.7628 1.7628" armature="0" damping="0.2977" frictionloss="0.2199"/>
          <geom name="link2_c0" type="capsule" fromto="0 0 -0.06 0 0 0.06" size="0.06" contype="2" conaffinity="0" rgba="0.93 0.93 0.93 1"/>
          <geom name="link2_c1" type="capsule" fromto="0 0 0 0 -0.19 0" size="0.06" contype="2" conaffinity="0" rgba="0.93 0.93 0.93 1"/>
          <body name="link3" pos="0 -0.316 0" quat="0.7071067811865476 0.7071067811865475 0 0">
            <inertial pos="0.027518 0.039252 -0.066502" mass="3.228604" fullinertia="0.037242 0.036155 0.01083 -0.004761 -0.011396 -0.012805"/>
            <joint name="joint3" type="hinge" axis="0 0 1" range="-2.8973 2.8973" armature="0" damping="0.2075" frictionloss="0.1711"/>
            <geom name="link3_c0" type="capsule" fromto="0 0 -0.125 0 0 0" size="0.06" contype="2" conaffinity="0" rgba="0.93 0.93 0.93 1"/>
            <geom name="link3_c1" type="capsule" fromto="0 0 0 0.0825 0 0" size="0.055" contype="2" conaffinity="0" rgba="0.93 0.93 0.93 1"/>
            <body name="link4" pos="0.0825 0 0" quat="0.7071067811865476 0.7071067811865475 0 0">
              <inertial pos="-0.05317 0.104419 0.027454" mass="3.587895" fullinertia="0.025853 0.019552 0.028323 0.007796 -0.001332 0.008641"/>
              <joint name="joint4" type="hinge" axis="0 0 1" range="-3.0718 -0.0698" armature="0" damping="0.5568" frictionloss="0.2024"/>
              <geom name="link4_c0" type="capsule" fromto="0 0 -0.055 0 0 0.055" size="0.055" contype="2" conaffinity="0" rgba="0.93 0.93 0.93 1"/>
              <geom name="link4_c1" type="capsule" fromto="-0.0825 0 0 0 0 0" size="0.05" contype="2" conaffinity="0" rgba="0.93 0.93 0.93 1"/>
              <geom name="link4_c2" type="capsule" fromto="-0.0825 0 0 -0.0825 0.12 0" size="0.05" contype="2" conaffinity="0" rgba="0.93 0.93 0.93 1"/>
              <body name="link5" pos="-0.0825 0.384 0" quat="0.7071067811865476 -0.7071067811865475 0 0">
                <inertial pos="-0.011953 0.041065 -0.038437" mass="1.225946" fullinertia="0.035549 0.029474 0.008627 -0.002117 -0.004037 0.000229"/>
                <joint name="joint5" type="hinge" axis="0 0 1" range="-2.8973 2.8973" armature="0" damping="0.3012" frictionloss="0.1986"/>
                <geom name="link5_c0" type="capsule" fromto="0 0 -0.26 0 0 -0.06" size="0.05" contype="2" conaffinity="0" rgba="0.93 0.93 0.93 1"/>
                <geom name="link5_c1" type="capsule" fromto="0 -0.05 0 0 0.05 0" size="0.05" contype="2" conaffinity="0" rgba="0.93 0.93 0.93 1"/>
                <body name="link6" pos="0 0 0" quat="0.7071067811865476 0.7071067811865475 0 0">
                  <inertial pos="0.060149 -0.014117 -0.010517" mass="1.666555" fullinertia="0.001964 0.004354 0.005433 0.000109 -0.001158 0.000341"/>
                  <joint name="joint6" type="hinge" axis="0 0 1" range="-0.0175 3.7525" armature="0" damping="0.0647" frictionloss="0.1066"/>
                  <geom name="link6_c0" type="capsule" fromto="0 0 -0.05 0 0 0.05" size="0.05" contype="2" conaffinity="0" rgba="0.93 0.93 0.93 1"/>
                  <geom name="link6_c1" type="capsule" fromto="0 0 0 0.088 0 0" size="0.045" contype="2" conaffinity="0" rgba="0.93 0.93 0.93 1"/>
                  <body name="link7" pos="0.088 0 0" quat="0.7071067811865476 0.7071067811865475 0 0">
                    <inertial pos="0.010517 -0.004252 0.061597" mass="0.735522" fullinertia="0.012516 0.010027 0.004815 -0.000428 -0.001196 -0.000741"/>
                    <joint name="joint7" type="hinge" axis="0 0 1" range="-2.8973 2.8973" armature="0" damping="0.1751" frictionloss="0.157"/>
                    <geom name="link7_c0" type="cylinder" fromto="0 0 -0.03 0 0 0.09" size="0.045" contype="2" conaffinity="0" rgba="0.25 0.26 0.28 1"/>
                    <geom name="link7_c1" type="cylinder" fromto="0 0 0.09 0 0 0.107" size="0.0315" contype="2" conaffinity="0" rgba="0.25 0.26 0.28 1"/>
                    <!-- flange frame F (link8 of the URDF): frame 7 moved 0.107 m along z7 -->
                    <site name="flange" pos="0 0 0.107" size="0.005" rgba="1 0.5 0 1" group="3"/>
                    <!-- AIDIN AFT200-D80, robot-side half, on the flange face turned -pi/4 about z_F (as Franka mounts its hand) -->
                    <body name="aft200" pos="0 0 0.107" quat="0.9238795325112867 0 0 -0.3826834323650898">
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
    </body>
  </worldbody>

  <actuator>
    <motor name="act1" joint="joint1" gear="1" ctrllimited="true" ctrlrange="-87 87" forcelimited="true" forcerange="-87 87"/>
    <motor name="act2" joint="joint2" gear="1" ctrllimited="true" ctrlrange="-87 87" forcelimited="true" forcerange="-87 87"/>
    <motor name="act3" joint="joint3" gear="1" ctrllimited="true" ctrlrange="-87 87" forcelimited="true" forcerange="-87 87"/>
    <motor name="act4" joint="joint4" gear="1" ctrllimited="true" ctrlrange="-87 87" forcelimited="true" forcerange="-87 87"/>
    <motor name="act5" joint="joint5" gear="1" ctrllimited="true" ctrlrange="-12 12" forcelimited="true" forcerange="-12 12"/>
    <motor name="act6" joint="joint6" gear="1" ctrllimited="true" ctrlrange="-12 12" forcelimited="true" forcerange="-12 12"/>
    <motor name="act7" joint="joint7" gear="1" ctrllimited="true" ctrlrange="-12 12" forcelimited="true" forcerange="-12 12"/>
  </actuator>

  <sensor>
    <force name="ft_force" site="ft_sensor"/>
    <torque name="ft_torque" site="ft_sensor"/>
    <framepos name="tcp_pos" objtype="site" objname="tcp"/>
    <framequat name="tcp_quat" objtype="site" objname="tcp"/>
  </sensor>
</mujoco>
