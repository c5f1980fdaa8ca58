//! Shared test fixtures.
#![allow(dead_code)]

/// The Doosan M1013 joint table (the M1013 fact sheet, §1) with a
/// tool point 0.1 m along the flange z axis through a fixed joint. No inertials.
pub const M1013_URDF: &str = r#"<robot name="m1013">
  <link name="base_link"/>
  <link name="link_1"/><link name="link_2"/><link name="link_3"/>
  <link name="link_4"/><link name="link_5"/><link name="link_6"/><link name="tcp"/>
  <joint name="joint_1" type="revolute"><parent link="base_link"/><child link="link_1"/>
    <origin xyz="0 0 0.1525" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="346" velocity="2.0944"/></joint>
  <joint name="joint_2" type="revolute"><parent link="link_1"/><child link="link_2"/>
    <origin xyz="0 0.0345 0" rpy="0 -1.571 -1.571"/><axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="346" velocity="2.0944"/></joint>
  <joint name="joint_3" type="revolute"><parent link="link_2"/><child link="link_3"/>
    <origin xyz="0.62 0 0" rpy="0 0 1.571"/><axis xyz="0 0 1"/>
    <limit lower="-2.7925" upper="2.7925" effort="163" velocity="3.1416"/></joint>
  <joint name="joint_4" type="revolute"><parent link="link_3"/><child link="link_4"/>
    <origin xyz="0 -0.559 0" rpy="1.571 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="50" velocity="3.927"/></joint>
  <joint name="joint_5" type="revolute"><parent link="link_4"/><child link="link_5"/>
    <origin xyz="0 0 0" rpy="-1.571 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="50" velocity="3.927"/></joint>
  <joint name="joint_6" type="revolute"><parent link="link_5"/><child link="link_6"/>
    <origin xyz="0 -0.121 0" rpy="1.571 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="50" velocity="3.927"/></joint>
  <joint name="tool" type="fixed"><parent link="link_6"/><child link="tcp"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/></joint>
</robot>"#;

/// A non-singular M1013 configuration (rad), elbow bent, wrist tilted.
pub const Q_NOMINAL: [f64; 6] = [0.2, 0.3, 1.4, 0.1, 1.0, -0.3];

/// The M1013's reflected rotor inertia per joint, kg·m², as its robot
/// description gives it (`[nominal] armature_kg_m2` of
/// `assets/doosan_m1013/robot.toml`).
pub fn m1013_armature() -> [f64; 6] {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/doosan_m1013/robot.toml");
    let doc: toml::Table = toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let a: Vec<f64> = doc["nominal"]["armature_kg_m2"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_float().unwrap())
        .collect();
    a.try_into().unwrap()
}
