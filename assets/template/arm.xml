<!-- implab's template robot: a four-joint arm (a base yaw and three pitch joints) with primitive
     geometry, the AIDIN AFT200-D80 and a wiping pad on its flange. The robot only; the scene
     (table, floor, light, keyframe) is scene_table.xml. Every number here is in arm.urdf too:
     change both (`implab robot check robot.toml` proves they agree). Needs MuJoCo 2.2.2. -->
<mujoco model="template">
  <compiler angle="radian" autolimits="true"/>

  <!-- Collision settings: every robot and tool geom has contype="2" conaffinity="0", the table
       top contype="1" conaffinity="1". (contype & conaffinity) is 0 both ways, so MuJoCo never
       puts the pad in rigid contact with the table: the table's force on the pad is implab's
       surface law alone. -->
  <default>
    <geom contype="2" conaffinity="0" rgba="0.92 0.92 0.92 1"/>
  </default>

  <worldbody>
    <body name="base_link">
      <inertial pos="0 0 0.05" mass="4" diaginertia="0.009733333333333333 0.009733333333333333 0.0128"/>
      <geom name="base_link_c0" type="cylinder" pos="0 0 0.05" size="0.08 0.05" rgba="0.35 0.37 0.40 1"/>
      <body name="link_1" pos="0 0 0.1">
        <inertial pos="0 0 0.05" mass="2" diaginertia="0.0034666666666666665 0.0034666666666666665 0.0036"/>
        <joint name="joint_1" type="hinge" axis="0 0 1" range="-3.14159 3.14159" armature="0.5" damping="1"/>
        <geom name="link_1_c0" type="cylinder" pos="0 0 0.05" size="0.06 0.05"/>
        <body name="link_2" pos="0 0 0.1">
          <inertial pos="0.175 0 0" mass="3" diaginertia="0.0018 0.031525 0.031525"/>
          <joint name="joint_2" type="hinge" axis="0 1 0" range="-2.0 2.0" armature="0.5" damping="1"/>
          <geom name="link_2_c0" type="box" pos="0.175 0 0" size="0.175 0.03 0.03"/>
          <body name="link_3" pos="0.35 0 0">
            <inertial pos="0.15 0 0" mass="2" diaginertia="0.0008333333333333334 0.015416666666666667 0.015416666666666667"/>
            <joint name="joint_3" type="hinge" axis="0 1 0" range="-2.6 2.6" armature="0.2" damping="0.5"/>
            <geom name="link_3_c0" type="box" pos="0.15 0 0" size="0.15 0.025 0.025"/>
            <body name="link_4" pos="0.3 0 0">
              <inertial pos="0.04 0 0" mass="0.8" diaginertia="0.0003333333333333333 0.0005933333333333333 0.0005933333333333333"/>
              <joint name="joint_4" type="hinge" axis="0 1 0" range="-2.6 2.6" armature="0.05" damping="0.2"/>
              <geom name="link_4_c0" type="box" pos="0.04 0 0" size="0.04 0.025 0.025"/>
              <!-- the flange face at the end of link_4, its z along the link -->
              <site name="flange" pos="0.08 0 0" quat="0.7071067811865476 0 0.7071067811865476 0" size="0.005" rgba="1 0.5 0 1" group="3"/>
              <!-- AIDIN AFT200-D80, robot-side half -->
              <body name="aft200" pos="0.08 0 0" quat="0.7071067811865476 0 0.7071067811865476 0">
                <inertial pos="0 0 0.005375" mass="0.1" diaginertia="4.096302083333333e-05 4.096302083333333e-05 8e-05"/>
                <geom name="aft200_robot_side" type="cylinder" pos="0 0 0.005375" size="0.04 0.005375" rgba="0.15 0.15 0.16 1"/>
                <!-- the tool: AFT200 tool-side half, adapter and pad, one inertial (the URDF's link wiper).
                     The sensing site is on this body: MuJoCo's force and torque sensors measure what it
                     receives from its parent. -->
                <body name="wiper" pos="0 0 0.0215">
                  <inertial pos="0 0 0.015894228961093642" mass="0.43536280592892795" diaginertia="0.0002354346897258207 0.0002354346897258207 0.00023541326266801756"/>
                  <site name="ft_sensor" pos="0 0 0" size="0.006" rgba="1 0 0 1" group="3"/>
                  <geom name="aft200_tool_side" type="cylinder" pos="0 0 -0.005375" size="0.04 0.005375" rgba="0.22 0.22 0.24 1"/>
                  <geom name="tool_adapter" type="cylinder" pos="0 0 0.02" size="0.03 0.02" rgba="0.77 0.78 0.80 1"/>
                  <geom name="tool_pad" type="box" pos="0 0 0.045" size="0.03 0.03 0.005" rgba="0.15 0.45 0.85 1"/>
                  <site name="tcp" pos="0 0 0.05" size="0.005" rgba="0 1 0 1" group="3"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="act_1" joint="joint_1" gear="1" ctrllimited="true" ctrlrange="-150 150"/>
    <motor name="act_2" joint="joint_2" gear="1" ctrllimited="true" ctrlrange="-150 150"/>
    <motor name="act_3" joint="joint_3" gear="1" ctrllimited="true" ctrlrange="-80 80"/>
    <motor name="act_4" joint="joint_4" gear="1" ctrllimited="true" ctrlrange="-30 30"/>
  </actuator>

  <sensor>
    <force name="ft_force" site="ft_sensor"/>
    <torque name="ft_torque" site="ft_sensor"/>
  </sensor>
</mujoco>
