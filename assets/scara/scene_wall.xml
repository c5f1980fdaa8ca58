<!-- implab SCARA scene for paper 001's experiment: the planar SCARA (scara.xml) with its tool
     inside a compliant ring, floor and light. Sources and choices: README.md. MuJoCo >= 2.2.2. -->
<mujoco model="scara_scene_wall">
  <include file="scara.xml"/>

  <option timestep="0.0005" integrator="Euler" gravity="0 0 -9.81"/>

  <statistic center="0.5 0 0.2" extent="1.6"/>
  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
    <global azimuth="150" elevation="-35"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512" height="3072"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5" reflectance="0.2"/>
    <material name="ring" rgba="0.70 0.55 0.35 0.6"/>
  </asset>

  <worldbody>
    <light pos="0.5 0 2.5" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" pos="0 0 0" size="0 0 0.05" material="groundplane" contype="1" conaffinity="1"/>

    <!-- The compliant surface: the inner wall of a ring (a cylindrical bore) around the vertical
         axis through this body's origin. The body origin is on the axis at the tool-point height
         (z = 0.09 m); implab moves it to the scenario's surface centre. The wall is not a MuJoCo
         contact: implab applies the spring-damper law of crates/sim/src/surface.rs (N/m, N*s/m,
         friction) to the tool point on the tangent plane at the tool's angle, with the radius
         and mechanics of the scenario (crates/sim/src/scara.rs). The boxes below only draw the
         default ring (inner radius 0.30 m, 0.02 m thick, from the floor to z = 0.12 m). -->
    <body name="ring" pos="0.8 0 0.09">
      <site name="ring_axis" pos="0 0 0" size="0.006" rgba="1 1 0 1" group="3"/>
      <geom name="ring_00" type="box" pos="0.310000 0.000000 -0.03" quat="1.000000000 0 0 0.000000000" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_01" type="box" pos="0.307348 0.040463 -0.03" quat="0.997858923 0 0 0.065403129" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_02" type="box" pos="0.299437 0.080234 -0.03" quat="0.991444861 0 0 0.130526192" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_03" type="box" pos="0.286403 0.118632 -0.03" quat="0.980785280 0 0 0.195090322" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_04" type="box" pos="0.268468 0.155000 -0.03" quat="0.965925826 0 0 0.258819045" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_05" type="box" pos="0.245940 0.188716 -0.03" quat="0.946930129 0 0 0.321439465" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_06" type="box" pos="0.219203 0.219203 -0.03" quat="0.923879533 0 0 0.382683432" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_07" type="box" pos="0.188716 0.245940 -0.03" quat="0.896872742 0 0 0.442288690" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_08" type="box" pos="0.155000 0.268468 -0.03" quat="0.866025404 0 0 0.500000000" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_09" type="box" pos="0.118632 0.286403 -0.03" quat="0.831469612 0 0 0.555570233" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_10" type="box" pos="0.080234 0.299437 -0.03" quat="0.793353340 0 0 0.608761429" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_11" type="box" pos="0.040463 0.307348 -0.03" quat="0.751839807 0 0 0.659345815" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_12" type="box" pos="0.000000 0.310000 -0.03" quat="0.707106781 0 0 0.707106781" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_13" type="box" pos="-0.040463 0.307348 -0.03" quat="0.659345815 0 0 0.751839807" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_14" type="box" pos="-0.080234 0.299437 -0.03" quat="0.608761429 0 0 0.793353340" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_15" type="box" pos="-0.118632 0.286403 -0.03" quat="0.555570233 0 0 0.831469612" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_16" type="box" pos="-0.155000 0.268468 -0.03" quat="0.500000000 0 0 0.866025404" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_17" type="box" pos="-0.188716 0.245940 -0.03" quat="0.442288690 0 0 0.896872742" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_18" type="box" pos="-0.219203 0.219203 -0.03" quat="0.382683432 0 0 0.923879533" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_19" type="box" pos="-0.245940 0.188716 -0.03" quat="0.321439465 0 0 0.946930129" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_20" type="box" pos="-0.268468 0.155000 -0.03" quat="0.258819045 0 0 0.965925826" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_21" type="box" pos="-0.286403 0.118632 -0.03" quat="0.195090322 0 0 0.980785280" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_22" type="box" pos="-0.299437 0.080234 -0.03" quat="0.130526192 0 0 0.991444861" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_23" type="box" pos="-0.307348 0.040463 -0.03" quat="0.065403129 0 0 0.997858923" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_24" type="box" pos="-0.310000 0.000000 -0.03" quat="0.000000000 0 0 1.000000000" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_25" type="box" pos="-0.307348 -0.040463 -0.03" quat="-0.065403129 0 0 0.997858923" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_26" type="box" pos="-0.299437 -0.080234 -0.03" quat="-0.130526192 0 0 0.991444861" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_27" type="box" pos="-0.286403 -0.118632 -0.03" quat="-0.195090322 0 0 0.980785280" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_28" type="box" pos="-0.268468 -0.155000 -0.03" quat="-0.258819045 0 0 0.965925826" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_29" type="box" pos="-0.245940 -0.188716 -0.03" quat="-0.321439465 0 0 0.946930129" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_30" type="box" pos="-0.219203 -0.219203 -0.03" quat="-0.382683432 0 0 0.923879533" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_31" type="box" pos="-0.188716 -0.245940 -0.03" quat="-0.442288690 0 0 0.896872742" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_32" type="box" pos="-0.155000 -0.268468 -0.03" quat="-0.500000000 0 0 0.866025404" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_33" type="box" pos="-0.118632 -0.286403 -0.03" quat="-0.555570233 0 0 0.831469612" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_34" type="box" pos="-0.080234 -0.299437 -0.03" quat="-0.608761429 0 0 0.793353340" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_35" type="box" pos="-0.040463 -0.307348 -0.03" quat="-0.659345815 0 0 0.751839807" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_36" type="box" pos="-0.000000 -0.310000 -0.03" quat="-0.707106781 0 0 0.707106781" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_37" type="box" pos="0.040463 -0.307348 -0.03" quat="-0.751839807 0 0 0.659345815" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_38" type="box" pos="0.080234 -0.299437 -0.03" quat="-0.793353340 0 0 0.608761429" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_39" type="box" pos="0.118632 -0.286403 -0.03" quat="-0.831469612 0 0 0.555570233" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_40" type="box" pos="0.155000 -0.268468 -0.03" quat="-0.866025404 0 0 0.500000000" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_41" type="box" pos="0.188716 -0.245940 -0.03" quat="-0.896872742 0 0 0.442288690" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_42" type="box" pos="0.219203 -0.219203 -0.03" quat="-0.923879533 0 0 0.382683432" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_43" type="box" pos="0.245940 -0.188716 -0.03" quat="-0.946930129 0 0 0.321439465" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_44" type="box" pos="0.268468 -0.155000 -0.03" quat="-0.965925826 0 0 0.258819045" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_45" type="box" pos="0.286403 -0.118632 -0.03" quat="-0.980785280 0 0 0.195090322" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_46" type="box" pos="0.299437 -0.080234 -0.03" quat="-0.991444861 0 0 0.130526192" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
      <geom name="ring_47" type="box" pos="0.307348 -0.040463 -0.03" quat="-0.997858923 0 0 0.065403129" size="0.010 0.021393 0.06" contype="0" conaffinity="0" group="1" material="ring"/>
    </body>
  </worldbody>

  <keyframe>
    <!-- qpos: joint_1, joint_2. The start of scenarios/scara_fuzzy_vs_pd.toml: tool at rest at
         (0.80, 0.28) m, 2 cm radially inside the desired circle's start point (0.80, 0.30) m -->
    <key name="home" qpos="-0.2939265319699255 1.601658368591045"/>
  </keyframe>
</mujoco>
