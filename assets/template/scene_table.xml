<!-- implab's template scene: the template arm (arm.xml) in front of a table whose top is the
     compliant surface the pad presses. MuJoCo >= 2.2.2. -->
<mujoco model="template_scene_table">
  <include file="arm.xml"/>

  <option timestep="0.0005" integrator="Euler" gravity="0 0 -9.81" cone="pyramidal"/>

  <statistic center="0.4 0 0.1" extent="1.0"/>
  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="150" elevation="-25" offwidth="1920" offheight="1080"/>
  </visual>

  <worldbody>
    <light pos="0.4 0 2.0" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" pos="0 0 -0.75" size="0 0 0.05" rgba="0.2 0.3 0.4 1" contype="1" conaffinity="1"/>
    <!-- pedestal under the robot base (visual only) -->
    <geom name="pedestal" type="cylinder" pos="0 0 -0.375" size="0.1 0.375" contype="0" conaffinity="0" group="1" rgba="0.25 0.27 0.30 1"/>

    <!-- table: body frame = table surface frame (origin at the top surface centre, z = surface
         normal); implab moves it to the scenario's [table] pose. The pad does not collide with
         table_top (contact bits above): implab's spring-damper law acts on the pad at z = 0. -->
    <body name="table" pos="0.45 0 0">
      <geom name="table_top" type="box" pos="0 0 -0.02" size="0.25 0.3 0.02" contype="1" conaffinity="1" friction="0.6 0.005 0.0001" rgba="0.55 0.42 0.30 1"/>
      <geom name="table_leg_1" type="box" pos="0.2 0.25 -0.385" size="0.02 0.02 0.345" contype="0" conaffinity="0" group="1" rgba="0.35 0.27 0.20 1"/>
      <geom name="table_leg_2" type="box" pos="0.2 -0.25 -0.385" size="0.02 0.02 0.345" contype="0" conaffinity="0" group="1" rgba="0.35 0.27 0.20 1"/>
      <geom name="table_leg_3" type="box" pos="-0.2 0.25 -0.385" size="0.02 0.02 0.345" contype="0" conaffinity="0" group="1" rgba="0.35 0.27 0.20 1"/>
      <geom name="table_leg_4" type="box" pos="-0.2 -0.25 -0.385" size="0.02 0.02 0.345" contype="0" conaffinity="0" group="1" rgba="0.35 0.27 0.20 1"/>
    </body>
  </worldbody>

  <keyframe>
    <!-- qpos: joint_1..joint_4. The tool points down, its point 0.12 m above the table's centre -->
    <key name="home" qpos="0 -0.8760357159670276 1.5940734287513314 0.8527586140105927"/>
  </keyframe>
</mujoco>
