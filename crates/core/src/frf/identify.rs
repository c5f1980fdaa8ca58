//! Identification of the rendered impedance as a second-order system, with the
//! band it was fitted over and how much of the response it leaves unexplained.
//!
//! Weighted least squares over the coherent bins of `Re Z = K − M ω²`, `Im Z = B ω`,
//! each bin weighted by `w = 1/|Z_d|` (every bin counts in relative terms). The fit
//! band is `[id_band_lo_hz, id_band_hi_hz]`, the lowest and highest frequency fitted.
//! The **normalised residual** is the share of the weighted response the model does
//! not explain, `id_fit_residual_rel = √(Σ w²|Z − Ẑ|² / Σ w²|Z|²)` with
//! `Ẑ = K̂ − M̂ω² + jB̂ω` (0 for a second-order response; the weighting is the fit's
//! own, so the figure is what the fit minimised). Above
//! [`MAX_ID_RESIDUAL`](super::MAX_ID_RESIDUAL) the response is not second order, and
//! K̂, B̂, M̂ are then the artefacts of a weighting and a band: they are NaN.

use nalgebra::{Complex, Matrix2, Vector2};

use super::{Bin, MAX_FIT_CONDITION};

/// A second-order fit of the rendered impedance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fit {
    /// K̂, N/m.
    pub k: f64,
    /// B̂, N·s/m.
    pub b: f64,
    /// M̂, kg.
    pub m: f64,
    /// The normalised residual, dimensionless.
    pub residual_rel: f64,
    /// The lowest and highest frequency fitted, Hz.
    pub band_hz: [f64; 2],
}

/// Weighted least squares `Re Z = K − Mω²`, `Im Z = Bω` (weights `1/|Z_d|`) over `bins`.
///
/// # Errors
/// A reason when fewer than two frequencies are given or the K–M fit is ill-conditioned.
pub fn fit(bins: &[&Bin]) -> Result<Fit, String> {
    let mut distinct: Vec<f64> = bins.iter().map(|b| b.f_hz).collect();
    distinct.dedup();
    if distinct.len() < 2 {
        return Err("the fit needs at least two coherent frequencies".into());
    }
    let weight = |b: &Bin| 1.0 / b.z_d.norm().max(f64::MIN_POSITIVE);
    let mut g = Matrix2::zeros();
    let mut rhs = Vector2::zeros();
    let (mut bw, mut bb) = (0.0, 0.0);
    for b in bins {
        let w = 2.0 * std::f64::consts::PI * b.f_hz;
        let wt = weight(b);
        let row = Vector2::new(wt, -wt * w * w);
        g += row * row.transpose();
        rhs += row * (wt * b.z.re);
        bw += (wt * w).powi(2);
        bb += wt * w * wt * b.z.im;
    }
    let scale = Vector2::new(1.0 / g[(0, 0)].sqrt(), 1.0 / g[(1, 1)].sqrt());
    let gs = Matrix2::from_diagonal(&scale) * g * Matrix2::from_diagonal(&scale);
    let eig = gs.symmetric_eigenvalues();
    let cond = eig.max() / eig.min().max(0.0);
    if !cond.is_finite() || cond > MAX_FIT_CONDITION {
        return Err(format!(
            "ill-conditioned K–M fit: condition number {cond:.3e} > {MAX_FIT_CONDITION:.0e}"
        ));
    }
    let km = gs
        .cholesky()
        .ok_or_else(|| "ill-conditioned K–M fit: singular normal matrix".to_owned())?
        .solve(&Vector2::from_fn(|i, _| scale[i] * rhs[i]))
        .component_mul(&scale);
    let (k, m, b) = (km[0], km[1], bb / bw);
    let (mut miss, mut all) = (0.0, 0.0);
    for bin in bins {
        let w = 2.0 * std::f64::consts::PI * bin.f_hz;
        let model = Complex::new(k - m * w * w, b * w);
        let wt2 = weight(bin).powi(2);
        miss += wt2 * (bin.z - model).norm_sqr();
        all += wt2 * bin.z.norm_sqr();
    }
    let lo = bins.iter().map(|b| b.f_hz).fold(f64::INFINITY, f64::min);
    let hi = bins
        .iter()
        .map(|b| b.f_hz)
        .fold(f64::NEG_INFINITY, f64::max);
    Ok(Fit {
        k,
        b,
        m,
        residual_rel: (miss / all).sqrt(),
        band_hz: [lo, hi],
    })
}
