//! An adaptive Dormand–Prince 5(4) integrator with dense output
//! (DESIGN.md section 7).
//!
//! External documentation: J. R. Dormand and P. J. Prince, "A family of
//! embedded Runge–Kutta formulae", J. Comp. Appl. Math. 6 (1980); the step
//! controller and the 4th-order dense output follow Hairer, Nørsett and
//! Wanner, *Solving ODEs I*, section II.4-II.6 (`dopri5.f`).
//!
//! Why our own: the rollouts need three things at once that are simplest
//! to own: a right-hand side that may *fail* (the harmonic map is undefined
//! outside the workspace, so a trial stage that leaves it must shrink the
//! step, not abort), a callback after every accepted step that can stop the
//! integration (goal, stall, clearance), and the dense interpolant of that
//! step (to locate the goal crossing and to sample the clearance between
//! steps). The state is a [`DVector`], so the same code integrates the
//! 4-state policy rollout and the (4 + L)-state online law.

use nalgebra::DVector;

/// Settings of the integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdeOptions {
    /// Relative tolerance per component.
    pub rtol: f64,
    /// Absolute tolerance per component.
    pub atol: f64,
    /// Largest step; `f64::INFINITY` for none.
    pub h_max: f64,
    /// A step below this (after a rejection) is a failure.
    pub h_min: f64,
    /// At most this many attempted steps.
    pub max_steps: usize,
}

impl OdeOptions {
    pub fn new(rtol: f64, atol: f64) -> OdeOptions {
        OdeOptions { rtol, atol, h_max: f64::INFINITY, h_min: 1e-12, max_steps: 1_000_000 }
    }
}

/// What the step callback tells the integrator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Control {
    Continue,
    Stop,
}

/// Why an integration ended without reaching `t_end` or a requested stop.
#[derive(Debug, Clone, PartialEq)]
pub enum OdeError {
    /// The right-hand side failed even at an accepted point, or the step
    /// had to shrink below `h_min` (at time `t`, state `y`).
    StepTooSmall { t: f64, y: DVector<f64> },
    /// The right-hand side gave a non-finite value at an accepted point.
    NotFinite { t: f64, y: DVector<f64> },
    /// More than `max_steps` attempted steps.
    TooManySteps { t: f64, y: DVector<f64> },
}

/// How an integration ended.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Time of the last accepted step.
    pub t: f64,
    /// State at `t`.
    pub y: DVector<f64>,
    /// Whether the callback stopped it (otherwise `t == t_end`).
    pub stopped: bool,
    pub accepted: usize,
    pub rejected: usize,
}

/// One accepted step, with its dense interpolant.
pub struct Step<'a> {
    pub t0: f64,
    pub t1: f64,
    pub y0: &'a DVector<f64>,
    pub y1: &'a DVector<f64>,
    /// ẏ at t0 and at t1 (the FSAL stage).
    pub f0: &'a DVector<f64>,
    pub f1: &'a DVector<f64>,
    /// Hairer's `rcont5` coefficient: h Σ d_i k_i.
    dense5: &'a DVector<f64>,
}

impl Step<'_> {
    /// The 4th-order continuous extension of Dormand–Prince at time t in
    /// [t0, t1] (Hairer's `contd5`):
    /// y(θ) = y0 + θ (Δ + (1-θ)(b + θ (Δ - h f1 - b + (1-θ) r5))),
    /// with Δ = y1 - y0, b = h f0 - Δ, θ = (t - t0)/h.
    pub fn interpolate(&self, t: f64) -> DVector<f64> {
        let h = self.t1 - self.t0;
        let th = if h == 0.0 { 1.0 } else { (t - self.t0) / h };
        let th1 = 1.0 - th;
        let mut out = self.y0.clone();
        for i in 0..out.len() {
            let ydiff = self.y1[i] - self.y0[i];
            let bspl = h * self.f0[i] - ydiff;
            let r4 = ydiff - h * self.f1[i] - bspl;
            out[i] += th * (ydiff + th1 * (bspl + th * (r4 + th1 * self.dense5[i])));
        }
        out
    }
}

// Dormand–Prince 5(4) tableau.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Error coefficients: 5th-order weights minus the embedded 4th-order ones.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense output coefficients (Hairer, dopri5.f).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// The result of one trial step from (t, y) with ẏ(t) = k1.
pub(crate) struct Trial {
    pub y1: DVector<f64>,
    /// ẏ at the new point (stage 7, reused as the next stage 1).
    pub k7: DVector<f64>,
    /// The embedded error estimate y5 - y4.
    pub err: DVector<f64>,
    pub dense5: DVector<f64>,
}

fn combo(y: &DVector<f64>, h: f64, terms: &[(f64, &DVector<f64>)]) -> DVector<f64> {
    let mut out = y.clone();
    for (a, k) in terms {
        out.axpy(h * a, k, 1.0);
    }
    out
}

/// One Dormand–Prince step of size h; None when a stage's right-hand side
/// fails (the caller shrinks the step).
pub(crate) fn dp5_step<F>(rhs: &mut F, t: f64, y: &DVector<f64>, k1: &DVector<f64>, h: f64) -> Option<Trial>
where
    F: FnMut(f64, &DVector<f64>) -> Option<DVector<f64>>,
{
    let k2 = rhs(t + C2 * h, &combo(y, h, &[(A21, k1)]))?;
    let k3 = rhs(t + C3 * h, &combo(y, h, &[(A31, k1), (A32, &k2)]))?;
    let k4 = rhs(t + C4 * h, &combo(y, h, &[(A41, k1), (A42, &k2), (A43, &k3)]))?;
    let k5 = rhs(t + C5 * h, &combo(y, h, &[(A51, k1), (A52, &k2), (A53, &k3), (A54, &k4)]))?;
    let k6 = rhs(t + h, &combo(y, h, &[(A61, k1), (A62, &k2), (A63, &k3), (A64, &k4), (A65, &k5)]))?;
    let y1 = combo(y, h, &[(A71, k1), (A73, &k3), (A74, &k4), (A75, &k5), (A76, &k6)]);
    let k7 = rhs(t + h, &y1)?;
    let zero = DVector::zeros(y.len());
    let err = combo(&zero, h, &[(E1, k1), (E3, &k3), (E4, &k4), (E5, &k5), (E6, &k6), (E7, &k7)]);
    let dense5 = combo(&zero, h, &[(D1, k1), (D3, &k3), (D4, &k4), (D5, &k5), (D6, &k6), (D7, &k7)]);
    if !(y1.iter().all(|v| v.is_finite()) && k7.iter().all(|v| v.is_finite())) {
        return None;
    }
    Some(Trial { y1, k7, err, dense5 })
}

/// RMS of e_i / (atol + rtol·max(|y0_i|, |y1_i|)): the error norm of
/// Hairer's dopri5; a step is accepted when it is ≤ 1.
fn error_norm(err: &DVector<f64>, y0: &DVector<f64>, y1: &DVector<f64>, o: &OdeOptions) -> f64 {
    let n = err.len().max(1) as f64;
    let s: f64 = (0..err.len())
        .map(|i| {
            let sc = o.atol + o.rtol * y0[i].abs().max(y1[i].abs());
            (err[i] / sc).powi(2)
        })
        .sum();
    (s / n).sqrt()
}

/// Hairer's starting step (`hinit`): an explicit Euler probe so that the
/// first step's error is near the tolerance.
fn initial_step<F>(rhs: &mut F, t: f64, y: &DVector<f64>, f0: &DVector<f64>, o: &OdeOptions) -> f64
where
    F: FnMut(f64, &DVector<f64>) -> Option<DVector<f64>>,
{
    let sc: DVector<f64> = y.map(|v| o.atol + o.rtol * v.abs());
    let rms = |v: &DVector<f64>| (v.component_div(&sc).norm_squared() / v.len().max(1) as f64).sqrt();
    let (d0, d1) = (rms(y), rms(f0));
    let h0 = if d0 < 1e-5 || d1 < 1e-5 { 1e-6 } else { 0.01 * d0 / d1 };
    let h0 = h0.min(o.h_max);
    let d2 = match rhs(t + h0, &combo(y, h0, &[(1.0, f0)])) {
        Some(f1) => rms(&(f1 - f0)) / h0,
        None => return (h0 * 1e-3).max(o.h_min),
    };
    let h1 = if d1.max(d2) <= 1e-15 { (h0 * 1e-3).max(1e-6) } else { (0.01 / d1.max(d2)).powf(0.2) };
    (100.0 * h0).min(h1).min(o.h_max).max(o.h_min)
}

/// Integrates ẏ = rhs(t, y) from (t0, y0) to t_end with adaptive steps.
///
/// `rhs` returns None where it is undefined; a trial step that hits such a
/// point is rejected and retried with a quarter of the step. After every
/// accepted step, `on_step` sees the step and its interpolant, and may stop
/// the integration. The step size controller is Hairer's PI controller
/// (β = 0.04, safety 0.9, factors in [0.2, 10]).
pub fn integrate<F, C>(mut rhs: F, t0: f64, y0: DVector<f64>, t_end: f64, o: &OdeOptions, mut on_step: C) -> Result<Outcome, OdeError>
where
    F: FnMut(f64, &DVector<f64>) -> Option<DVector<f64>>,
    C: FnMut(&Step) -> Control,
{
    let (mut t, mut y) = (t0, y0);
    let mut f = match rhs(t, &y) {
        Some(f) if f.iter().all(|v| v.is_finite()) => f,
        _ => return Err(OdeError::NotFinite { t, y }),
    };
    let mut h = initial_step(&mut rhs, t, &y, &f, o);
    let (mut accepted, mut rejected) = (0usize, 0usize);
    let mut err_old = 1e-4f64;
    let mut just_rejected = false;
    while t < t_end {
        if accepted + rejected >= o.max_steps {
            return Err(OdeError::TooManySteps { t, y });
        }
        let last = t + h >= t_end;
        if last {
            h = t_end - t;
        }
        match dp5_step(&mut rhs, t, &y, &f, h) {
            None => {
                rejected += 1;
                just_rejected = true;
                h *= 0.25;
            }
            Some(trial) => {
                let err = error_norm(&trial.err, &y, &trial.y1, o);
                if err <= 1.0 {
                    let t1 = if last { t_end } else { t + h };
                    let control = on_step(&Step { t0: t, t1, y0: &y, y1: &trial.y1, f0: &f, f1: &trial.k7, dense5: &trial.dense5 });
                    accepted += 1;
                    t = t1;
                    y = trial.y1;
                    f = trial.k7;
                    if control == Control::Stop {
                        return Ok(Outcome { t, y, stopped: true, accepted, rejected });
                    }
                    let e = err.max(1e-10);
                    let mut fac = 0.9 * e.powf(-0.17) * err_old.powf(0.04);
                    fac = fac.clamp(0.2, 10.0);
                    if just_rejected {
                        fac = fac.min(1.0);
                    }
                    err_old = e.max(1e-4);
                    just_rejected = false;
                    h = (h * fac).min(o.h_max);
                } else {
                    rejected += 1;
                    just_rejected = true;
                    h *= (0.9 * err.powf(-0.2)).max(0.2);
                }
            }
        }
        if h < o.h_min && t < t_end {
            return Err(OdeError::StepTooSmall { t, y });
        }
    }
    Ok(Outcome { t, y, stopped: false, accepted, rejected })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn decay(_t: f64, y: &DVector<f64>) -> Option<DVector<f64>> {
        Some(-y)
    }

    fn oscillator(_t: f64, y: &DVector<f64>) -> Option<DVector<f64>> {
        Some(DVector::from_vec(vec![y[1], -y[0]]))
    }

    #[test]
    fn exponential_decay_matches_closed_form() {
        let o = OdeOptions::new(1e-10, 1e-12);
        let out = integrate(decay, 0.0, DVector::from_element(1, 1.0), 5.0, &o, |_| Control::Continue).unwrap();
        assert_eq!(out.t, 5.0);
        assert!((out.y[0] - (-5.0f64).exp()).abs() < 1e-10, "{}", out.y[0]);
    }

    #[test]
    fn harmonic_oscillator_keeps_phase_and_amplitude() {
        let o = OdeOptions::new(1e-9, 1e-12);
        let t_end = 20.0;
        let out = integrate(oscillator, 0.0, DVector::from_vec(vec![1.0, 0.0]), t_end, &o, |_| Control::Continue).unwrap();
        assert!((out.y[0] - t_end.cos()).abs() < 1e-7, "{}", out.y[0] - t_end.cos());
        assert!((out.y[1] + t_end.sin()).abs() < 1e-7);
    }

    #[test]
    fn global_error_is_fifth_order() {
        // Fixed steps: halving h divides the global error by about 2^5.
        let run = |n: usize| {
            let h = 2.0 / n as f64;
            let mut rhs = oscillator;
            let mut y = DVector::from_vec(vec![1.0, 0.0]);
            let mut t = 0.0;
            let mut f = rhs(t, &y).unwrap();
            for _ in 0..n {
                let tr = dp5_step(&mut rhs, t, &y, &f, h).unwrap();
                t += h;
                y = tr.y1;
                f = tr.k7;
            }
            ((y[0] - t.cos()).powi(2) + (y[1] + t.sin()).powi(2)).sqrt()
        };
        let (e1, e2) = (run(10), run(20));
        let order = (e1 / e2).log2();
        assert!((order - 5.0).abs() < 0.3, "observed order {order}");
    }

    #[test]
    fn embedded_error_estimate_is_fourth_order_local() {
        // The local error estimate of the 4th-order companion scales as h^5.
        let mut rhs = oscillator;
        let y = DVector::from_vec(vec![1.0, 0.0]);
        let f = rhs(0.0, &y).unwrap();
        let mut e = |h: f64| dp5_step(&mut rhs, 0.0, &y, &f, h).unwrap().err.norm();
        let (e1, e2) = (e(0.2), e(0.1));
        let order = (e1 / e2).log2();
        assert!((order - 5.0).abs() < 0.4, "observed {order}");
    }

    #[test]
    fn dense_output_is_accurate_inside_steps() {
        let o = OdeOptions::new(1e-8, 1e-10);
        let mut worst = 0.0f64;
        integrate(oscillator, 0.0, DVector::from_vec(vec![1.0, 0.0]), 10.0, &o, |s| {
            for j in 1..4 {
                let t = s.t0 + (s.t1 - s.t0) * j as f64 / 4.0;
                let y = s.interpolate(t);
                worst = worst.max((y[0] - t.cos()).abs()).max((y[1] + t.sin()).abs());
            }
            let end = s.interpolate(s.t1);
            assert!((end[0] - s.y1[0]).abs() < 1e-14);
            Control::Continue
        })
        .unwrap();
        assert!(worst < 1e-6, "dense output error {worst}");
    }

    #[test]
    fn callback_stop_ends_integration_early() {
        let o = OdeOptions::new(1e-8, 1e-10);
        let out = integrate(decay, 0.0, DVector::from_element(1, 1.0), 100.0, &o, |s| {
            if s.y1[0] < 0.5 {
                Control::Stop
            } else {
                Control::Continue
            }
        })
        .unwrap();
        assert!(out.stopped && out.t < 100.0 && out.y[0] < 0.5);
    }

    #[test]
    fn undefined_region_shrinks_steps_then_reports_where() {
        // ẏ = 1, undefined for y > 1: trial steps past y = 1 are retried
        // smaller, and the failure is reported at the edge, not before.
        let rhs = |_t: f64, y: &DVector<f64>| if y[0] > 1.0 { None } else { Some(DVector::from_element(1, 1.0)) };
        let o = OdeOptions { h_max: 10.0, ..OdeOptions::new(1e-8, 1e-10) };
        match integrate(rhs, 0.0, DVector::from_element(1, 0.0), 2.0, &o, |_| Control::Continue) {
            Err(OdeError::StepTooSmall { t, y }) => assert!(t > 0.999 && t <= 1.0 && (y[0] - t).abs() < 1e-12, "{t}"),
            other => panic!("expected StepTooSmall, got {other:?}"),
        }
    }
}
