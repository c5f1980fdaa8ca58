//! The controller's kinematics (from the URDF) against MuJoCo's (from the
//! MJCF): both are built from the same numbers, so any mismatch beyond
//! rounding is a modelling bug.

use std::path::Path;
use std::sync::Arc;

use implab_control::Chain;
use implab_mujoco::{Data, Model};
use nalgebra::{Matrix3, SVector, Vector3};

/// A small deterministic generator (SplitMix64), so the test needs no RNG crate.
struct SplitMix(u64);
impl SplitMix {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        lo + (hi - lo) * (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn urdf_fk_and_jacobian_match_mujoco_for_1000_random_configurations() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/doosan_m1013");
    let chain = Chain::<6>::from_urdf_file(&dir.join("m1013.urdf"), "base_link", "tcp").unwrap();
    let model = Arc::new(Model::from_xml(dir.join("scene_table.xml")).unwrap());
    let tcp = model.site("tcp").unwrap();
    let joints: Vec<_> = (1..=6)
        .map(|i| model.joint(&format!("joint_{i}")).unwrap())
        .collect();
    let qadr: Vec<usize> = joints.iter().map(|&j| model.jnt_qposadr(j)).collect();
    let dadr: Vec<usize> = joints.iter().map(|&j| model.jnt_dofadr(j)).collect();
    let mut data = Data::new(model.clone()).unwrap();
    let nv = model.nv();
    let (mut jacp, mut jacr) = (vec![0.0; 3 * nv], vec![0.0; 3 * nv]);
    let limits = chain.joint_limits();
    let mut rng = SplitMix(2022);
    let (mut worst_pos, mut worst_rot, mut worst_jac) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..1000 {
        let q = SVector::<f64, 6>::from_fn(|i, _| {
            rng.uniform(
                limits[i].lower.max(-std::f64::consts::PI),
                limits[i].upper.min(std::f64::consts::PI),
            )
        });
        for i in 0..6 {
            data.qpos_mut()[qadr[i]] = q[i];
        }
        data.kinematics();
        data.com_pos();
        let (pose, jac) = chain.fk_jacobian(&q);
        let p_mj = Vector3::from(data.site_xpos(tcp));
        let r_mj = Matrix3::from_row_slice(&data.site_xmat(tcp));
        worst_pos = worst_pos.max((pose.translation.vector - p_mj).amax());
        worst_rot = worst_rot.max((pose.rotation.to_rotation_matrix().into_inner() - r_mj).amax());
        data.jac_site(tcp, &mut jacp, &mut jacr);
        for (c, &d) in dadr.iter().enumerate() {
            for r in 0..3 {
                worst_jac = worst_jac
                    .max((jac[(r, c)] - jacp[r * nv + d]).abs())
                    .max((jac[(r + 3, c)] - jacr[r * nv + d]).abs());
            }
        }
    }
    assert!(worst_pos < 1e-9, "tool position differs by {worst_pos:e} m");
    assert!(
        worst_rot < 1e-9,
        "tool orientation differs by {worst_rot:e}"
    );
    assert!(worst_jac < 1e-9, "Jacobian differs by {worst_jac:e}");
}
