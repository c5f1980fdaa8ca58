<!-- implab scene: Franka Emika Panda + AFT200 + wiping tool on a pedestal, in front of a table with a
     compliant wiping surface and three dinnerware items, all within the Panda's reach. Sources and
     assumptions: README.md. MuJoCo >= 2.2.2. -->
<mujoco model="panda_scene_table">
  <include file="panda.xml"/>

  <option timestep="0.0005" integrator="Euler" gravity="0 0 -9.81" cone="pyramidal">
  </option>

  <statistic center="0.45 0 0.3" extent="1.4"/>
  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
    <!-- offwidth/offheight: the largest offscreen image (implab run --video, snapshot), px -->
    <global azimuth="150" elevation="-25" offwidth="1920" offheight="1080"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512" height="3072"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5" reflectance="0.2"/>
  </asset>

  <worldbody>
    <light pos="0.4 0 2.5" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" pos="0 0 -0.75" size="0 0 0.05" material="groundplane" contype="1" conaffinity="1"/>
    <!-- pedestal under the robot base (visual only) -->
    <geom name="pedestal" type="cylinder" pos="0 0 -0.375" size="0.14 0.375" contype="0" conaffinity="0" group="1" rgba="0.25 0.27 0.30 1"/>

    <!-- table: body frame = table surface frame (origin at the top surface centre, z = surface normal) -->
    <body name="table" pos="0.55 0 0.1">
      <geom name="table_top" type="box" pos="0 0 -0.02" size="0.35 0.4 0.02" contype="0" conaffinity="0" group="1" friction="0.6 0.005 0.0001" rgba="0.55 0.42 0.30 1"/>
      <!-- the dinnerware rests on this plane (cylinder-plane contacts are analytic and multi-point);
           it is infinite for collisions, like every MuJoCo plane -->
      <geom name="table_plane" type="plane" pos="0 0 0" size="0.35 0.4 0.01" contype="1" conaffinity="1" friction="0.6 0.005 0.0001" rgba="0 0 0 0"/>
      <geom name="table_leg_1" type="box" pos="0.3 0.35 -0.445" size="0.025 0.025 0.405" contype="0" conaffinity="0" group="1" rgba="0.35 0.27 0.20 1"/>
      <geom name="table_leg_2" type="box" pos="0.3 -0.35 -0.445" size="0.025 0.025 0.405" contype="0" conaffinity="0" group="1" rgba="0.35 0.27 0.20 1"/>
      <geom name="table_leg_3" type="box" pos="-0.3 0.35 -0.445" size="0.025 0.025 0.405" contype="0" conaffinity="0" group="1" rgba="0.35 0.27 0.20 1"/>
      <geom name="table_leg_4" type="box" pos="-0.3 -0.35 -0.445" size="0.025 0.025 0.405" contype="0" conaffinity="0" group="1" rgba="0.35 0.27 0.20 1"/>
      <!-- The surface the tool presses is not a MuJoCo contact: implab applies a spring-damper
           in N/m and N·s/m (with friction) to the tool pad at this body's top face z = 0
           (crates/sim/src/surface.rs). The pad does not collide with table_top (contype bits). -->
    </body>

    <!-- dinnerware (free bodies resting on the rigid table top, bit 1; the pad and robot can push them, bit 2),
         at the same table-frame positions as in the M1013's scene -->
    <body name="dish_plate" pos="0.7 0.22 0.11">
      <freejoint name="dish_plate_free"/>
      <geom name="dish_plate" type="cylinder" size="0.13 0.01" mass="0.6" contype="1" conaffinity="3" friction="0.5 0.005 0.0001" rgba="0.95 0.95 0.92 1"/>
    </body>
    <body name="dish_bowl" pos="0.35 0.25 0.13">
      <freejoint name="dish_bowl_free"/>
      <geom name="dish_bowl" type="cylinder" size="0.075 0.03" mass="0.35" contype="1" conaffinity="3" friction="0.5 0.005 0.0001" rgba="0.95 0.95 0.92 1"/>
    </body>
    <body name="dish_cup" pos="0.8 -0.25 0.15">
      <freejoint name="dish_cup_free"/>
      <geom name="dish_cup" type="cylinder" size="0.04 0.05" mass="0.25" contype="1" conaffinity="3" friction="0.5 0.005 0.0001" rgba="0.95 0.95 0.92 1"/>
    </body>
  </worldbody>

  <keyframe>
    <!-- qpos: joint1..joint7, dish_plate (7), dish_bowl (7), dish_cup (7); the tool point 0.20 m above the
         table surface centre, pointing down (README §8) -->
    <key name="home" qpos="0 0.071946540572 0 -2.140535075207 0 2.212481615779 0.785398163397 0.7 0.22 0.11 1 0 0 0 0.35 0.25 0.13 1 0 0 0 0.8 -0.25 0.15 1 0 0 0"/>
  </keyframe>
</mujoco>
