//! The time series of one run: what the loop records every control tick.
//!
//! All vectors are in the robot base frame (z up, SI units) unless a field
//! says otherwise. Every field vector has one entry per control tick, so all
//! have the length of [`Trace::t_s`].

use nalgebra::{Vector3, Vector6};
use std::ops::Index;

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
    pub q_rad: JointSeries,
    /// Commanded joint torques (after saturation), N·m.
    pub tau_nm: JointSeries,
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

/// One row of joint values per tick (positions or torques), stored in one
/// flat buffer: pushing a tick allocates nothing once the capacity is there,
/// and [`JointSeries::clear`] keeps it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct JointSeries {
    /// Values per row (the robot's joint count; 0 where a run records none).
    joints: usize,
    /// Rows held.
    rows: usize,
    /// The rows one after the other, `rows × joints` values.
    data: Vec<f64>,
}

impl JointSeries {
    /// Appends one tick's row. Every row of a series has the length of the
    /// first one pushed since it was created or cleared.
    ///
    /// # Panics
    /// When `row` has another length than the rows already held (a caller's
    /// bug: one run has one joint count).
    pub fn push(&mut self, row: &[f64]) {
        if self.rows == 0 {
            self.joints = row.len();
        }
        assert_eq!(
            row.len(),
            self.joints,
            "a joint series holds rows of one length"
        );
        self.data.extend_from_slice(row);
        self.rows += 1;
    }

    /// Number of rows (ticks).
    #[must_use]
    pub fn len(&self) -> usize {
        self.rows
    }

    /// Whether the series holds no row.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.rows == 0
    }

    /// Values per row (0 when empty).
    #[must_use]
    pub fn joints(&self) -> usize {
        self.joints
    }

    /// The rows in tick order.
    pub fn iter(&self) -> impl Iterator<Item = &[f64]> + '_ {
        (0..self.rows).map(move |k| &self[k])
    }

    /// Removes every row, keeping the allocated capacity.
    pub fn clear(&mut self) {
        self.data.clear();
        self.rows = 0;
    }
}

impl Index<usize> for JointSeries {
    type Output = [f64];

    fn index(&self, k: usize) -> &[f64] {
        assert!(k < self.rows, "row {k} of a joint series of {}", self.rows);
        &self.data[k * self.joints..(k + 1) * self.joints]
    }
}

#[cfg(test)]
mod tests {
    use super::JointSeries;

    #[test]
    fn a_joint_series_holds_its_rows_and_keeps_its_buffer_when_cleared() {
        let mut s = JointSeries::default();
        s.push(&[1.0, 2.0, 3.0]);
        s.push(&[4.0, 5.0, 6.0]);
        assert_eq!((s.len(), s.joints()), (2, 3));
        assert_eq!(&s[1], &[4.0, 5.0, 6.0]);
        let rows: Vec<&[f64]> = s.iter().collect();
        assert_eq!(rows, vec![&[1.0, 2.0, 3.0][..], &[4.0, 5.0, 6.0][..]]);
        let cap = s.data.capacity();
        s.clear();
        assert!(s.is_empty());
        s.push(&[7.0, 8.0]);
        assert_eq!((s.len(), s.joints(), &s[0]), (1, 2, &[7.0, 8.0][..]));
        assert_eq!(s.data.capacity(), cap);
        // rows of no values (a run that records no joints) still count
        let mut e = JointSeries::default();
        e.push(&[]);
        e.push(&[]);
        assert_eq!((e.len(), e.iter().count()), (2, 2));
    }

    #[test]
    #[should_panic(expected = "rows of one length")]
    fn a_row_of_another_length_is_refused() {
        let mut s = JointSeries::default();
        s.push(&[1.0, 2.0]);
        s.push(&[1.0]);
    }
}
