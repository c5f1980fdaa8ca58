//! The time series of one run: what the loop records every control tick.
//!
//! All vectors are in the robot base frame (z up, SI units) unless a field
//! says otherwise. Every field vector has one entry per control tick, so all
//! have the length of [`Trace::t_s`].

use nalgebra::{Vector3, Vector6};

/// Samples of one run, one entry per control tick.
#[derive(Debug, Clone, Default)]
pub struct Trace {
    /// Simulation time of the sample, s.
    pub t_s: Vec<f64>,
    /// Desired tool-point position `p_d`, m.
    pub p_d_m: Vec<Vector3<f64>>,
    /// Desired tool-point velocity, m/s.
    pub v_d_m_s: Vec<Vector3<f64>>,
    /// Desired tool-point acceleration, m/s².
    pub a_d_m_s2: Vec<Vector3<f64>>,
    /// Impedance reference position `p_r` from the outer loop, m.
    pub p_r_m: Vec<Vector3<f64>>,
    /// True tool-point position `p` (ground truth from the simulator), m.
    pub p_m: Vec<Vector3<f64>>,
    /// True tool-point velocity (ground truth), m/s.
    pub v_m_s: Vec<Vector3<f64>>,
    /// True tool-point acceleration (ground truth), m/s².
    pub a_m_s2: Vec<Vector3<f64>>,
    /// True orientation error of the tool against the desired orientation,
    /// rotation vector `log(R_d Rᵀ)`, rad.
    pub rot_err_rad: Vec<Vector3<f64>>,
    /// True interaction wrench `F_int` (force the robot exerts on the
    /// environment, from the contact forces), at the tool point: force N, moment N·m.
    pub f_int_true: Vec<Vector6<f64>>,
    /// `F_int` as the controller computed it from the sensor reading, N and N·m.
    pub f_int_meas: Vec<Vector6<f64>>,
    /// True sensor-frame wrench on the tool (what an ideal sensor reads), N and N·m.
    pub ft_true: Vec<Vector6<f64>>,
    /// Sensor reading delivered to the controller, sensor frame, N and N·m.
    pub ft_meas: Vec<Vector6<f64>>,
    /// True normal contact force between the tool and the table surface, N (≥ 0).
    pub contact_normal_n: Vec<f64>,
    /// Desired normal force where the scenario defines one, N (NaN otherwise).
    pub f_des_n: Vec<f64>,
    /// Largest contact force magnitude between any robot/tool geom and any
    /// dinnerware geom at this tick, N.
    pub dish_force_n: Vec<f64>,
    /// Largest displacement of any dinnerware body from its initial position, m.
    pub dish_disp_m: Vec<f64>,
    /// Joint positions, rad.
    pub q_rad: Vec<Vec<f64>>,
    /// Commanded joint torques (after saturation), N·m.
    pub tau_nm: Vec<Vec<f64>>,
    /// Whether the trajectory plans contact at this tick.
    pub planned_contact: Vec<bool>,
}

impl Trace {
    /// Number of samples.
    #[must_use]
    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    /// Removes every sample, keeping the allocated capacity.
    pub fn clear(&mut self) {
        self.t_s.clear();
        self.p_d_m.clear();
        self.v_d_m_s.clear();
        self.a_d_m_s2.clear();
        self.p_r_m.clear();
        self.p_m.clear();
        self.v_m_s.clear();
        self.a_m_s2.clear();
        self.rot_err_rad.clear();
        self.f_int_true.clear();
        self.f_int_meas.clear();
        self.ft_true.clear();
        self.ft_meas.clear();
        self.contact_normal_n.clear();
        self.f_des_n.clear();
        self.dish_force_n.clear();
        self.dish_disp_m.clear();
        self.q_rad.clear();
        self.tau_nm.clear();
        self.planned_contact.clear();
    }

    /// Whether the trace holds no sample.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }
}
