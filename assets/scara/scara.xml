<!-- implab 2-DOF planar SCARA (paper 001's simulation robot): robot only (no floor, light or
     surface); see scene_wall.xml. Same numbers as scara.urdf; sources and choices: README.md.
     Needs MuJoCo 2.2.2 or later. -->
<mujoco model="scara">
  <compiler angle="radian" autolimits="true"/>

  <worldbody>
    <body name="base_link">
      <inertial pos="0 0 0.225" mass="40" diaginertia="0.819 0.819 0.288"/>
      <geom name="base_column" type="cylinder" pos="0 0 0.225" size="0.12 0.225" contype="0" conaffinity="0" rgba="0.30 0.32 0.35 1"/>
      <body name="link_1" pos="0 0 0.45">
        <inertial pos="0.35 0 0" mass="15" diaginertia="0.0445 0.625 0.6445"/>
        <joint name="joint_1" type="hinge" axis="0 0 1" range="-2.9670597283903604 2.9670597283903604" damping="1.0"/>
        <geom name="link_1_box" type="box" pos="0.35 0 0" size="0.35 0.08 0.05" contype="0" conaffinity="0" rgba="0.92 0.92 0.92 1"/>
        <body name="link_2" pos="0.7 0 -0.1">
          <inertial pos="0.25 0 0" mass="8" diaginertia="0.013866666666666666 0.17093333333333333 0.17626666666666668"/>
          <joint name="joint_2" type="hinge" axis="0 0 1" range="-2.6179938779914944 2.6179938779914944" damping="0.5"/>
          <geom name="link_2_box" type="box" pos="0.25 0 0" size="0.25 0.06 0.04" contype="0" conaffinity="0" rgba="0.92 0.92 0.92 1"/>
          <!-- quill + F/T sensor + tool, welded to link 2 (the URDF's fixed joint quill_fixed);
               the surface force acts on this body through xfrc_applied -->
          <body name="quill" pos="0.5 0 0">
            <inertial pos="0 0 -0.125" mass="2" diaginertia="0.010866666666666667 0.010866666666666667 0.0009"/>
            <geom name="quill_cyl" type="cylinder" pos="0 0 -0.125" size="0.03 0.125" contype="0" conaffinity="0" rgba="0.30 0.32 0.35 1"/>
            <geom name="ft_sensor_body" type="cylinder" pos="0 0 -0.06" size="0.04 0.01" contype="0" conaffinity="0" rgba="0.15 0.15 0.16 1"/>
            <geom name="tip" type="sphere" pos="0 0 -0.26" size="0.01" contype="0" conaffinity="0" rgba="0.15 0.45 0.85 1"/>
            <!-- sensing origin: z down (out of the flange, towards the tool), x along link 2 -->
            <site name="ft_sensor" pos="0 0 -0.06" quat="0 1 0 0" size="0.006" rgba="1 0 0 1" group="3"/>
            <!-- tool point (the tip), same orientation as the sensor frame -->
            <site name="tcp" pos="0 0 -0.26" quat="0 1 0 0" size="0.005" rgba="0 1 0 1" group="3"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="act_1" joint="joint_1" gear="1" ctrllimited="true" ctrlrange="-300 300"/>
    <motor name="act_2" joint="joint_2" gear="1" ctrllimited="true" ctrlrange="-100 100"/>
  </actuator>

  <sensor>
    <force name="ft_force" site="ft_sensor"/>
    <torque name="ft_torque" site="ft_sensor"/>
    <framepos name="tcp_pos" objtype="site" objname="tcp"/>
  </sensor>
</mujoco>
