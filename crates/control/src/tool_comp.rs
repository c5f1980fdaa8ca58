//! Tool gravity and inertia compensation of a wrist force/torque reading, from
//! an **estimated** tool mass and centre of mass.
//!
//! # Convention
//! The reading is the one of `implab_sim::ft`: the wrench **on the tool by
//! everything beyond the sensor**, about the sensing origin, in the sensor
//! frame, i.e. the negative of the wrench `W_r` the robot side pushes on the
//! tool through the sensor. The "tool" is everything mounted beyond the
//! sensing origin.
//!
//! # Derivation
//! Newton–Euler for the tool (mass `m`, centre of mass `c` relative to the
//! sensing origin, gravity `g`, centre-of-mass acceleration `a`), with the
//! contact wrench `W_c = [f_c; n_c]` (about the sensing origin):
//!
//! ```text
//! f_r + f_c + m·g = m·a                      (forces)
//! n_r + n_c + c × m·g = c × m·a + Ḣ_c        (moments about the sensing origin)
//! ```
//!
//! so the reading `−W_r` is
//!
//! ```text
//! f = f_c + m·(g − a)
//! n = n_c + c × m·(g − a) − Ḣ_c
//! ```
//!
//! all in the sensor frame (`g_s = R_sᵀ·g_base`, `a_s = R_sᵀ·a_base`). A still
//! tool thus reads its weight `m·g` expressed in the sensor frame, pointing
//! down in the world: with the tool pointing straight down (sensor z = −base
//! z, `g_base = (0, 0, −9.81)`) it reads `Fz = +m·9.81 N`: gravity pulls the
//! tool away from the robot, the opposite sign of a table pushing the tool
//! back toward the robot (`Fz < 0`).
//!
//! [`ToolCompensation::compensate`] subtracts the modelled load
//! `[m̂·(g_s − â_s); ĉ × m̂·(g_s − â_s)]` with the estimates `m̂`, `ĉ` (and `â`
//! when an acceleration estimate is given, else `â = 0`: static
//! compensation), leaving the contact wrench in the same convention, ready for
//! `F_int`. The rotational term `Ḣ_c = I_c·α + ω × I_c·ω` is **not**
//! compensated (the tool inertia tensor is not estimated); for a compact tool
//! it is small next to `m·a`.
//!
//! With a wrong estimate the residual is `(m − m̂)·(g − a)` (and the moment of
//! the centre-of-mass error): a 10 % mass error leaves 10 % of the weight.

use nalgebra::{Matrix3, Vector3, Vector6};

use crate::error::{check_non_negative, ControlError};

/// An estimated tool: mass and centre of mass beyond the sensing origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToolCompensation {
    /// Estimated tool mass beyond the sensing origin, kg (≥ 0).
    pub mass_kg: f64,
    /// Estimated centre of mass relative to the sensing origin, sensor frame, m.
    pub com_m: Vector3<f64>,
}

impl Default for ToolCompensation {
    /// No compensation (mass 0).
    fn default() -> Self {
        Self::none()
    }
}

impl ToolCompensation {
    /// A checked estimate.
    ///
    /// # Errors
    /// [`ControlError::InvalidParam`] if the mass is negative or non-finite
    /// (`mass_kg`) or the centre of mass is not finite (`com_m[i]`).
    pub fn new(mass_kg: f64, com_m: Vector3<f64>) -> Result<Self, ControlError> {
        check_non_negative("mass_kg", mass_kg)?;
        if let Some(i) = com_m.iter().position(|v| !v.is_finite()) {
            return Err(ControlError::invalid(
                format!("com_m[{i}]"),
                com_m[i],
                "must be finite",
            ));
        }
        Ok(Self { mass_kg, com_m })
    }

    /// No compensation: zero mass (the reading passes unchanged).
    #[must_use]
    pub fn none() -> Self {
        Self {
            mass_kg: 0.0,
            com_m: Vector3::zeros(),
        }
    }

    /// The modelled tool load in the reading, sensor frame, about the sensing
    /// origin: `[m̂·(g_s − â_s); ĉ × m̂·(g_s − â_s)]`, N and N·m.
    ///
    /// `r_sensor_in_base` is the sensor frame's rotation in the base frame,
    /// `gravity_base` the gravity acceleration in the base frame (m/s², e.g.
    /// `(0, 0, −9.81)`), `accel_com_base` an estimate of the tool's
    /// centre-of-mass acceleration in the base frame (m/s²), or `None` for
    /// the static load only.
    #[must_use]
    pub fn load(
        &self,
        r_sensor_in_base: &Matrix3<f64>,
        gravity_base: &Vector3<f64>,
        accel_com_base: Option<&Vector3<f64>>,
    ) -> Vector6<f64> {
        let a_base = accel_com_base.copied().unwrap_or_else(Vector3::zeros);
        let f = r_sensor_in_base.transpose() * ((gravity_base - a_base) * self.mass_kg);
        let n = self.com_m.cross(&f);
        let mut w = Vector6::zeros();
        w.fixed_rows_mut::<3>(0).copy_from(&f);
        w.fixed_rows_mut::<3>(3).copy_from(&n);
        w
    }

    /// The reading with the estimated tool load removed: the wrench on the
    /// tool by its contacts, sensor frame, about the sensing origin (the
    /// convention of the module documentation), N and N·m.
    ///
    /// Arguments as in [`ToolCompensation::load`]; `reading` is the sensor
    /// reading (sensor frame, N and N·m).
    #[must_use]
    pub fn compensate(
        &self,
        reading: &Vector6<f64>,
        r_sensor_in_base: &Matrix3<f64>,
        gravity_base: &Vector3<f64>,
        accel_com_base: Option<&Vector3<f64>>,
    ) -> Vector6<f64> {
        reading - self.load(r_sensor_in_base, gravity_base, accel_com_base)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    const G: Vector3<f64> = Vector3::new(0.0, 0.0, -9.81);

    fn tool() -> ToolCompensation {
        ToolCompensation::new(0.8, Vector3::new(0.02, -0.01, 0.06)).unwrap()
    }

    /// The reading of a tool from Newton–Euler alone (no rotational term):
    /// minus what the robot side must push, `f_r = m·a − m·g − f_c`,
    /// `n_r = c × m·a − c × m·g − n_c`, in the sensor frame.
    fn physical_reading(
        m: f64,
        c: &Vector3<f64>,
        r: &Matrix3<f64>,
        a_base: &Vector3<f64>,
        contact_sensor: &Vector6<f64>,
    ) -> Vector6<f64> {
        let rt = r.transpose();
        let (g_s, a_s) = (rt * G, rt * a_base);
        let f_c = contact_sensor.fixed_rows::<3>(0).into_owned();
        let n_c = contact_sensor.fixed_rows::<3>(3).into_owned();
        let f_r = m * a_s - m * g_s - f_c;
        let n_r = c.cross(&(m * a_s)) - c.cross(&(m * g_s)) - n_c;
        let mut w = Vector6::zeros();
        w.fixed_rows_mut::<3>(0).copy_from(&(-f_r));
        w.fixed_rows_mut::<3>(3).copy_from(&(-n_r));
        w
    }

    fn orientations() -> Vec<Matrix3<f64>> {
        let down = Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0);
        let mut out = vec![Matrix3::identity(), down];
        for (rx, ry, rz) in [
            (0.3, -0.7, 1.1),
            (2.0, 0.4, -2.5),
            (-1.2, 1.5, 0.2),
            (std::f64::consts::FRAC_PI_2, 0.0, 0.0),
        ] {
            out.push(*Rotation3::from_euler_angles(rx, ry, rz).matrix());
        }
        out
    }

    #[test]
    fn a_still_tool_pointing_down_reads_its_weight_along_plus_z() {
        let down = Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0);
        let t = ToolCompensation::new(0.5, Vector3::new(0.02, 0.0, 0.05)).unwrap();
        let reading = physical_reading(
            t.mass_kg,
            &t.com_m,
            &down,
            &Vector3::zeros(),
            &Vector6::zeros(),
        );
        let w = 0.5 * 9.81;
        assert!((reading[2] - w).abs() < 1e-12, "Fz = +m·g: {reading}");
        assert!(reading[0].abs() < 1e-12 && reading[1].abs() < 1e-12);
        // COM 2 cm along sensor +x (= base +x): the weight turns the tool about
        // base +y, i.e. sensor −y
        assert!((reading[4] + 0.02 * w).abs() < 1e-12, "{reading}");
        // the model agrees
        let load = t.load(&down, &G, None);
        assert!((load - reading).amax() < 1e-12);
    }

    #[test]
    fn a_still_tool_reads_its_weight_in_the_sensor_frame() {
        let t = tool();
        for r in orientations() {
            let reading = physical_reading(
                t.mass_kg,
                &t.com_m,
                &r,
                &Vector3::zeros(),
                &Vector6::zeros(),
            );
            let f = reading.fixed_rows::<3>(0).into_owned();
            // rotated back to the base frame it is the weight, pointing down
            let f_base = r * f;
            assert!((f_base - t.mass_kg * G).norm() < 1e-12, "{f_base}");
        }
    }

    #[test]
    fn compensation_with_the_true_tool_returns_the_contact_wrench() {
        let t = tool();
        let contact = Vector6::new(1.0, -2.0, -15.0, 0.3, 0.1, -0.05);
        for r in orientations() {
            let still = physical_reading(
                t.mass_kg,
                &t.com_m,
                &r,
                &Vector3::zeros(),
                &Vector6::zeros(),
            );
            assert!(t.compensate(&still, &r, &G, None).amax() < 1e-12);
            let pressing = physical_reading(t.mass_kg, &t.com_m, &r, &Vector3::zeros(), &contact);
            assert!((t.compensate(&pressing, &r, &G, None) - contact).amax() < 1e-12);
        }
    }

    #[test]
    fn the_inertial_term_is_removed_when_an_acceleration_is_given() {
        let t = tool();
        let a = Vector3::new(2.0, -1.0, 3.0);
        for r in orientations() {
            let reading = physical_reading(t.mass_kg, &t.com_m, &r, &a, &Vector6::zeros());
            assert!(t.compensate(&reading, &r, &G, Some(&a)).amax() < 1e-12);
            // static compensation leaves −m·a (sensor frame)
            let left = t.compensate(&reading, &r, &G, None);
            let expect = -t.mass_kg * (r.transpose() * a);
            assert!((left.fixed_rows::<3>(0) - expect).norm() < 1e-12);
        }
    }

    #[test]
    fn a_ten_percent_mass_error_leaves_ten_percent_of_the_weight() {
        let truth = tool();
        let est = ToolCompensation {
            mass_kg: 0.9 * truth.mass_kg,
            ..truth
        };
        for r in orientations() {
            let reading = physical_reading(
                truth.mass_kg,
                &truth.com_m,
                &r,
                &Vector3::zeros(),
                &Vector6::zeros(),
            );
            let left = est.compensate(&reading, &r, &G, None);
            let weight = truth.load(&r, &G, None);
            assert!((left - 0.1 * weight).amax() < 1e-12, "{left}");
            let f = left.fixed_rows::<3>(0).norm();
            assert!((f - 0.1 * truth.mass_kg * 9.81).abs() < 1e-12);
        }
    }

    #[test]
    fn none_passes_the_reading_and_bad_estimates_are_refused() {
        let w = Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
        let r = Matrix3::identity();
        assert_eq!(ToolCompensation::default().compensate(&w, &r, &G, None), w);
        assert!(ToolCompensation::new(-0.1, Vector3::zeros()).is_err());
        assert!(ToolCompensation::new(f64::NAN, Vector3::zeros()).is_err());
        assert!(matches!(
            ToolCompensation::new(1.0, Vector3::new(0.0, f64::INFINITY, 0.0)),
            Err(ControlError::InvalidParam { name, .. }) if name == "com_m[1]"
        ));
    }
}
